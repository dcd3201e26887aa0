//! Figures for reports, written as PNG files: line plots (named series against a shared x axis,
//! with axes, ticks, axis labels and a legend) and cell fields as heat maps (viridis, both axes
//! in metres with the bottom of the bed at the bottom, and a colour bar), alone or as panels side
//! by side in one image.
//!
//! The figures are drawn with the `plotters` crate, not on a hand-made canvas like the snapshot
//! maps of [`crate::output`] (whose 8×8 glyphs suit a frame of a movie, not a figure in a paper):
//! chart layout, the mapping from data to pixels, axes, tick marks, grid lines, line and point
//! series, the heat-map cells and the colour-bar gradient are `plotters` elements. Only the part
//! of `plotters` used here is compiled in: the bitmap backend drawing into memory, line and point
//! series, the viridis colour map and fonts loaded from bytes (`ab_glyph`).
//!
//! Text is set in DejaVu Sans, embedded in the binary (`assets/fonts/`), so a figure renders the
//! same on a headless CI machine without installed fonts or fontconfig as on a desktop. Titles,
//! tick labels, axis labels and legend names are typeset here with `ab_glyph` (the rasteriser
//! `plotters` itself uses) and drawn as anti-aliased pixels into the `plotters` drawing area:
//! `plotters`' own `ab_glyph` text places each glyph without its left side bearing, which makes
//! the letter spacing visibly uneven ("TFM" runs together). `plotters` still draws the axes,
//! tick marks, grid, series, markers, heat-map cells and colour-bar gradient.
//!
//! The image is rendered into memory, encoded with the `png` crate and written with
//! [`write_atomic`], so a reader never sees a half-written figure. Every error is an
//! [`Error::Output`] naming the file.

use std::error::Error as StdError;
use std::path::Path;
use std::sync::OnceLock;

use ab_glyph::{point, Font, FontRef, PxScale, ScaleFont};
use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use crate::output::write_atomic;
use crate::{Error, Result};

/// Grouped bar charts on a log axis (the stress budget, issue 27).
mod budget;
pub use budget::{bar_chart_log, BarChart, BarGroup};

/// Width and height in pixels of a [`line_plot`] image.
pub const LINE_PLOT_SIZE: (u32, u32) = (800, 500);
/// Width and height in pixels of one panel of a [`field_maps`] image (and of a [`field_map`]).
pub const FIELD_MAP_PANEL_SIZE: (u32, u32) = (520, 620);

/// The Okabe–Ito palette (Wong, Nature Methods 8, 441, 2011): eight colours that stay distinct
/// for the common forms of colour blindness. Ordered so that the first series get the colours
/// with the most contrast on white; yellow, the faintest, comes last. Series beyond eight reuse
/// the colours in order.
pub const PALETTE: [[u8; 3]; 8] = [
    [0, 114, 178],   // blue
    [213, 94, 0],    // vermillion
    [0, 158, 115],   // bluish green
    [204, 121, 167], // reddish purple
    [230, 159, 0],   // orange
    [86, 180, 233],  // sky blue
    [0, 0, 0],       // black
    [240, 228, 66],  // yellow
];

/// Colour of cells whose value is not finite (NaN/Inf): outside viridis, as in the snapshots, so
/// a diverged cell stands out.
pub const NON_FINITE_COLOUR: [u8; 3] = [255, 0, 255];

/// Colour of series `k`: the palette, cycled.
fn series_colour(k: usize) -> RGBColor {
    let [r, g, b] = PALETTE[k % PALETTE.len()];
    RGBColor(r, g, b)
}

/// How a [`Series`] is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeriesStyle {
    /// Straight segments between consecutive points.
    Line,
    /// A filled circle at each point.
    Points,
    /// Both: segments and a circle at each point.
    LineAndPoints,
}

/// One named data series of a [`LinePlot`].
#[derive(Debug, Clone)]
pub struct Series {
    /// Name shown in the legend.
    pub name: String,
    /// `(x, y)` in SI units, drawn in the given order. A point with a non-finite coordinate is
    /// skipped and breaks the line there, so a gap in the data stays visible.
    pub points: Vec<(f64, f64)>,
    pub style: SeriesStyle,
}

/// A line plot: series against shared axes, for [`line_plot`].
#[derive(Debug, Clone)]
pub struct LinePlot {
    /// Figure title, centred above the plot.
    pub title: String,
    /// Axis labels; give the unit, e.g. `"t (s)"`.
    pub x_label: String,
    pub y_label: String,
    /// Series in legend order; each gets the next [`PALETTE`] colour.
    pub series: Vec<Series>,
    /// `(low, high)` of each axis. `None` fits the finite data (within the other axis' given
    /// range, if any) with a 5 % margin on each side. Data outside the range is clipped at the
    /// plot's edge.
    pub x_range: Option<(f64, f64)>,
    pub y_range: Option<(f64, f64)>,
}

/// A cell field on a uniform grid, for [`field_map`] and [`field_maps`].
#[derive(Debug, Clone)]
pub struct FieldMap<'a> {
    /// Panel title, centred above the map.
    pub title: String,
    /// Cells across (x) and up (y).
    pub nx: usize,
    pub ny: usize,
    /// Cell width and height (m); the map keeps the bed's aspect ratio.
    pub dx: f64,
    pub dy: f64,
    /// `nx * ny` cell values, row-major: cell `(i, j)` at `i + j * nx`, `j = 0` the bottom row.
    pub values: &'a [f32],
    /// Values mapped to the two ends of viridis; values beyond them take the end colours.
    /// Non-finite values are drawn in [`NON_FINITE_COLOUR`].
    pub vmin: f64,
    pub vmax: f64,
    /// Label of the colour bar; give the unit, e.g. `"p (Pa)"`.
    pub colour_bar_label: String,
}

/// Write `plot` as a PNG of [`LINE_PLOT_SIZE`] to `path`: axes with ticks and labels, a light
/// grid at the ticks, the series in [`PALETTE`] colours and a legend with every series name to
/// the right of the plot.
pub fn line_plot(path: &Path, plot: &LinePlot) -> Result<()> {
    let ranges = line_plot_ranges(plot).map_err(|e| plot_error(path, e))?;
    render_png(path, LINE_PLOT_SIZE, |root| {
        draw_line_plot(root, plot, ranges)
    })
}

/// Write `plots` as panels of one PNG to `path`, stacked top to bottom, each
/// [`LINE_PLOT_SIZE`] and drawn as by [`line_plot`] (for quantities of different units against
/// one time axis: give the panels the same `x_range`).
pub fn line_plots(path: &Path, plots: &[LinePlot]) -> Result<()> {
    if plots.is_empty() {
        return Err(plot_error(path, "no plot to draw"));
    }
    let ranges = plots
        .iter()
        .map(line_plot_ranges)
        .collect::<std::result::Result<Vec<_>, _>>()
        .map_err(|e| plot_error(path, e))?;
    let size = (LINE_PLOT_SIZE.0, plots.len() as u32 * LINE_PLOT_SIZE.1);
    render_png(path, size, |root| {
        for ((panel, plot), range) in root
            .split_evenly((plots.len(), 1))
            .iter()
            .zip(plots)
            .zip(ranges)
        {
            draw_line_plot(panel, plot, range)?;
        }
        Ok(())
    })
}

/// Write `map` as a PNG of [`FIELD_MAP_PANEL_SIZE`] to `path`: the field as a viridis heat map
/// with x and y in metres and a colour bar with ticks and its label.
pub fn field_map(path: &Path, map: &FieldMap) -> Result<()> {
    field_maps(path, std::slice::from_ref(map), 1)
}

/// Write `maps` as panels of one PNG to `path`, filled row by row with `columns` panels a row
/// (fewer if there are fewer maps), each panel [`FIELD_MAP_PANEL_SIZE`] and drawn as by
/// [`field_map`] with its own colour bar. For comparing models side by side, give the maps the
/// same `vmin`/`vmax`.
pub fn field_maps(path: &Path, maps: &[FieldMap], columns: usize) -> Result<()> {
    let (columns, rows) = panel_grid(maps.len(), columns).map_err(|e| plot_error(path, e))?;
    for (k, map) in maps.iter().enumerate() {
        validate_map(map).map_err(|e| plot_error(path, format!("map {k}: {e}")))?;
    }
    let size = (
        columns as u32 * FIELD_MAP_PANEL_SIZE.0,
        rows as u32 * FIELD_MAP_PANEL_SIZE.1,
    );
    render_png(path, size, |root| {
        for (panel, map) in root.split_evenly((rows, columns)).iter().zip(maps) {
            draw_field_panel(panel, map)?;
        }
        Ok(())
    })
}

// ---------------------------------------------------------------------------------------------
// Rendering, fonts and encoding

/// Family under which the embedded font is registered with `plotters`: the one its mesh uses
/// by default for tick labels.
const FONT_FAMILY: &str = "sans-serif";
static FONT_TTF: &[u8] = include_bytes!("../assets/fonts/DejaVuSans.ttf");

const TITLE_FONT: f64 = 22.0;
const LABEL_FONT: f64 = 17.0;
const TICK_FONT: f64 = 14.0;
const LEGEND_FONT: f64 = 15.0;
/// Tick mark length; tick labels sit twice as far from the axis (as `plotters` places its own).
/// Set on every mesh: `plotters` would scale it with the plotting area, which leaves the thin
/// colour bar with ticks one pixel long.
const TICK_LEN: i32 = 5;

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
/// Drawing errors come from `plotters` (its own error types) or from validation (text).
type Drawn = std::result::Result<(), Box<dyn StdError>>;

fn plot_error(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Output(format!("cannot plot '{}': {e}", path.display()))
}

/// Register the embedded font with `plotters` once per process (it keeps a global table). The
/// mesh still lays out and "draws" its tick labels, empty here, and needs a font for that.
fn register_font() -> std::result::Result<(), String> {
    static REGISTERED: OnceLock<std::result::Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, FONT_TTF)
                .map_err(|_| "the embedded font does not load".to_string())
        })
        .clone()
}

/// Tick-label formatter for the `plotters` mesh: the labels are drawn by [`draw_text`].
fn no_label(_: &f64) -> String {
    String::new()
}

// ---------------------------------------------------------------------------------------------
// Text

/// The embedded font, parsed once.
fn font() -> std::result::Result<&'static FontRef<'static>, String> {
    static FONT: OnceLock<Option<FontRef<'static>>> = OnceLock::new();
    FONT.get_or_init(|| FontRef::try_from_slice(FONT_TTF).ok())
        .as_ref()
        .ok_or_else(|| "the embedded font does not load".to_string())
}

/// Direction of a line of text: left to right, or bottom to top (a y-axis label).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Dir {
    Across,
    Up,
}

/// Advance width in pixels of `text` at `size` (the font's pixel height), kerning included.
fn text_width(text: &str, size: f64) -> std::result::Result<f64, String> {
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
fn draw_text(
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
fn draw_axis_text(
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
struct ChartPixels {
    plot: PixelRect,
    x_ticks: Vec<(i32, String)>,
    y_ticks: Vec<(i32, String)>,
}

/// The plotting area of `chart` in pixels of `area`, and the pixel of each tick of `x` and `y`.
fn chart_pixels(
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
fn render_png(path: &Path, (w, h): (u32, u32), draw: impl FnOnce(&Area) -> Drawn) -> Result<()> {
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
    let png = encode_png(&rgb, (w, h)).map_err(|e| plot_error(path, e))?;
    write_atomic(path, &png)
}

fn encode_png(rgb: &[u8], (w, h): (u32, u32)) -> std::result::Result<Vec<u8>, png::EncodingError> {
    let mut bytes = Vec::new();
    let mut enc = png::Encoder::new(&mut bytes, w, h);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    let mut writer = enc.write_header()?;
    writer.write_image_data(rgb)?;
    writer.finish()?;
    Ok(bytes)
}

// ---------------------------------------------------------------------------------------------
// Ticks

/// A linear axis `lo..hi` with its own tick positions. The ticks are chosen here rather than by
/// `plotters` so that each label can be given exactly the decimals the tick step needs.
#[derive(Clone)]
struct Axis {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
    step: f64,
}

impl Axis {
    /// `lo..hi` with the most "nice" ticks (1, 2 or 5 × 10^k apart) that are at most `max`.
    /// An axis without ticks where the range cannot carry labels (empty, not finite, or too
    /// narrow for its magnitude to tell the ticks apart).
    fn new(lo: f64, hi: f64, max: usize) -> Axis {
        let span = hi - lo;
        if !(span > 0.0 && span.is_finite() && lo.abs().max(hi.abs()) / span < 1e12) {
            return Axis {
                lo,
                hi,
                ticks: Vec::new(),
                step: 1.0,
            };
        }
        let max = max.max(2) as i64;
        // Tolerate rounding so that a tick at a range end is kept.
        let count = |step: f64| {
            let slack = step * 1e-9;
            (
                ((lo - slack) / step).ceil() as i64,
                ((hi + slack) / step).floor() as i64,
            )
        };
        let mut decade = 10f64.powf((span / max as f64).log10().floor() - 1.0);
        let step = 'search: loop {
            for m in [1.0, 2.0, 5.0] {
                let (first, last) = count(m * decade);
                if last - first < max {
                    break 'search m * decade;
                }
            }
            decade *= 10.0;
        };
        let (first, last) = count(step);
        let ticks = (first..=last).map(|k| k as f64 * step).collect();
        Axis {
            lo,
            hi,
            ticks,
            step,
        }
    }

    /// Label of tick `v`: as many decimals as the step needs; for very large or very small
    /// magnitudes, scientific notation with the exponent of the largest magnitude on the axis
    /// for every tick, so the labels compare at a glance.
    fn label(&self, v: f64) -> String {
        let step_exp = (self.step.log10() + 1e-9).floor() as i32;
        let magnitude = self.lo.abs().max(self.hi.abs());
        // A tick at zero computed as k * step is exactly zero; keep "-0" out.
        let v = if v == 0.0 { 0.0 } else { v };
        if !(1e-3..1e6).contains(&magnitude) {
            if v == 0.0 {
                return "0".to_string();
            }
            let exp = (magnitude.log10() + 1e-9).floor() as i32;
            let decimals = (exp - step_exp).max(0) as usize;
            format!("{:.*}e{exp}", decimals, v / 10f64.powi(exp))
        } else {
            format!("{:.*}", (-step_exp).max(0) as usize, v)
        }
    }
}

impl Ranged for Axis {
    // Labels always come from `Axis::label` through the mesh's label formatters.
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, v: &f64, limit: (i32, i32)) -> i32 {
        // Same rounding as plotters' own f64 axes.
        let t = (v - self.lo) / (self.hi - self.lo);
        let len = (limit.1 - limit.0) as f64;
        if len >= 0.0 {
            limit.0 + (len * t + 1e-3).floor() as i32
        } else {
            limit.0 + (len * t - 1e-3).ceil() as i32
        }
    }

    fn key_points<H: KeyPointHint>(&self, hint: H) -> Vec<f64> {
        // Bold (tick) points only: no light grid between the ticks.
        if hint.max_num_points() == 0 || hint.weight().allow_light_points() {
            Vec::new()
        } else {
            self.ticks.clone()
        }
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

// ---------------------------------------------------------------------------------------------
// Line plots

/// Height of the title band at the top of a line plot.
const LINE_TITLE_H: u32 = 40;
const LINE_MARGIN: u32 = 12;
const LINE_X_LABEL_AREA: u32 = 56;
const LINE_WIDTH: u32 = 2;
const POINT_RADIUS: i32 = 4;
/// Legend: sample width, gap before the name, padding inside the frame, row height.
const LEGEND_SAMPLE: i32 = 30;
const LEGEND_GAP: i32 = 8;
const LEGEND_PAD: i32 = 8;
const LEGEND_ROW: i32 = 24;

type Range2 = ((f64, f64), (f64, f64));

fn valid_range(name: &str, (lo, hi): (f64, f64)) -> std::result::Result<(f64, f64), String> {
    if lo.is_finite() && hi.is_finite() && lo < hi && (hi - lo).is_finite() {
        Ok((lo, hi))
    } else {
        Err(format!(
            "{name} spans ({lo}, {hi}), not a finite increasing range"
        ))
    }
}

/// The axis ranges of `plot`: the given ones, else fitted to the finite data.
fn line_plot_ranges(plot: &LinePlot) -> std::result::Result<Range2, String> {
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
fn fitted_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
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
type Clipped = ((f64, f64), (f64, f64), bool, bool);

/// The part of segment `a`–`b` inside the box (Liang–Barsky), with whether each end was moved.
/// `plotters` does not clip to the plotting area, so data outside a given range would otherwise
/// be drawn over the axes.
fn clip_segment(a: (f64, f64), b: (f64, f64), ((x0, x1), (y0, y1)): Range2) -> Option<Clipped> {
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
fn line_runs(points: &[(f64, f64)], range: Range2) -> Vec<Vec<(f64, f64)>> {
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

fn draw_line_plot(root: &Area, plot: &LinePlot, range: Range2) -> Drawn {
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
fn y_label_area(axis: &Axis) -> std::result::Result<u32, String> {
    let mut widest = 0.0f64;
    for &v in &axis.ticks {
        widest = widest.max(text_width(&axis.label(v), TICK_FONT)?);
    }
    Ok(widest.ceil() as u32 + 2 * TICK_LEN as u32 + 12 + LABEL_FONT as u32)
}

/// Width of the legend column: the longest name plus sample, gaps and frame; none without
/// series.
fn legend_width(series: &[Series], w: u32) -> std::result::Result<u32, String> {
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
fn draw_legend_frame(area: &Area, rows: usize) -> std::result::Result<i32, Box<dyn StdError>> {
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
fn draw_legend(area: &Area, series: &[Series]) -> Drawn {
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
fn draw_title(area: &Area, title: &str, size: f64) -> Drawn {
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

// ---------------------------------------------------------------------------------------------
// Field maps

/// Field-map panel layout (pixels): title band, label areas, colour bar and its label area.
const MAP_TITLE_H: i32 = 44;
const MAP_MARGIN: i32 = 12;
const MAP_X_LABEL_AREA: i32 = 56;
const MAP_Y_LABEL_AREA: i32 = 62;
const BAR_GAP: i32 = 18;
const BAR_W: i32 = 22;
const BAR_LABEL_AREA: i32 = 66;

/// A pixel rectangle: `x0..x1` × `y0..y1` (ends exclusive), `y` down.
#[derive(Debug, Clone, Copy, PartialEq)]
struct PixelRect {
    x0: i32,
    y0: i32,
    x1: i32,
    y1: i32,
}

/// Where a panel of `size` puts the map (largest rectangle of the bed's aspect ratio
/// `width / height` that fits) and the colour bar (right of it, same height).
fn panel_layout((pw, ph): (u32, u32), aspect: f64) -> (PixelRect, PixelRect) {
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

fn validate_map(map: &FieldMap) -> std::result::Result<(), String> {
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
fn panel_grid(n: usize, columns: usize) -> std::result::Result<(usize, usize), String> {
    if n == 0 {
        return Err("no maps to draw".into());
    }
    if columns == 0 {
        return Err("zero columns".into());
    }
    let columns = columns.min(n);
    Ok((columns, n.div_ceil(columns)))
}

fn viridis(value: f64, vmin: f64, vmax: f64) -> RGBColor {
    if value.is_finite() {
        ViridisRGB.get_color_normalized(value, vmin, vmax)
    } else {
        let [r, g, b] = NON_FINITE_COLOUR;
        RGBColor(r, g, b)
    }
}

fn draw_field_panel(panel: &Area, map: &FieldMap) -> Drawn {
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

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::PathBuf;
    use std::sync::atomic::{AtomicU64, Ordering};

    /// A fresh folder under the system temporary folder.
    fn temp_dir(tag: &str) -> PathBuf {
        static N: AtomicU64 = AtomicU64::new(0);
        let n = N.fetch_add(1, Ordering::Relaxed);
        let dir =
            std::env::temp_dir().join(format!("fluidbed_plot_{tag}_{}_{n}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    /// A decoded RGB image.
    struct Image {
        w: u32,
        h: u32,
        rgb: Vec<u8>,
    }

    impl Image {
        fn read(path: &Path) -> Image {
            let file = std::fs::File::open(path).unwrap();
            let mut reader = png::Decoder::new(file).read_info().unwrap();
            let mut rgb = vec![0; reader.output_buffer_size()];
            let info = reader.next_frame(&mut rgb).unwrap();
            assert_eq!(info.color_type, png::ColorType::Rgb);
            assert_eq!(info.bit_depth, png::BitDepth::Eight);
            rgb.truncate(info.buffer_size());
            Image {
                w: info.width,
                h: info.height,
                rgb,
            }
        }

        fn pixel(&self, x: i32, y: i32) -> [u8; 3] {
            let k = (y as usize * self.w as usize + x as usize) * 3;
            [self.rgb[k], self.rgb[k + 1], self.rgb[k + 2]]
        }

        /// Pixels in `x0..x1` × `y0..y1` for which `pred` holds.
        fn count(
            &self,
            (x0, x1): (i32, i32),
            (y0, y1): (i32, i32),
            pred: impl Fn([u8; 3]) -> bool,
        ) -> usize {
            (y0..y1)
                .flat_map(|y| (x0..x1).map(move |x| (x, y)))
                .filter(|&(x, y)| pred(self.pixel(x, y)))
                .count()
        }

        /// Dark grey to black pixels: text (and axes, where a region includes them).
        fn ink(&self, xs: (i32, i32), ys: (i32, i32)) -> usize {
            self.count(xs, ys, |p| p.iter().all(|&c| c < 110))
        }
    }

    fn close(a: [u8; 3], b: [u8; 3], tol: u8) -> bool {
        a.iter().zip(b).all(|(&x, y)| x.abs_diff(y) <= tol)
    }

    fn sample_plot(title: &str) -> LinePlot {
        let t: Vec<f64> = (0..=40).map(|k| k as f64 * 0.05).collect();
        LinePlot {
            title: title.to_string(),
            x_label: "t (s)".to_string(),
            y_label: "Δp (Pa)".to_string(),
            series: vec![
                Series {
                    name: "TFM".to_string(),
                    points: t
                        .iter()
                        .map(|&t| (t, 4000.0 + 300.0 * (4.0 * t).sin()))
                        .collect(),
                    style: SeriesStyle::Line,
                },
                Series {
                    name: "DDPM + KTGF".to_string(),
                    // A NaN in the middle: skipped, the line is broken there.
                    points: t
                        .iter()
                        .map(|&t| {
                            (
                                t,
                                if t == 1.0 {
                                    f64::NAN
                                } else {
                                    3800.0 + 200.0 * t
                                },
                            )
                        })
                        .collect(),
                    style: SeriesStyle::LineAndPoints,
                },
                Series {
                    name: "experiment".to_string(),
                    points: vec![(0.25, 4100.0), (0.75, 3900.0), (1.5, 4200.0)],
                    style: SeriesStyle::Points,
                },
            ],
            x_range: None,
            y_range: None,
        }
    }

    #[test]
    fn line_plot_has_axes_legend_and_series_colours() {
        let dir = temp_dir("line");
        let path = dir.join("line.png");
        let plot = sample_plot("Pressure drop");
        line_plot(&path, &plot).unwrap();
        let img = Image::read(&path);
        assert_eq!((img.w, img.h), LINE_PLOT_SIZE);
        let (w, h) = (img.w as i32, img.h as i32);

        for (k, &colour) in PALETTE.iter().enumerate().take(plot.series.len()) {
            let n = img.count((0, w), (0, h), |p| p == colour);
            assert!(n > 30, "series {k}: {n} pixels of its colour");
        }
        // Text in the title band, the legend's name column, under the x axis (its label, below
        // the tick labels) and left of the y axis (its label, left of the tick labels).
        assert!(img.ink((0, w), (0, LINE_TITLE_H as i32)) > 50, "title");
        let legend_w = legend_width(&plot.series, LINE_PLOT_SIZE.0).unwrap() as i32;
        let name_x0 = w - legend_w + LEGEND_PAD + LEGEND_SAMPLE + LEGEND_GAP / 2;
        let legend_y = LINE_TITLE_H as i32 + LINE_MARGIN as i32;
        let legend_y1 = legend_y + 3 * LEGEND_ROW + 2 * LEGEND_PAD;
        assert!(
            img.ink((name_x0, w), (legend_y, legend_y1)) > 100,
            "legend names"
        );
        let plot_bottom = h - LINE_MARGIN as i32 - LINE_X_LABEL_AREA as i32;
        let x_label_band = (h - LINE_MARGIN as i32 - 22, h);
        assert!(img.ink((0, w - legend_w), x_label_band) > 30, "x label");
        assert!(
            img.ink(
                (0, LINE_MARGIN as i32 + 22),
                (LINE_TITLE_H as i32, plot_bottom)
            ) > 30,
            "y label"
        );
    }

    #[test]
    fn stacked_panels_each_hold_their_plot() {
        let dir = temp_dir("stacked");
        let path = dir.join("stacked.png");
        let top = sample_plot("Top");
        let mut bottom = sample_plot("Bottom");
        bottom.series.truncate(1);
        line_plots(&path, &[top, bottom]).unwrap();
        let img = Image::read(&path);
        assert_eq!((img.w, img.h), (LINE_PLOT_SIZE.0, 2 * LINE_PLOT_SIZE.1));
        let (w, half) = (img.w as i32, LINE_PLOT_SIZE.1 as i32);
        // The second series is the top panel's only: its colour is drawn above the middle and
        // not below; the first is in both, and both panels have a title.
        let second = PALETTE[1];
        assert!(img.count((0, w), (0, half), |p| p == second) > 30);
        assert_eq!(img.count((0, w), (half, 2 * half), |p| p == second), 0);
        assert!(img.count((0, w), (half, 2 * half), |p| p == PALETTE[0]) > 30);
        for y0 in [0, half] {
            assert!(
                img.ink((0, w), (y0, y0 + LINE_TITLE_H as i32)) > 50,
                "title"
            );
        }
        assert!(line_plots(&dir.join("none.png"), &[]).is_err());
    }

    #[test]
    fn text_pixels_come_from_the_text() {
        // Without a title the title band is blank: the ink found above is the title's.
        let dir = temp_dir("notitle");
        let path = dir.join("line.png");
        line_plot(&path, &sample_plot("")).unwrap();
        let img = Image::read(&path);
        assert_eq!(img.ink((0, img.w as i32), (0, LINE_TITLE_H as i32)), 0);
    }

    /// Draw `text` with `draw_text` into a white in-memory image.
    fn typeset(size: (u32, u32), text: &str, pos: (i32, i32), dir: Dir) -> Image {
        register_font().unwrap();
        let mut rgb = vec![0u8; size.0 as usize * size.1 as usize * 3];
        {
            let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
            root.fill(&WHITE).unwrap();
            let anchor = (HPos::Left, VPos::Center);
            draw_text(&root, text, pos, 20.0, anchor, dir).unwrap();
            root.present().unwrap();
        }
        Image {
            w: size.0,
            h: size.1,
            rgb,
        }
    }

    #[test]
    fn text_is_drawn_in_its_box() {
        let name = "Hernández-Jiménez";
        let width = text_width(name, 20.0).unwrap() as i32;
        let dark = |p: [u8; 3]| p.iter().all(|&c| c < 200);
        // Across: ink from the anchor to the end of the advance, centred on the anchor's row.
        let img = typeset((300, 60), name, (20, 30), Dir::Across);
        let cols: Vec<i32> = (0..300)
            .filter(|&x| img.count((x, x + 1), (0, 60), dark) > 0)
            .collect();
        let (first, last) = (cols[0], *cols.last().unwrap());
        assert!((20..=23).contains(&first), "first ink column {first}");
        assert!(
            (20 + width - 4..=20 + width).contains(&last),
            "last ink column {last}"
        );
        let h_rows: Vec<i32> = (0..60)
            .filter(|&y| img.count((20, 34), (y, y + 1), dark) > 0)
            .collect();
        let centre = (h_rows[0] + h_rows.last().unwrap()) as f64 / 2.0;
        assert!(
            (centre - 30.0).abs() <= 1.0,
            "capital H centred at row {centre}"
        );
        // Up: the same text turned a quarter turn, running upwards from the anchor.
        let img = typeset((60, 300), name, (30, 280), Dir::Up);
        let rows: Vec<i32> = (0..300)
            .filter(|&y| img.count((0, 60), (y, y + 1), dark) > 0)
            .collect();
        let (top, bottom) = (rows[0], *rows.last().unwrap());
        assert!((277..=280).contains(&bottom), "last ink row {bottom}");
        assert!(
            (280 - width..=280 - width + 4).contains(&top),
            "first ink row {top}"
        );
    }

    #[test]
    fn clipping_keeps_lines_inside_the_box() {
        let range = ((0.0, 1.0), (0.0, 1.0));
        let runs = line_runs(
            &[
                (-1.0, 0.5),
                (0.5, 0.5),
                (0.75, 0.25),
                (f64::NAN, 0.0),
                (0.5, 0.5),
                (0.5, 2.0),
            ],
            range,
        );
        assert_eq!(
            runs,
            vec![
                vec![(0.0, 0.5), (0.5, 0.5), (0.75, 0.25)],
                vec![(0.5, 0.5), (0.5, 1.0)],
            ]
        );
        assert!(line_runs(&[(2.0, 2.0), (3.0, 3.0)], range).is_empty());
    }

    #[test]
    fn ranges_fit_the_finite_data_with_a_margin() {
        let mut plot = sample_plot("");
        plot.series = vec![Series {
            name: "a".into(),
            points: vec![(0.0, 10.0), (f64::NAN, 1e9), (2.0, 20.0)],
            style: SeriesStyle::Line,
        }];
        let ((x0, x1), (y0, y1)) = line_plot_ranges(&plot).unwrap();
        assert!((x0 + 0.1).abs() < 1e-12 && (x1 - 2.1).abs() < 1e-12);
        assert!((y0 - 9.5).abs() < 1e-12 && (y1 - 20.5).abs() < 1e-12);
        plot.x_range = Some((1.0, 1.0));
        assert!(line_plot_ranges(&plot).is_err());
        // Data too wide for f64 is refused rather than drawn on an infinite axis.
        plot.x_range = None;
        plot.series[0].points = vec![(-1e308, 0.0), (1e308, 1.0)];
        assert!(line_plot_ranges(&plot).is_err());
    }

    #[test]
    fn tick_labels_have_the_decimals_of_the_step() {
        let t = Axis::new(0.0, 0.3, 7);
        let labels: Vec<_> = t.ticks.iter().map(|&v| t.label(v)).collect();
        assert_eq!(
            labels,
            ["0.00", "0.05", "0.10", "0.15", "0.20", "0.25", "0.30"]
        );
        let t = Axis::new(-0.3, 0.3, 4);
        let labels: Vec<_> = t.ticks.iter().map(|&v| t.label(v)).collect();
        assert_eq!(labels, ["-0.2", "0.0", "0.2"]);
        let t = Axis::new(3450.0, 4320.0, 6);
        let labels: Vec<_> = t.ticks.iter().map(|&v| t.label(v)).collect();
        assert_eq!(labels, ["3600", "3800", "4000", "4200"]);
        let t = Axis::new(-3.4e-5, 2.9e-4, 6);
        let labels: Vec<_> = t.ticks.iter().map(|&v| t.label(v)).collect();
        assert_eq!(
            labels,
            ["0", "0.5e-4", "1.0e-4", "1.5e-4", "2.0e-4", "2.5e-4"]
        );
        let t = Axis::new(1e7, 3e7, 5);
        assert_eq!(t.label(2.5e7), "2.5e7");
        // Ranges that cannot carry labels get none (and no endless search for a step).
        assert!(Axis::new(1.0, 1.0, 5).ticks.is_empty());
        assert!(Axis::new(0.0, f64::INFINITY, 5).ticks.is_empty());
        assert!(Axis::new(1e9, 1e9 + 1e-6, 5).ticks.is_empty());
    }

    /// Reference viridis (matplotlib's table) at 0, 0.25, 0.5, 0.75, 1.
    const VIRIDIS_REF: [[u8; 3]; 5] = [
        [68, 1, 84],
        [59, 82, 139],
        [33, 145, 140],
        [94, 201, 98],
        [253, 231, 37],
    ];

    fn sample_map(values: &[f32]) -> FieldMap<'_> {
        FieldMap {
            title: "solids fraction".to_string(),
            nx: 4,
            ny: 6,
            dx: 0.05,
            dy: 0.05,
            values,
            vmin: 0.0,
            vmax: 0.6,
            colour_bar_label: "ε_s (-)".to_string(),
        }
    }

    /// Pixel at the centre of cell (i, j) of `map` drawn in the panel whose top left is `origin`.
    fn cell_centre(map: &FieldMap, origin: (i32, i32), i: usize, j: usize) -> (i32, i32) {
        let aspect = (map.nx as f64 * map.dx) / (map.ny as f64 * map.dy);
        let (r, _) = panel_layout(FIELD_MAP_PANEL_SIZE, aspect);
        let fx = (i as f64 + 0.5) / map.nx as f64;
        let fy = (j as f64 + 0.5) / map.ny as f64;
        (
            origin.0 + r.x0 + (fx * (r.x1 - r.x0) as f64) as i32,
            origin.1 + r.y1 - (fy * (r.y1 - r.y0) as f64) as i32,
        )
    }

    /// Values 0, 0.25, 0.5, 0.75 and 1 of the scale in the four corners and one interior cell,
    /// a NaN in another.
    fn corner_values() -> Vec<f32> {
        let mut v = vec![0.3f32; 24];
        v[0] = 0.0; // bottom left
        v[3] = 0.6; // bottom right
        v[20] = 0.3; // top left
        v[23] = 0.15; // top right
        v[9] = 0.45;
        v[14] = f32::NAN;
        v
    }

    fn check_map_colours(img: &Image, map: &FieldMap, origin: (i32, i32)) {
        let cases = [
            ((0, 0), VIRIDIS_REF[0]),
            ((3, 0), VIRIDIS_REF[4]),
            ((0, 5), VIRIDIS_REF[2]),
            ((3, 5), VIRIDIS_REF[1]),
            ((1, 2), VIRIDIS_REF[3]),
        ];
        for ((i, j), want) in cases {
            let (x, y) = cell_centre(map, origin, i, j);
            let got = img.pixel(x, y);
            assert!(
                close(got, want, 3),
                "cell ({i}, {j}) at ({x}, {y}): {got:?}, want {want:?}"
            );
        }
        let (x, y) = cell_centre(map, origin, 2, 3);
        assert_eq!(img.pixel(x, y), NON_FINITE_COLOUR);
    }

    #[test]
    fn field_map_has_viridis_cells_colour_bar_and_text() {
        let dir = temp_dir("map");
        let path = dir.join("map.png");
        let values = corner_values();
        let map = sample_map(&values);
        field_map(&path, &map).unwrap();
        let img = Image::read(&path);
        assert_eq!((img.w, img.h), FIELD_MAP_PANEL_SIZE);
        check_map_colours(&img, &map, (0, 0));

        let (r, bar) = panel_layout(FIELD_MAP_PANEL_SIZE, 4.0 / 6.0);
        // The colour bar runs from the bottom colour up to the top colour.
        let xc = (bar.x0 + bar.x1) / 2;
        assert!(close(img.pixel(xc, bar.y1 - 3), VIRIDIS_REF[0], 6));
        assert!(close(img.pixel(xc, bar.y0 + 3), VIRIDIS_REF[4], 6));
        let (w, h) = (img.w as i32, img.h as i32);
        assert!(img.ink((0, w), (0, MAP_TITLE_H)) > 50, "title");
        assert!(
            img.ink((r.x0, r.x1), (h - MAP_MARGIN - 24, h)) > 20,
            "x label"
        );
        assert!(img.ink((0, MAP_MARGIN + 24), (r.y0, r.y1)) > 20, "y label");
        assert!(
            img.ink((bar.x1 + 4, w), (bar.y0, bar.y1)) > 60,
            "colour bar ticks and label"
        );
    }

    #[test]
    fn field_maps_lay_panels_in_rows() {
        let dir = temp_dir("maps");
        let path = dir.join("maps.png");
        let values = corner_values();
        let maps = vec![
            sample_map(&values),
            sample_map(&values),
            sample_map(&values),
        ];
        field_maps(&path, &maps, 2).unwrap();
        let img = Image::read(&path);
        let (pw, ph) = FIELD_MAP_PANEL_SIZE;
        assert_eq!((img.w, img.h), (2 * pw, 2 * ph));
        for origin in [(0, 0), (pw as i32, 0), (0, ph as i32)] {
            check_map_colours(&img, &maps[0], origin);
        }
        // The fourth place stays blank.
        assert_eq!(
            img.ink((pw as i32, 2 * pw as i32), (ph as i32, 2 * ph as i32)),
            0
        );
    }

    #[test]
    fn bad_input_is_an_output_error_naming_the_file() {
        let dir = temp_dir("bad");
        let path = dir.join("bad.png");
        let values = vec![0.0f32; 5];
        let err = field_map(&path, &sample_map(&values)).unwrap_err();
        assert!(
            matches!(&err, Error::Output(m) if m.contains("bad.png") && m.contains("5 values"))
        );
        assert!(field_maps(&path, &[], 1).is_err());
        let mut plot = sample_plot("t");
        plot.y_range = Some((f64::NAN, 1.0));
        let err = line_plot(&path, &plot).unwrap_err();
        assert!(matches!(&err, Error::Output(m) if m.contains("bad.png")));
        assert!(!path.exists());
    }
}
