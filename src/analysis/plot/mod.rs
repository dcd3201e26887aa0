//! Figures for reports, written as PNG files: line plots (named series against a shared x axis,
//! with axes, ticks, axis labels and a legend) and cell fields as heat maps (viridis, both axes
//! in metres with the bottom of the bed at the bottom, and a colour bar), alone or as panels side
//! by side in one image.
//!
//! Every picture fluidbed draws comes from here: the report's figures, and a run's solids-fraction
//! snapshots and statistics maps ([`field_map_png`]). They are drawn with the `plotters` crate:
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

use crate::io::output::write_atomic;
use crate::{Error, Result};

mod axis;
/// Grouped bar charts on a log axis (the stress budget, issue 27).
mod budget;
mod line;
mod map;
#[cfg(test)]
mod tests;
mod text;
use axis::*;
pub use budget::{bar_chart_log, BarChart, BarGroup};
use line::*;
use map::*;
use text::*;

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

/// [`field_map`]'s PNG bytes, for a caller that adds text chunks or writes it itself (`path`
/// names the file in errors): the run's snapshots and statistics maps.
pub fn field_map_png(path: &Path, map: &FieldMap) -> Result<Vec<u8>> {
    validate_map(map).map_err(|e| plot_error(path, e))?;
    render_png_bytes(path, FIELD_MAP_PANEL_SIZE, |root| {
        draw_field_panel(root, map)
    })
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
