//! Fonts, typesetting and PNG output of the figures: DejaVu Sans set with `ab_glyph`, the
//! `plotters` bitmap area, encoding and the atomic write.

use super::*;

/// Family under which the embedded font is registered with `plotters`: the one its mesh uses
/// by default for tick labels.
pub(super) const FONT_FAMILY: &str = "sans-serif";
pub(super) static FONT_TTF: &[u8] = include_bytes!("../../../assets/fonts/DejaVuSans.ttf");

pub(super) const TITLE_FONT: f64 = 22.0;
pub(super) const LABEL_FONT: f64 = 17.0;
pub(super) const TICK_FONT: f64 = 14.0;
pub(super) const LEGEND_FONT: f64 = 15.0;
/// Tick mark length; tick labels sit twice as far from the axis (as `plotters` places its own).
/// Set on every mesh: `plotters` would scale it with the plotting area, which leaves the thin
/// colour bar with ticks one pixel long.
pub(super) const TICK_LEN: i32 = 5;

pub(super) type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
/// Drawing errors come from `plotters` (its own error types) or from validation (text).
pub(super) type Drawn = std::result::Result<(), Box<dyn StdError>>;

pub(super) fn plot_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Output(format!("cannot plot '{}': {e}", path.display()))
}

/// Register the embedded font with `plotters` once per process (it keeps a global table). The
/// mesh still lays out and "draws" its tick labels, empty here, and needs a font for that.
pub(super) fn register_font() -> std::result::Result<(), String> {
    static REGISTERED: OnceLock<std::result::Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT_TTF)
                .map_err(|_| "the embedded font does not load".to_string())
        })
        .clone()
}

/// Tick-label formatter for the `plotters` mesh: the labels are drawn by [`draw_text`].
pub(super) fn no_label(_: &f64) -> String {
    String::new()
}

// ---------------------------------------------------------------------------------------------
// Text

/// The embedded font, parsed once.
pub(super) fn font() -> std::result::Result<&'static FontRef<'static>, String> {
    static FONT: OnceLock<Option<FontRef<'static>>> = OnceLock::new();
    FONT.get_or_init(|| FontRef::try_from_slice(FONT_TTF).ok())
        .as_ref()
        .ok_or_else(|| "the embedded font does not load".to_string())
}

/// Direction of a line of text: left to right, or bottom to top (a y-axis label).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Dir {
    Across,
    Up,
}

/// Advance width in pixels of `text` at `size` (the font's pixel height), kerning included.
pub(super) fn text_width(text: &str, size: f64) -> std::result::Result<f64, String> {
    let font = font()?.as_scaled(PxScale::from(size as f32));
    let mut width = 0.0;
    let mut prev = None;
    for c in text.chars() {
        let id = font.glyph_id(c);
        if let Some(p) = prev {
            width += font.kern(p, id);
        }
        width += font.h_advance(id);
        prev = Some(id);
    }
    Ok(width as f64)
}

/// Draw `text` in black at `size` with the point `anchor` of its box at `pos` (pixels of
/// `area`). The box runs from the start to the end of the advance and, vertically, from the
/// font's ascent (`Top`) to its descent (`Bottom`); `Center` centres capitals, which is what
/// looks centred next to a tick or a legend sample. With [`Dir::Up`] the text and its box are
/// turned a quarter turn counter-clockwise about `pos`.
pub(super) fn draw_text(
    area: &Area,
    text: &str,
    pos: (i32, i32),
    size: f64,
    (h, v): (HPos, VPos),
    dir: Dir,
) -> Drawn {
    if text.is_empty() {
        return Ok(());
    }
    let scale = PxScale::from(size as f32);
    let font = font()?.as_scaled(scale);
    let width = text_width(text, size)? as f32;
    let x_start = match h {
        HPos::Left => 0.0,
        HPos::Center => -width / 2.0,
        HPos::Right => -width,
    };
    let baseline = match v {
        VPos::Top => font.ascent(),
        VPos::Center => {
            let cap = font
                .outline_glyph(font.scaled_glyph('H'))
                .map_or(0.7 * scale.y, |g| -g.px_bounds().min.y);
            cap / 2.0
        }
        VPos::Bottom => font.descent(),
    };
    let mut pen = x_start;
    let mut prev = None;
    let mut result = Ok(());
    for c in text.chars() {
        let id = font.glyph_id(c);
        if let Some(p) = prev {
            pen += font.kern(p, id);
        }
        let glyph = id.with_scale_and_position(scale, point(pen, baseline));
        if let Some(outline) = font.outline_glyph(glyph) {
            let b = outline.px_bounds();
            outline.draw(|gx, gy, coverage| {
                // (tx, ty): pixel relative to `pos` in the text's own frame, y down.
                let (tx, ty) = (b.min.x as i32 + gx as i32, b.min.y as i32 + gy as i32);
                let (x, y) = match dir {
                    Dir::Across => (pos.0 + tx, pos.1 + ty),
                    Dir::Up => (pos.0 + ty, pos.1 - tx),
                };
                if coverage > 0.0 && result.is_ok() {
                    result = area.draw_pixel((x, y), &BLACK.mix(coverage.min(1.0) as f64));
                }
            });
        }
        pen += font.h_advance(id);
        prev = Some(id);
    }
    result?;
    Ok(())
}

/// Tick labels and axis labels around the plotting area of `chart` (pixels of `area`); the
/// axis labels sit at the outer edges of the label areas, `label_areas` (below, left) pixels
/// away from the plot.
pub(super) fn draw_axis_text(
    area: &Area,
    chart: &ChartPixels,
    (x_label, y_label): (&str, &str),
    label_areas: (i32, i32),
) -> Drawn {
    let ChartPixels {
        plot,
        x_ticks,
        y_ticks,
    } = chart;
    let centre = ((plot.x0 + plot.x1) / 2, (plot.y0 + plot.y1) / 2);
    for (x, label) in x_ticks {
        let pos = (*x, plot.y1 + 2 * TICK_LEN);
        draw_text(
            area,
            label,
            pos,
            TICK_FONT,
            (HPos::Center, VPos::Top),
            Dir::Across,
        )?;
    }
    for (y, label) in y_ticks {
        let pos = (plot.x0 - 1 - 2 * TICK_LEN, *y);
        draw_text(
            area,
            label,
            pos,
            TICK_FONT,
            (HPos::Right, VPos::Center),
            Dir::Across,
        )?;
    }
    let pos = (centre.0, plot.y1 + label_areas.0);
    draw_text(
        area,
        x_label,
        pos,
        LABEL_FONT,
        (HPos::Center, VPos::Bottom),
        Dir::Across,
    )?;
    let pos = (plot.x0 - label_areas.1, centre.1);
    draw_text(
        area,
        y_label,
        pos,
        LABEL_FONT,
        (HPos::Center, VPos::Top),
        Dir::Up,
    )
}

/// Where a chart landed, in pixels of the area it is drawn in.
pub(super) struct ChartPixels {
    pub(super) plot: PixelRect,
    pub(super) x_ticks: Vec<(i32, String)>,
    pub(super) y_ticks: Vec<(i32, String)>,
}

/// The plotting area of `chart` in pixels of `area`, and the pixel of each tick of `x` and `y`.
pub(super) fn chart_pixels(
    area: &Area,
    chart: &ChartContext<BitMapBackend, Cartesian2d<Axis, Axis>>,
    x: &Axis,
    y: &Axis,
) -> ChartPixels {
    let (bx, by) = area.get_base_pixel();
    let (xr, yr) = chart.plotting_area().get_pixel_range();
    let rect = PixelRect {
        x0: xr.start - bx,
        y0: yr.start - by,
        x1: xr.end - bx,
        y1: yr.end - by,
    };
    let x_ticks = x
        .ticks
        .iter()
        .map(|&v| (chart.backend_coord(&(v, y.lo)).0 - bx, x.label(v)))
        .collect();
    let y_ticks = y
        .ticks
        .iter()
        .map(|&v| (chart.backend_coord(&(x.lo, v)).1 - by, y.label(v)))
        .collect();
    ChartPixels {
        plot: rect,
        x_ticks,
        y_ticks,
    }
}

/// Render into an RGB buffer with `draw`, encode it as PNG and write it atomically to `path`.
pub(super) fn render_png(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&Area) -> Drawn,
) -> Result<()> {
    write_atomic(path, &render_png_bytes(path, size, draw)?)
}

/// [`render_png`]'s PNG bytes, not written (`path` names the file in errors).
pub(super) fn render_png_bytes(
    path: &Path,
    (w, h): (u32, u32),
    draw: impl FnOnce(&Area) -> Drawn,
) -> Result<Vec<u8>> {
    register_font().map_err(|e| plot_error(path, e))?;
    let mut rgb = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        let drawn = root
            .fill(&WHITE)
            .map_err(Into::into)
            .and_then(|()| draw(&root))
            .and_then(|()| root.present().map_err(Into::into));
        drawn.map_err(|e| plot_error(path, e))?;
    }
    encode_png(&rgb, (w, h)).map_err(|e| plot_error(path, e))
}

pub(super) fn encode_png(
    rgb: &[u8],
    (w, h): (u32, u32),
) -> std::result::Result<Vec<u8>, png::EncodingError> {
    let mut bytes = Vec::new();
    let mut enc = png::Encoder::new(&mut bytes, w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    // png 0.17's encoder defaults to its fast level; zlib's default level with per-row filters
    // writes the report's field maps 3× smaller, pixels unchanged.
    enc.set_compression(png::Compression::Default);
    enc.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
    let mut writer = enc.write_header()?;
    writer.write_image_data(rgb)?;
    writer.finish()?;
    Ok(bytes)
}
