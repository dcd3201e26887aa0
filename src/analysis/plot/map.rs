//! Field maps: viridis heat maps of a cell field with a colour bar, one panel each.

use super::*;

/// Field-map panel layout (pixels): title band, label areas, colour bar and its label area.
pub(super) const MAP_TITLE_H: i32 = 44;
pub(super) const MAP_MARGIN: i32 = 12;
pub(super) const MAP_X_LABEL_AREA: i32 = 56;
pub(super) const MAP_Y_LABEL_AREA: i32 = 62;
pub(super) const BAR_GAP: i32 = 18;
pub(super) const BAR_W: i32 = 22;
pub(super) const BAR_LABEL_AREA: i32 = 66;

/// A pixel rectangle: `x0..x1` × `y0..y1` (ends exclusive), `y` down.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct PixelRect {
    pub(super) x0: i32,
    pub(super) y0: i32,
    pub(super) x1: i32,
    pub(super) y1: i32,
}

/// Where a panel of `size` puts the map (largest rectangle of the bed's aspect ratio
/// `width / height` that fits) and the colour bar (right of it, same height).
pub(super) fn panel_layout((pw, ph): (u32, u32), aspect: f64) -> (PixelRect, PixelRect) {
    let (pw, ph) = (pw as i32, ph as i32);
    let avail_x0 = MAP_MARGIN + MAP_Y_LABEL_AREA;
    let avail_x1 = pw - MAP_MARGIN - BAR_LABEL_AREA - BAR_W - BAR_GAP;
    let avail_y0 = MAP_TITLE_H;
    let avail_y1 = ph - MAP_MARGIN - MAP_X_LABEL_AREA;
    let (aw, ah) = ((avail_x1 - avail_x0) as f64, (avail_y1 - avail_y0) as f64);
    let (w, h) = if aw / ah > aspect {
        (ah * aspect, ah)
    } else {
        (aw, aw / aspect)
    };
    let (w, h) = ((w.round() as i32).max(1), (h.round() as i32).max(1));
    let x0 = avail_x0 + (avail_x1 - avail_x0 - w) / 2;
    let y0 = avail_y0 + (avail_y1 - avail_y0 - h) / 2;
    let map = PixelRect {
        x0,
        y0,
        x1: x0 + w,
        y1: y0 + h,
    };
    let bar = PixelRect {
        x0: map.x1 + BAR_GAP,
        y0: map.y0,
        x1: map.x1 + BAR_GAP + BAR_W,
        y1: map.y1,
    };
    (map, bar)
}

pub(super) fn validate_map(map: &FieldMap) -> std::result::Result<(), String> {
    if map.nx == 0 || map.ny == 0 {
        return Err(format!("empty grid {} x {}", map.nx, map.ny));
    }
    if map.values.len() != map.nx * map.ny {
        return Err(format!(
            "{} values for a {} x {} grid",
            map.values.len(),
            map.nx,
            map.ny
        ));
    }
    if !(map.dx.is_finite() && map.dx > 0.0 && map.dy.is_finite() && map.dy > 0.0) {
        return Err(format!(
            "cell size {} x {} m is not positive",
            map.dx, map.dy
        ));
    }
    let (width, height) = (map.nx as f64 * map.dx, map.ny as f64 * map.dy);
    valid_range("the grid width", (0.0, width))?;
    valid_range("the grid height", (0.0, height))?;
    valid_range("vmin..vmax", (map.vmin, map.vmax))?;
    Ok(())
}

/// `(columns, rows)` of the panel grid for `n` maps.
pub(super) fn panel_grid(n: usize, columns: usize) -> std::result::Result<(usize, usize), String> {
    if n == 0 {
        return Err("no maps to draw".into());
    }
    if columns == 0 {
        return Err("zero columns".into());
    }
    let columns = columns.min(n);
    Ok((columns, n.div_ceil(columns)))
}

pub(super) fn viridis(value: f64, vmin: f64, vmax: f64) -> RGBColor {
    if value.is_finite() {
        ViridisRGB.get_color_normalized(value, vmin, vmax)
    } else {
        let [r, g, b] = NON_FINITE_COLOUR;
        RGBColor(r, g, b)
    }
}

pub(super) fn draw_field_panel(panel: &Area, map: &FieldMap) -> Drawn {
    let (pw, ph) = panel.dim_in_pixel();
    let (width, height) = (map.nx as f64 * map.dx, map.ny as f64 * map.dy);
    let (rect, bar) = panel_layout((pw, ph), width / height);
    let (pw, ph) = (pw as i32, ph as i32);

    let (title_area, _) = panel.split_vertically(MAP_TITLE_H);
    draw_title(&title_area, &map.title, LABEL_FONT + 2.0)?;

    // The map: margins place the plotting area exactly on `rect`.
    let x_axis = Axis::new(0.0, width, ((rect.x1 - rect.x0) / 60).max(2) as usize);
    let y_axis = Axis::new(0.0, height, ((rect.y1 - rect.y0) / 60).max(2) as usize);
    let mut chart = ChartBuilder::on(panel)
        .margin_left(rect.x0 - MAP_Y_LABEL_AREA)
        .margin_right(pw - rect.x1)
        .margin_top(rect.y0)
        .margin_bottom(ph - rect.y1 - MAP_X_LABEL_AREA)
        .x_label_area_size(MAP_X_LABEL_AREA)
        .y_label_area_size(MAP_Y_LABEL_AREA)
        .build_cartesian_2d(x_axis.clone(), y_axis.clone())?;
    // Mesh lines drawn over the cells would hide the field: axes and tick marks only.
    chart
        .configure_mesh()
        .set_all_tick_mark_size(TICK_LEN)
        .disable_mesh()
        .axis_style(BLACK)
        .x_label_formatter(&no_label)
        .y_label_formatter(&no_label)
        .draw()?;
    // Cells as pixel rectangles. plotters maps the range ends onto the first and last pixel of
    // the plotting area and fills rectangles without their bottom and right edges, so cells in
    // data coordinates would leave the bottom row blank and lose their top row to the frame:
    // shift them one row down, which puts every cell between the frame and the axes.
    let (bx, by) = panel.get_base_pixel();
    let px = |x: f64, y: f64| {
        let (u, v) = chart.backend_coord(&(x, y));
        (u - bx, v - by)
    };
    let cols: Vec<i32> = (0..=map.nx).map(|i| px(i as f64 * map.dx, 0.0).0).collect();
    let rows: Vec<i32> = (0..=map.ny)
        .map(|j| px(0.0, j as f64 * map.dy).1 + 1)
        .collect();
    for j in 0..map.ny {
        for i in 0..map.nx {
            let colour = viridis(map.values[i + j * map.nx] as f64, map.vmin, map.vmax);
            let corners = [(cols[i], rows[j + 1]), (cols[i + 1], rows[j])];
            panel.draw(&Rectangle::new(corners, colour.filled()))?;
        }
    }
    // Close the frame on the top and right, which the axes leave open.
    let (right, top) = px(width, height);
    panel.draw(&PathElement::new(
        vec![(cols[0], top), (right, top), (right, rows[0] - 1)],
        BLACK.stroke_width(1),
    ))?;
    let pixels = chart_pixels(panel, &chart, &x_axis, &y_axis);
    draw_axis_text(
        panel,
        &pixels,
        ("x (m)", "y (m)"),
        (MAP_X_LABEL_AREA, MAP_Y_LABEL_AREA),
    )?;

    // The colour bar: a chart of its own, value upwards, ticks and label on the right.
    let (vmin, vmax) = (map.vmin, map.vmax);
    let v_axis = Axis::new(vmin, vmax, ((bar.y1 - bar.y0) / 60).max(2) as usize);
    let unit = Axis::new(0.0, 1.0, 1);
    let mut bar_chart = ChartBuilder::on(panel)
        .margin_left(bar.x0)
        .margin_right(pw - bar.x1 - BAR_LABEL_AREA)
        .margin_top(bar.y0)
        .margin_bottom(ph - bar.y1)
        .right_y_label_area_size(BAR_LABEL_AREA)
        .build_cartesian_2d(unit.clone(), v_axis.clone())?;
    bar_chart
        .configure_mesh()
        .set_all_tick_mark_size(TICK_LEN)
        .disable_mesh()
        .disable_x_axis()
        .axis_style(BLACK)
        .y_label_formatter(&no_label)
        .draw()?;
    // The gradient, one band per pixel row, between the frame (top, left, bottom) and the axis
    // on the right, placed in pixels for the same reason as the cells.
    let px = |x: f64, y: f64| {
        let (u, v) = bar_chart.backend_coord(&(x, y));
        (u - bx, v - by)
    };
    let ((left, bottom), (right, top)) = (px(0.0, vmin), px(1.0, vmax));
    let bands = (bottom - top).max(1);
    for row in top + 1..=bottom {
        let t = ((bottom - row) as f64 + 0.5) / bands as f64;
        let colour = viridis(vmin + (vmax - vmin) * t, vmin, vmax);
        panel.draw(&Rectangle::new(
            [(left, row), (right + 1, row + 1)],
            colour.filled(),
        ))?;
    }
    panel.draw(&PathElement::new(
        vec![
            (right + 1, top),
            (left - 1, top),
            (left - 1, bottom + 1),
            (right + 1, bottom + 1),
        ],
        BLACK.stroke_width(1),
    ))?;
    let bar_px = chart_pixels(panel, &bar_chart, &unit, &v_axis);
    for (y, label) in &bar_px.y_ticks {
        let pos = (bar_px.plot.x1 + 2 * TICK_LEN, *y);
        draw_text(
            panel,
            label,
            pos,
            TICK_FONT,
            (HPos::Left, VPos::Center),
            Dir::Across,
        )?;
    }
    let pos = (
        bar_px.plot.x1 + BAR_LABEL_AREA,
        (bar_px.plot.y0 + bar_px.plot.y1) / 2,
    );
    let anchor = (HPos::Center, VPos::Bottom);
    draw_text(
        panel,
        &map.colour_bar_label,
        pos,
        LABEL_FONT,
        anchor,
        Dir::Up,
    )?;
    Ok(())
}
