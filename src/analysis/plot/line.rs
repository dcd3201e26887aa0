//! Line plots: ranges, clipping, series, legend and title.

use super::*;

/// Height of the title band at the top of a line plot.
pub(super) const LINE_TITLE_H: u32 = 40;
pub(super) const LINE_MARGIN: u32 = 12;
pub(super) const LINE_X_LABEL_AREA: u32 = 56;
pub(super) const LINE_WIDTH: u32 = 2;
pub(super) const POINT_RADIUS: i32 = 4;
/// Legend: sample width, gap before the name, padding inside the frame, row height.
pub(super) const LEGEND_SAMPLE: i32 = 30;
pub(super) const LEGEND_GAP: i32 = 8;
pub(super) const LEGEND_PAD: i32 = 8;
pub(super) const LEGEND_ROW: i32 = 24;

pub(super) type Range2 = ((f64, f64), (f64, f64));

pub(super) fn valid_range(
    name: &str,
    (lo, hi): (f64, f64),
) -> std::result::Result<(f64, f64), String> {
    if lo.is_finite() && hi.is_finite() && lo < hi && (hi - lo).is_finite() {
        Ok((lo, hi))
    } else {
        Err(format!(
            "{name} spans ({lo}, {hi}), not a finite increasing range"
        ))
    }
}

/// The axis ranges of `plot`: the given ones, else fitted to the finite data.
pub(super) fn line_plot_ranges(plot: &LinePlot) -> std::result::Result<Range2, String> {
    let x_given = plot
        .x_range
        .map(|r| valid_range("x_range", r))
        .transpose()?;
    let y_given = plot
        .y_range
        .map(|r| valid_range("y_range", r))
        .transpose()?;
    let inside = |v: f64, r: Option<(f64, f64)>| r.is_none_or(|(lo, hi)| lo <= v && v <= hi);
    let finite = || {
        plot.series
            .iter()
            .flat_map(|s| s.points.iter().copied())
            .filter(|(x, y)| x.is_finite() && y.is_finite())
    };
    let x = match x_given {
        Some(r) => r,
        None => {
            let xs = finite().filter(|p| inside(p.1, y_given)).map(|p| p.0);
            valid_range("the x data", fitted_range(xs))?
        }
    };
    let y = match y_given {
        Some(r) => r,
        None => {
            let ys = finite().filter(|p| inside(p.0, Some(x))).map(|p| p.1);
            valid_range("the y data", fitted_range(ys))?
        }
    };
    Ok((x, y))
}

/// `lo..hi` of `values` widened by 5 % of the span on each side (so no point sits on the
/// frame); a single value gets ±5 % of itself, no values at all 0..1.
pub(super) fn fitted_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if lo > hi {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    let pad = if span > 0.0 && span.is_finite() {
        0.05 * span
    } else if lo != 0.0 {
        0.05 * lo.abs()
    } else {
        0.5
    };
    (lo - pad, hi + pad)
}

/// A clipped segment: start, end, and whether each was moved onto the box.
pub(super) type Clipped = ((f64, f64), (f64, f64), bool, bool);

/// The part of segment `a`–`b` inside the box (Liang–Barsky), with whether each end was moved.
/// `plotters` does not clip to the plotting area, so data outside a given range would otherwise
/// be drawn over the axes.
pub(super) fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    ((x0, x1), (y0, y1)): Range2,
) -> Option<Clipped> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [
        (-dx, a.0 - x0),
        (dx, x1 - a.0),
        (-dy, a.1 - y0),
        (dy, y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    let start = if t0 > 0.0 {
        (a.0 + t0 * dx, a.1 + t0 * dy)
    } else {
        a
    };
    let end = if t1 < 1.0 {
        (a.0 + t1 * dx, a.1 + t1 * dy)
    } else {
        b
    };
    Some((start, end, t0 > 0.0, t1 < 1.0))
}

/// The polylines to draw for `points` inside `range`: broken at non-finite points and where the
/// data leaves the box.
pub(super) fn line_runs(points: &[(f64, f64)], range: Range2) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut run: Vec<(f64, f64)> = Vec::new();
    let finish = |run: &mut Vec<(f64, f64)>, runs: &mut Vec<Vec<(f64, f64)>>| {
        if run.len() >= 2 {
            runs.push(std::mem::take(run));
        }
        run.clear();
    };
    let finite = |p: (f64, f64)| p.0.is_finite() && p.1.is_finite();
    for pair in points.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        let clipped = if finite(a) && finite(b) {
            clip_segment(a, b, range)
        } else {
            None
        };
        let Some((start, end, start_moved, end_moved)) = clipped else {
            finish(&mut run, &mut runs);
            continue;
        };
        if start_moved || run.is_empty() {
            finish(&mut run, &mut runs);
            run.push(start);
        }
        run.push(end);
        if end_moved {
            finish(&mut run, &mut runs);
        }
    }
    finish(&mut run, &mut runs);
    runs
}

pub(super) fn draw_line_plot(root: &Area, plot: &LinePlot, range: Range2) -> Drawn {
    let ((x0, x1), (y0, y1)) = range;
    let (w, _) = root.dim_in_pixel();
    let (title_area, body) = root.split_vertically(LINE_TITLE_H);
    draw_title(&title_area, &plot.title, TITLE_FONT)?;

    let legend_w = legend_width(&plot.series, w)?;
    let (chart_area, legend_area) = body.split_horizontally(w - legend_w);

    let (x_axis, y_axis) = (Axis::new(x0, x1, 8), Axis::new(y0, y1, 6));
    let y_area = y_label_area(&y_axis)?;
    let mut chart = ChartBuilder::on(&chart_area)
        .margin(LINE_MARGIN)
        .x_label_area_size(LINE_X_LABEL_AREA)
        .y_label_area_size(y_area)
        .build_cartesian_2d(x_axis.clone(), y_axis.clone())?;
    chart
        .configure_mesh()
        .set_all_tick_mark_size(TICK_LEN)
        .bold_line_style(BLACK.mix(0.12))
        .axis_style(BLACK)
        .x_label_formatter(&no_label)
        .y_label_formatter(&no_label)
        .draw()?;

    for (k, series) in plot.series.iter().enumerate() {
        let colour = series_colour(k);
        if series.style != SeriesStyle::Points {
            for run in line_runs(&series.points, range) {
                chart.draw_series(LineSeries::new(run, colour.stroke_width(LINE_WIDTH)))?;
            }
        }
        if series.style != SeriesStyle::Line {
            let inside = series
                .points
                .iter()
                .copied()
                .filter(|&(x, y)| (x0..=x1).contains(&x) && (y0..=y1).contains(&y));
            chart.draw_series(inside.map(|p| Circle::new(p, POINT_RADIUS, colour.filled())))?;
        }
    }
    // Close the frame on the top and right, which the axes leave open.
    chart.draw_series(std::iter::once(PathElement::new(
        vec![(x0, y1), (x1, y1), (x1, y0)],
        BLACK.stroke_width(1),
    )))?;

    let pixels = chart_pixels(root, &chart, &x_axis, &y_axis);
    draw_axis_text(
        root,
        &pixels,
        (&plot.x_label, &plot.y_label),
        (LINE_X_LABEL_AREA as i32, y_area as i32),
    )?;
    if !plot.series.is_empty() {
        draw_legend(&legend_area, &plot.series)?;
    }
    Ok(())
}

/// Width of the y label area: the widest tick label, its distance from the axis and the
/// rotated axis label, so that neither short nor long tick labels leave a gap or overlap.
pub(super) fn y_label_area(axis: &Axis) -> std::result::Result<u32, String> {
    let mut widest = 0.0f64;
    for &v in &axis.ticks {
        widest = widest.max(text_width(&axis.label(v), TICK_FONT)?);
    }
    Ok(widest.ceil() as u32 + 2 * TICK_LEN as u32 + 12 + LABEL_FONT as u32)
}

/// Width of the legend column: the longest name plus sample, gaps and frame; none without
/// series.
pub(super) fn legend_width(series: &[Series], w: u32) -> std::result::Result<u32, String> {
    if series.is_empty() {
        return Ok(0);
    }
    let mut name_w = 0.0f64;
    for s in series {
        name_w = name_w.max(text_width(&s.name, LEGEND_FONT)?);
    }
    let inner = (LEGEND_PAD * 2 + LEGEND_SAMPLE + LEGEND_GAP) as u32 + name_w.ceil() as u32;
    // Keep at least half the width for the plot; an overlong name is cut at the image edge.
    Ok((inner + LINE_MARGIN).min(w / 2))
}

/// A legend's light frame for `rows` rows, top-aligned with the plotting area; its top (px).
pub(super) fn draw_legend_frame(
    area: &Area,
    rows: usize,
) -> std::result::Result<i32, Box<dyn StdError>> {
    let (w, _) = area.dim_in_pixel();
    let top = LINE_MARGIN as i32;
    let bottom = top + LEGEND_PAD * 2 + LEGEND_ROW * rows as i32;
    let right = w as i32 - LINE_MARGIN as i32;
    area.draw(&Rectangle::new(
        [(0, top), (right, bottom)],
        BLACK.mix(0.35).stroke_width(1),
    ))?;
    Ok(top)
}

/// The legend in its column: one row per series, a sample of its line and/or marker and its
/// name, in a light frame, top-aligned with the plotting area.
pub(super) fn draw_legend(area: &Area, series: &[Series]) -> Drawn {
    let top = draw_legend_frame(area, series.len())?;
    for (k, s) in series.iter().enumerate() {
        let colour = series_colour(k);
        let y = top + LEGEND_PAD + LEGEND_ROW * k as i32 + LEGEND_ROW / 2;
        let x = LEGEND_PAD;
        if s.style != SeriesStyle::Points {
            area.draw(&PathElement::new(
                vec![(x, y), (x + LEGEND_SAMPLE, y)],
                colour.stroke_width(LINE_WIDTH),
            ))?;
        }
        if s.style != SeriesStyle::Line {
            area.draw(&Circle::new(
                (x + LEGEND_SAMPLE / 2, y),
                POINT_RADIUS,
                colour.filled(),
            ))?;
        }
        let pos = (x + LEGEND_SAMPLE + LEGEND_GAP, y);
        let anchor = (HPos::Left, VPos::Center);
        draw_text(area, &s.name, pos, LEGEND_FONT, anchor, Dir::Across)?;
    }
    Ok(())
}

/// `title` centred in `area`.
pub(super) fn draw_title(area: &Area, title: &str, size: f64) -> Drawn {
    let (w, h) = area.dim_in_pixel();
    let pos = (w as i32 / 2, h as i32 / 2);
    draw_text(
        area,
        title,
        pos,
        size,
        (HPos::Center, VPos::Center),
        Dir::Across,
    )
}
