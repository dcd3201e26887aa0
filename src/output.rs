//! Output writers (SPEC §8): the output folder, atomic file writes, solids-fraction snapshots as
//! PNG with a legend, the probes CSV, `summary.json` and legacy VTK files for ParaView.
//!
//! Every whole-file write goes through [`write_atomic`] (temporary file in the same folder, then
//! rename), so a run killed mid-write never leaves a truncated PNG, JSON or VTK file behind. The
//! probes CSV is the exception: it grows row by row and is flushed after each row, so a killed
//! run keeps every row written so far.

use std::ffi::OsString;
use std::fmt::{Display, LowerExp};
use std::fs::{self, File};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use serde::Serialize;

// ---------------------------------------------------------------------------------------------
// Output folder and atomic writes
// ---------------------------------------------------------------------------------------------

/// Name of the snapshot subfolder inside the output folder.
pub const SNAPSHOT_DIR: &str = "snapshots";

/// Create the output folder `dir` and its `snapshots/` subfolder.
///
/// An existing non-empty folder is refused unless `force` is set (SPEC §8: no silent
/// overwrite). With `force`, existing files are left in place; the files this run writes replace
/// them one by one through atomic renames.
pub fn prepare_out_dir(dir: &Path, force: bool) -> Result<(), String> {
    if dir.exists() {
        if !dir.is_dir() {
            return Err(format!(
                "output path '{}' exists and is not a folder",
                dir.display()
            ));
        }
        let mut entries = fs::read_dir(dir)
            .map_err(|e| format!("cannot read output folder '{}': {e}", dir.display()))?;
        if entries.next().is_some() && !force {
            return Err(format!(
                "output folder '{}' exists and is not empty; pass --force to overwrite it",
                dir.display()
            ));
        }
    }
    let snapshots = dir.join(SNAPSHOT_DIR);
    fs::create_dir_all(&snapshots)
        .map_err(|e| format!("cannot create output folder '{}': {e}", snapshots.display()))
}

/// Path of snapshot number `index` inside the output folder:
/// `snapshots/solids_fraction_NNNNNN.png` (SPEC §8).
pub fn snapshot_png_path(out_dir: &Path, index: usize) -> PathBuf {
    out_dir
        .join(SNAPSHOT_DIR)
        .join(format!("solids_fraction_{index:06}.png"))
}

/// Write `bytes` to `path` atomically: write a temporary file in the same folder, sync it, then
/// rename it over `path` (a rename within one file system is atomic). Readers see either the old
/// file or the complete new one, never a partial file. The temporary file is removed on failure.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let tmp = temp_path(path)?;
    let result = write_synced(&tmp, bytes).and_then(|()| fs::rename(&tmp, path));
    if let Err(e) = result {
        // Best effort: the temporary file may not even exist if creating it failed.
        let _ = fs::remove_file(&tmp);
        return Err(format!("cannot write '{}': {e}", path.display()));
    }
    Ok(())
}

/// A unique hidden sibling of `path`: `.NAME.PID.N.tmp`. The process id and a counter keep
/// concurrent writers (other processes, other threads) from sharing a temporary file.
fn temp_path(path: &Path) -> Result<PathBuf, String> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let name = path
        .file_name()
        .ok_or_else(|| format!("cannot write '{}': not a file path", path.display()))?;
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let mut tmp_name = OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(".{}.{n}.tmp", std::process::id()));
    Ok(path.with_file_name(tmp_name))
}

fn write_synced(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut file = File::create(path)?;
    file.write_all(bytes)?;
    // Sync before the rename so a crash cannot leave a renamed but empty file.
    file.sync_all()
}

/// Format a real number so it parses back to the same value (Rust's shortest round-trip
/// representation), plain in the usual range and in exponent notation for very small or large
/// magnitudes (plain notation would print hundreds of digits there).
fn fmt_real<T: Display + LowerExp + Copy + Into<f64>>(x: T) -> String {
    let a = x.into().abs();
    if a == 0.0 || !a.is_finite() || (1e-4..1e15).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

// ---------------------------------------------------------------------------------------------
// Solids-fraction PNG
// ---------------------------------------------------------------------------------------------

type Rgb = [u8; 3];

const BACKGROUND: Rgb = [255, 255, 255];
const INK: Rgb = [0, 0, 0];
/// Colour of non-finite cells (NaN/Inf): outside the colour map so a diverged cell stands out.
const NON_FINITE: Rgb = [255, 0, 255];

/// Viridis sampled at 9 equally spaced points (perceptually uniform, colour-blind safe, prints
/// legibly in grey); linear interpolation between them is visually indistinguishable from the
/// full table.
const VIRIDIS: [Rgb; 9] = [
    [68, 1, 84],
    [71, 44, 122],
    [59, 81, 139],
    [44, 113, 142],
    [33, 144, 141],
    [39, 173, 129],
    [92, 200, 99],
    [170, 220, 50],
    [253, 231, 37],
];

/// Colour of `t` in 0..1 (clamped) on the viridis map.
fn colormap(t: f32) -> Rgb {
    let t = t.clamp(0.0, 1.0);
    let pos = t * (VIRIDIS.len() - 1) as f32;
    let k = (pos.floor() as usize).min(VIRIDIS.len() - 2);
    let f = pos - k as f32;
    let (a, b) = (VIRIDIS[k], VIRIDIS[k + 1]);
    std::array::from_fn(|c| (a[c] as f32 + f * (b[c] as f32 - a[c] as f32)).round() as u8)
}

/// Colour of a cell value on the fixed scale 0..vmax.
fn cell_colour(value: f32, vmax: f32) -> Rgb {
    if value.is_finite() {
        colormap(value / vmax)
    } else {
        NON_FINITE
    }
}

/// Minimum height of the field in the picture (px); cells are scaled up to reach it.
const MIN_FIELD_PX: usize = 400;
/// Cap on the field width (px) when choosing the scale, so a wide, shallow grid does not
/// produce a gigantic image.
const MAX_FIELD_W_PX: usize = 4000;
const MARGIN: usize = 12;
const TEXT_SCALE: usize = 2;
const GLYPH_W: usize = 5;
const GLYPH_H: usize = 7;
/// Horizontal advance of one character (px): glyph plus one column of spacing.
const ADVANCE: usize = (GLYPH_W + 1) * TEXT_SCALE;
const TEXT_H: usize = GLYPH_H * TEXT_SCALE;
const BAR_GAP: usize = 16;
const BAR_W: usize = 18;
const TICK_LEN: usize = 5;
const CAPTION: &str = "solids fraction";

fn text_width(text: &str) -> usize {
    text.chars().count() * ADVANCE
}

/// Pixel geometry of the snapshot image; shared by the renderer and the tests.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Layout {
    /// Pixels per cell along each axis.
    scale: usize,
    field_x: usize,
    field_y: usize,
    field_w: usize,
    field_h: usize,
    bar_x: usize,
    label_x: usize,
    caption_x: usize,
    width: usize,
    height: usize,
}

impl Layout {
    fn new(nx: usize, ny: usize, labels: &[String], title: &str) -> Self {
        // Integer scale: each cell becomes a crisp block, no resampling blur.
        let scale = MIN_FIELD_PX
            .div_ceil(ny.max(1))
            .min(MAX_FIELD_W_PX / nx.max(1))
            .max(1);
        let (field_x, field_y) = (MARGIN, MARGIN + TEXT_H + MARGIN);
        let (field_w, field_h) = (nx * scale, ny * scale);
        let bar_x = field_x + field_w + BAR_GAP;
        let label_x = bar_x + BAR_W + TICK_LEN + 4;
        let label_w = labels.iter().map(|l| text_width(l)).max().unwrap_or(0);
        let caption_x = label_x + label_w + 8;
        let width = (caption_x + TEXT_H + MARGIN).max(MARGIN + text_width(title) + MARGIN);
        // Tall enough for the vertical caption even on a very shallow field.
        let height = field_y + field_h.max(text_width(CAPTION)) + MARGIN;
        Layout {
            scale,
            field_x,
            field_y,
            field_w,
            field_h,
            bar_x,
            label_x,
            caption_x,
            width,
            height,
        }
    }

    /// Image row of the top edge of cell row `j` (j = 0 is the bottom of the bed).
    fn cell_row_top(&self, ny: usize, j: usize) -> usize {
        self.field_y + (ny - 1 - j) * self.scale
    }
}

/// An RGB 8-bit image in memory; writes outside the image are ignored (clipping).
struct Canvas {
    width: usize,
    height: usize,
    rgb: Vec<u8>,
}

impl Canvas {
    fn new(width: usize, height: usize, fill: Rgb) -> Self {
        Canvas {
            width,
            height,
            rgb: fill.repeat(width * height),
        }
    }

    fn set(&mut self, x: usize, y: usize, c: Rgb) {
        if x < self.width && y < self.height {
            let k = 3 * (x + y * self.width);
            self.rgb[k..k + 3].copy_from_slice(&c);
        }
    }

    fn fill_rect(&mut self, x: usize, y: usize, w: usize, h: usize, c: Rgb) {
        for yy in y..y + h {
            for xx in x..x + w {
                self.set(xx, yy, c);
            }
        }
    }

    /// Horizontal text with its top-left corner at (x, y).
    fn text(&mut self, x: usize, y: usize, text: &str, c: Rgb) {
        self.glyphs(text, c, |u, v| (x + u, y + v));
    }

    /// Text rotated 90° counter-clockwise (reads bottom to top, like a y-axis label), with the
    /// glyph tops facing left at column x and the first character ending at row `y_bottom`.
    fn text_up(&mut self, x: usize, y_bottom: usize, text: &str, c: Rgb) {
        self.glyphs(text, c, |u, v| (x + v, y_bottom.wrapping_sub(u)));
    }

    /// Rasterise `text`; `place` maps text-space pixel (u along the line, v down the glyph) to
    /// image coordinates.
    fn glyphs(&mut self, text: &str, c: Rgb, place: impl Fn(usize, usize) -> (usize, usize)) {
        for (k, ch) in text.chars().enumerate() {
            let rows = glyph(ch);
            for (gy, bits) in rows.iter().enumerate() {
                for gx in 0..GLYPH_W {
                    if bits & (1 << (GLYPH_W - 1 - gx)) == 0 {
                        continue;
                    }
                    for s in 0..TEXT_SCALE * TEXT_SCALE {
                        let u = k * ADVANCE + gx * TEXT_SCALE + s % TEXT_SCALE;
                        let v = gy * TEXT_SCALE + s / TEXT_SCALE;
                        let (x, y) = place(u, v);
                        self.set(x, y, c);
                    }
                }
            }
        }
    }
}

/// 5x7 bitmap glyph of `ch`; lower case is drawn with the upper-case glyph, unknown characters
/// as '?'. Each row is 5 bits, the most significant bit leftmost.
fn glyph(ch: char) -> [u8; 7] {
    match ch.to_ascii_uppercase() {
        ' ' => [0; 7],
        '0' => [
            0b01110, 0b10001, 0b10011, 0b10101, 0b11001, 0b10001, 0b01110,
        ],
        '1' => [
            0b00100, 0b01100, 0b00100, 0b00100, 0b00100, 0b00100, 0b01110,
        ],
        '2' => [
            0b01110, 0b10001, 0b00001, 0b00010, 0b00100, 0b01000, 0b11111,
        ],
        '3' => [
            0b11111, 0b00010, 0b00100, 0b00010, 0b00001, 0b10001, 0b01110,
        ],
        '4' => [
            0b00010, 0b00110, 0b01010, 0b10010, 0b11111, 0b00010, 0b00010,
        ],
        '5' => [
            0b11111, 0b10000, 0b11110, 0b00001, 0b00001, 0b10001, 0b01110,
        ],
        '6' => [
            0b00110, 0b01000, 0b10000, 0b11110, 0b10001, 0b10001, 0b01110,
        ],
        '7' => [
            0b11111, 0b00001, 0b00010, 0b00100, 0b01000, 0b01000, 0b01000,
        ],
        '8' => [
            0b01110, 0b10001, 0b10001, 0b01110, 0b10001, 0b10001, 0b01110,
        ],
        '9' => [
            0b01110, 0b10001, 0b10001, 0b01111, 0b00001, 0b00010, 0b01100,
        ],
        '.' => [0, 0, 0, 0, 0, 0b01100, 0b01100],
        '=' => [0, 0, 0b11111, 0, 0b11111, 0, 0],
        '-' => [0, 0, 0, 0b11111, 0, 0, 0],
        '+' => [0, 0b00100, 0b00100, 0b11111, 0b00100, 0b00100, 0],
        ':' => [0, 0b01100, 0b01100, 0, 0b01100, 0b01100, 0],
        'A' => [
            0b01110, 0b10001, 0b10001, 0b11111, 0b10001, 0b10001, 0b10001,
        ],
        'C' => [
            0b01110, 0b10001, 0b10000, 0b10000, 0b10000, 0b10001, 0b01110,
        ],
        'D' => [
            0b11100, 0b10010, 0b10001, 0b10001, 0b10001, 0b10010, 0b11100,
        ],
        'E' => [
            0b11111, 0b10000, 0b10000, 0b11110, 0b10000, 0b10000, 0b11111,
        ],
        'F' => [
            0b11111, 0b10000, 0b10000, 0b11110, 0b10000, 0b10000, 0b10000,
        ],
        'I' => [
            0b01110, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0b01110,
        ],
        'L' => [
            0b10000, 0b10000, 0b10000, 0b10000, 0b10000, 0b10000, 0b11111,
        ],
        'N' => [
            0b10001, 0b10001, 0b11001, 0b10101, 0b10011, 0b10001, 0b10001,
        ],
        'O' => [
            0b01110, 0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b01110,
        ],
        'R' => [
            0b11110, 0b10001, 0b10001, 0b11110, 0b10100, 0b10010, 0b10001,
        ],
        'S' => [
            0b01111, 0b10000, 0b10000, 0b01110, 0b00001, 0b00001, 0b11110,
        ],
        'T' => [
            0b11111, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100,
        ],
        _ => [0b01110, 0b10001, 0b00001, 0b00010, 0b00100, 0, 0b00100],
    }
}

/// Encode the solids-fraction field as an RGB 8-bit PNG with a legend.
///
/// * `field`: cell-centred solids fraction (dimensionless), row-major, index `i + j*nx`, with
///   `j = 0` the bottom row (gravity along −y); the picture shows the bottom of the bed at the
///   bottom.
/// * `vmax`: top of the FIXED colour scale 0..vmax (the packing limit εmax), so snapshots of one
///   run compare frame by frame; larger values take the top colour. A non-positive or
///   non-finite `vmax` falls back to 1.
/// * `time`: simulated time (s), printed at the top as `t = 1.23 s`.
///
/// Cells are integer-scaled blocks, the field at least 400 px tall. Non-finite cells are magenta.
///
/// # Panics
/// If `field.len() != nx * ny` (a caller bug; [`write_solids_fraction_png`] reports it as an
/// error instead).
pub fn solids_fraction_png(nx: usize, ny: usize, field: &[f32], vmax: f32, time: f64) -> Vec<u8> {
    assert_eq!(field.len(), nx * ny, "solids fraction field is not nx*ny");
    let vmax = if vmax.is_finite() && vmax > 0.0 {
        vmax
    } else {
        1.0
    };
    let labels: Vec<String> = [0.0, 0.5 * vmax, vmax]
        .iter()
        .map(|v| format!("{v:.2}"))
        .collect();
    let title = format!("t = {time:.2} s");
    let lay = Layout::new(nx, ny, &labels, &title);
    let mut img = Canvas::new(lay.width, lay.height, BACKGROUND);
    draw_field(&mut img, &lay, nx, ny, field, vmax);
    draw_colour_bar(&mut img, &lay, &labels);
    img.text(lay.field_x, MARGIN, &title, INK);
    encode_png(&img)
}

fn draw_field(img: &mut Canvas, lay: &Layout, nx: usize, ny: usize, field: &[f32], vmax: f32) {
    for j in 0..ny {
        let y = lay.cell_row_top(ny, j);
        for i in 0..nx {
            let c = cell_colour(field[i + j * nx], vmax);
            img.fill_rect(lay.field_x + i * lay.scale, y, lay.scale, lay.scale, c);
        }
    }
    // The frame marks the domain walls where the bed meets the white background.
    draw_frame(img, lay.field_x, lay.field_y, lay.field_w, lay.field_h);
}

/// Vertical colour bar beside the field, same height, with ticks and labels at 0, vmax/2 and
/// vmax and the caption written vertically to the right.
fn draw_colour_bar(img: &mut Canvas, lay: &Layout, labels: &[String]) {
    let h = lay.field_h.max(1);
    for r in 0..h {
        let t = if h > 1 {
            1.0 - r as f32 / (h - 1) as f32
        } else {
            1.0
        };
        img.fill_rect(lay.bar_x, lay.field_y + r, BAR_W, 1, colormap(t));
    }
    draw_frame(img, lay.bar_x, lay.field_y, BAR_W, h);
    let tick_rows = [lay.field_y + h - 1, lay.field_y + (h - 1) / 2, lay.field_y];
    for (label, &y) in labels.iter().zip(&tick_rows) {
        img.fill_rect(lay.bar_x + BAR_W, y, TICK_LEN, 1, INK);
        img.text(lay.label_x, y.saturating_sub(TEXT_H / 2), label, INK);
    }
    let len = text_width(CAPTION);
    let y_bottom = lay.field_y + len.max((h + len) / 2);
    img.text_up(lay.caption_x, y_bottom, CAPTION, INK);
}

/// One-pixel frame just outside the rectangle (x, y, w, h).
fn draw_frame(img: &mut Canvas, x: usize, y: usize, w: usize, h: usize) {
    let (x0, y0) = (x.saturating_sub(1), y.saturating_sub(1));
    img.fill_rect(x0, y0, w + 2, 1, INK);
    img.fill_rect(x0, y + h, w + 2, 1, INK);
    img.fill_rect(x0, y0, 1, h + 2, INK);
    img.fill_rect(x + w, y0, 1, h + 2, INK);
}

fn encode_png(img: &Canvas) -> Vec<u8> {
    let mut bytes = Vec::new();
    let mut enc = png::Encoder::new(&mut bytes, img.width as u32, img.height as u32);
    enc.set_color(png::ColorType::Rgb);
    enc.set_depth(png::BitDepth::Eight);
    // Encoding into memory can only fail on inconsistent sizes, which Canvas rules out.
    let mut writer = enc.write_header().expect("PNG header");
    writer.write_image_data(&img.rgb).expect("PNG image data");
    writer.finish().expect("PNG end");
    bytes
}

/// [`solids_fraction_png`] written atomically to `path` (units and layout as there).
pub fn write_solids_fraction_png(
    path: &Path,
    nx: usize,
    ny: usize,
    field: &[f32],
    vmax: f32,
    time: f64,
) -> Result<(), String> {
    if field.len() != nx * ny {
        return Err(format!(
            "cannot write '{}': field has {} values, expected nx*ny = {}",
            path.display(),
            field.len(),
            nx * ny
        ));
    }
    write_atomic(path, &solids_fraction_png(nx, ny, field, vmax, time))
}

// ---------------------------------------------------------------------------------------------
// Probes CSV
// ---------------------------------------------------------------------------------------------

/// Column names of `probes.csv`, in order (SPEC §8).
pub const PROBE_COLUMNS: [&str; 9] = [
    "time",
    "dt",
    "pressure_drop",
    "bed_height",
    "max_solids_fraction",
    "parcels",
    "mass",
    "elutriated_mass",
    "cg_iterations",
];

/// One row of `probes.csv` (SI units).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct ProbeRow {
    /// Simulated time (s).
    pub time: f64,
    /// Current time step (s).
    pub dt: f64,
    /// Mean pressure at the bottom row minus the outlet pressure (Pa).
    pub pressure_drop: f64,
    /// Height below which 95 % of the solids mass lies (m).
    pub bed_height: f64,
    /// Largest cell solids fraction (dimensionless).
    pub max_solids_fraction: f64,
    /// Number of parcels in the domain.
    pub parcels: u64,
    /// Solids mass in the domain (kg; per metre of depth for a 2D case).
    pub mass: f64,
    /// Cumulative solids mass that left through the outlet (kg, same basis as `mass`).
    pub elutriated_mass: f64,
    /// Pressure-solver (CG) iterations of the last step.
    pub cg_iterations: u64,
}

impl ProbeRow {
    /// The row as one CSV line (no newline), columns as in [`PROBE_COLUMNS`]; reals round-trip.
    pub fn to_csv(&self) -> String {
        [
            fmt_real(self.time),
            fmt_real(self.dt),
            fmt_real(self.pressure_drop),
            fmt_real(self.bed_height),
            fmt_real(self.max_solids_fraction),
            self.parcels.to_string(),
            fmt_real(self.mass),
            fmt_real(self.elutriated_mass),
            self.cg_iterations.to_string(),
        ]
        .join(",")
    }
}

/// Writes `probes.csv` row by row and keeps the rows in memory (for `summary.json`).
pub struct ProbeWriter {
    path: PathBuf,
    file: BufWriter<File>,
    rows: Vec<ProbeRow>,
}

impl ProbeWriter {
    /// Create (or truncate) the CSV file at `path` and write the header line.
    pub fn create(path: &Path) -> Result<Self, String> {
        let file =
            File::create(path).map_err(|e| format!("cannot create '{}': {e}", path.display()))?;
        let mut w = ProbeWriter {
            path: path.to_path_buf(),
            file: BufWriter::new(file),
            rows: Vec::new(),
        };
        w.write_line(&PROBE_COLUMNS.join(","))?;
        Ok(w)
    }

    /// Append one row and flush it to the file, so a killed run keeps every row written.
    pub fn write_row(&mut self, row: &ProbeRow) -> Result<(), String> {
        self.write_line(&row.to_csv())?;
        self.rows.push(*row);
        Ok(())
    }

    /// All rows written so far, in order.
    pub fn rows(&self) -> &[ProbeRow] {
        &self.rows
    }

    fn write_line(&mut self, line: &str) -> Result<(), String> {
        writeln!(self.file, "{line}")
            .and_then(|()| self.file.flush())
            .map_err(|e| format!("cannot write '{}': {e}", self.path.display()))
    }
}

/// Parse the text of a `probes.csv` file. Columns are found by header name, so extra columns
/// (and another order) are accepted; a missing column or a bad number is an error naming the
/// line.
pub fn parse_probes_csv(text: &str) -> Result<Vec<ProbeRow>, String> {
    let mut lines = text.lines().filter(|l| !l.trim().is_empty());
    let header: Vec<&str> = lines
        .next()
        .ok_or("probes CSV is empty")?
        .split(',')
        .map(str::trim)
        .collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| format!("probes CSV has no column '{name}'"))
    };
    let idx: Vec<usize> = PROBE_COLUMNS
        .iter()
        .map(|n| col(n))
        .collect::<Result<_, _>>()?;
    lines
        .enumerate()
        .map(|(k, line)| {
            parse_probe_line(line, &idx).map_err(|e| format!("probes CSV line {}: {e}", k + 2))
        })
        .collect()
}

fn parse_probe_line(line: &str, idx: &[usize]) -> Result<ProbeRow, String> {
    let cells: Vec<&str> = line.split(',').map(str::trim).collect();
    let cell = |c: usize| {
        cells
            .get(idx[c])
            .copied()
            .ok_or_else(|| format!("missing column '{}'", PROBE_COLUMNS[c]))
    };
    let real = |c: usize| -> Result<f64, String> {
        let s = cell(c)?;
        s.parse()
            .map_err(|_| format!("bad {} '{s}'", PROBE_COLUMNS[c]))
    };
    let int = |c: usize| -> Result<u64, String> {
        let s = cell(c)?;
        s.parse()
            .map_err(|_| format!("bad {} '{s}'", PROBE_COLUMNS[c]))
    };
    Ok(ProbeRow {
        time: real(0)?,
        dt: real(1)?,
        pressure_drop: real(2)?,
        bed_height: real(3)?,
        max_solids_fraction: real(4)?,
        parcels: int(5)?,
        mass: real(6)?,
        elutriated_mass: real(7)?,
        cg_iterations: int(8)?,
    })
}

// ---------------------------------------------------------------------------------------------
// summary.json
// ---------------------------------------------------------------------------------------------

/// Write `value` as pretty-printed JSON (with a final newline) to `path`, atomically.
pub fn write_summary_json(path: &Path, value: &serde_json::Value) -> Result<(), String> {
    let mut text = serde_json::to_string_pretty(value)
        .map_err(|e| format!("cannot serialise '{}': {e}", path.display()))?;
    text.push('\n');
    write_atomic(path, text.as_bytes())
}

// ---------------------------------------------------------------------------------------------
// Legacy VTK (ParaView)
// ---------------------------------------------------------------------------------------------

/// Write cell data on the uniform `nx` x `ny` grid as a legacy ASCII VTK `STRUCTURED_POINTS`
/// file (ParaView, VisIt), atomically.
///
/// * `dx`, `dy`: cell size (m); the grid starts at the origin, `z` is one flat layer.
/// * `fields`: named scalar cell fields, `vectors`: named 2D cell vectors (written with z = 0),
///   each of length `nx*ny`, index `i + j*nx` (the VTK cell order). Characters that VTK does not
///   accept in names (spaces, ...) become '_'.
pub fn write_vtk_cells(
    path: &Path,
    nx: usize,
    ny: usize,
    dx: f32,
    dy: f32,
    fields: &[(&str, &[f32])],
    vectors: &[(&str, &[[f32; 2]])],
) -> Result<(), String> {
    let err = |msg: String| format!("cannot write '{}': {msg}", path.display());
    if nx == 0 || ny == 0 || !(dx > 0.0 && dy > 0.0 && dx.is_finite() && dy.is_finite()) {
        return Err(err(format!("bad grid {nx}x{ny}, dx = {dx}, dy = {dy}")));
    }
    let n = nx * ny;
    let lengths = fields.iter().map(|(name, f)| (*name, f.len()));
    let lengths = lengths.chain(vectors.iter().map(|(name, v)| (*name, v.len())));
    for (name, len) in lengths {
        if len != n {
            return Err(err(format!(
                "field '{name}' has {len} values, expected {n}"
            )));
        }
    }
    let mut out = vtk_header(nx, ny, dx, dy);
    for (name, values) in fields {
        out.push_str(&format!(
            "SCALARS {} float 1\nLOOKUP_TABLE default\n",
            vtk_name(name)
        ));
        for &v in values.iter() {
            out.push_str(&fmt_real(v));
            out.push('\n');
        }
    }
    for (name, values) in vectors {
        out.push_str(&format!("VECTORS {} float\n", vtk_name(name)));
        for &[vx, vy] in values.iter() {
            out.push_str(&format!("{} {} 0\n", fmt_real(vx), fmt_real(vy)));
        }
    }
    write_atomic(path, out.as_bytes())
}

/// Header through `CELL_DATA`: nx*ny cells need (nx+1) x (ny+1) points.
fn vtk_header(nx: usize, ny: usize, dx: f32, dy: f32) -> String {
    format!(
        "# vtk DataFile Version 3.0\n\
         fluidbed cell data\n\
         ASCII\n\
         DATASET STRUCTURED_POINTS\n\
         DIMENSIONS {} {} 1\n\
         ORIGIN 0 0 0\n\
         SPACING {} {} 1\n\
         CELL_DATA {}\n",
        nx + 1,
        ny + 1,
        fmt_real(dx),
        fmt_real(dy),
        nx * ny
    )
}

/// VTK array names are whitespace-delimited tokens: keep [A-Za-z0-9_-], replace the rest.
fn vtk_name(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() {
        "field".to_string()
    } else {
        s
    }
}

// ---------------------------------------------------------------------------------------------
// Tests
// ---------------------------------------------------------------------------------------------

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh, unique folder under the system temp dir (removed by the test when done).
    fn temp_dir(tag: &str) -> PathBuf {
        static N: AtomicU64 = AtomicU64::new(0);
        let n = N.fetch_add(1, Ordering::Relaxed);
        let dir =
            std::env::temp_dir().join(format!("fluidbed_output_{tag}_{}_{n}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        dir
    }

    /// Decode a PNG into (width, height, RGB bytes).
    fn decode(bytes: &[u8]) -> (usize, usize, Vec<u8>) {
        let mut reader = png::Decoder::new(bytes).read_info().expect("PNG header");
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).expect("PNG frame");
        assert_eq!(info.color_type, png::ColorType::Rgb);
        assert_eq!(info.bit_depth, png::BitDepth::Eight);
        buf.truncate(info.buffer_size());
        (info.width as usize, info.height as usize, buf)
    }

    fn pixel(rgb: &[u8], width: usize, x: usize, y: usize) -> Rgb {
        let k = 3 * (x + y * width);
        [rgb[k], rgb[k + 1], rgb[k + 2]]
    }

    #[test]
    fn colormap_ends_and_clamping() {
        assert_eq!(colormap(0.0), VIRIDIS[0]);
        assert_eq!(colormap(1.0), VIRIDIS[8]);
        assert_eq!(colormap(-3.0), VIRIDIS[0]);
        assert_eq!(colormap(7.0), VIRIDIS[8]);
        assert_eq!(colormap(0.5), VIRIDIS[4]);
        assert_eq!(cell_colour(f32::NAN, 0.6), NON_FINITE);
    }

    #[test]
    fn png_size_colours_and_orientation() {
        let (nx, ny, vmax) = (5, 8, 0.6f32);
        let mut field = vec![0.3f32; nx * ny];
        field[0] = vmax; // bottom-left cell (i = 0, j = 0)
        field[1] = 2.0 * vmax; // above the scale: clamps to the top colour
        field[(ny - 1) * nx] = 0.0; // top-left cell (i = 0, j = ny-1)
        let bytes = solids_fraction_png(nx, ny, &field, vmax, 1.234);
        let (w, h, rgb) = decode(&bytes);

        let labels = vec!["0.00".to_string(), "0.30".into(), "0.60".into()];
        let lay = Layout::new(nx, ny, &labels, "t = 1.23 s");
        assert_eq!((w, h), (lay.width, lay.height));
        assert!(lay.field_h >= 400, "field only {} px tall", lay.field_h);

        let centre = |i: usize, j: usize| {
            let x = lay.field_x + i * lay.scale + lay.scale / 2;
            (x, lay.cell_row_top(ny, j) + lay.scale / 2)
        };
        let top = *VIRIDIS.last().unwrap();
        let (x, y) = centre(0, 0);
        assert_eq!(pixel(&rgb, w, x, y), top, "vmax cell is not the top colour");
        assert!(
            y > h / 2,
            "bottom row of the field must be in the lower half of the image"
        );
        let (x, y) = centre(1, 0);
        assert_eq!(pixel(&rgb, w, x, y), top, "value above vmax must clamp");
        let (x, y) = centre(0, ny - 1);
        assert_eq!(
            pixel(&rgb, w, x, y),
            VIRIDIS[0],
            "zero cell is not the bottom colour"
        );
        assert!(
            y < h / 2,
            "top row of the field must be in the upper half of the image"
        );
        // Bottom pixel row of the field belongs to j = 0.
        let y_last = lay.field_y + lay.field_h - 1;
        assert_eq!(pixel(&rgb, w, lay.field_x, y_last), top);

        // Colour bar: top colour at the top, bottom colour at the bottom.
        let bx = lay.bar_x + BAR_W / 2;
        assert_eq!(pixel(&rgb, w, bx, lay.field_y), top);
        assert_eq!(pixel(&rgb, w, bx, y_last), VIRIDIS[0]);
    }

    #[test]
    fn png_has_text_ink() {
        let bytes = solids_fraction_png(4, 4, &[0.1; 16], 0.6, 0.5);
        let (w, h, rgb) = decode(&bytes);
        let lay = Layout::new(
            4,
            4,
            &["0.00".into(), "0.30".into(), "0.60".into()],
            "t = 0.50 s",
        );
        let ink_in = |x0: usize, x1: usize, y0: usize, y1: usize| {
            (y0..y1).any(|y| (x0..x1).any(|x| pixel(&rgb, w, x, y) == INK))
        };
        assert!(ink_in(0, w, 0, lay.field_y - 1), "no title");
        assert!(
            ink_in(lay.label_x, lay.caption_x, lay.field_y, h),
            "no tick labels"
        );
        assert!(ink_in(lay.caption_x, w, 0, h), "no caption");
    }

    #[test]
    fn write_png_rejects_wrong_length() {
        let dir = temp_dir("pnglen");
        let e = write_solids_fraction_png(&dir.join("x.png"), 3, 3, &[0.0; 8], 0.6, 0.0);
        assert!(e.unwrap_err().contains("expected nx*ny = 9"));
    }

    #[test]
    fn out_dir_refuses_non_empty_without_force() {
        let dir = temp_dir("outdir");
        prepare_out_dir(&dir, false).expect("fresh folder");
        assert!(dir.join(SNAPSHOT_DIR).is_dir());
        // Holds only snapshots/ now: non-empty, so a second run needs --force.
        let err = prepare_out_dir(&dir, false).unwrap_err();
        assert!(
            err.contains("--force") && err.contains(&dir.display().to_string()),
            "{err}"
        );
        assert!(!err.contains('\n'));
        write_atomic(&dir.join("probes.csv"), b"old").unwrap();
        prepare_out_dir(&dir, true).expect("force accepts a non-empty folder");
        assert_eq!(fs::read(dir.join("probes.csv")).unwrap(), b"old");
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn atomic_write_replaces_and_leaves_no_temp_files() {
        let dir = temp_dir("atomic");
        fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.json");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"two");
        assert_eq!(
            fs::read_dir(&dir).unwrap().count(),
            1,
            "temporary file left behind"
        );
        let missing = dir.join("no_such_folder").join("b.json");
        assert!(write_atomic(&missing, b"x").unwrap_err().contains("b.json"));
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn probes_csv_round_trip() {
        let dir = temp_dir("csv");
        fs::create_dir_all(&dir).unwrap();
        let p = dir.join("probes.csv");
        let row = ProbeRow {
            time: 0.1 + 0.2,
            dt: 1.234_567_890_123e-5,
            pressure_drop: 3_456.789_012_345,
            bed_height: 0.123_456_789,
            max_solids_fraction: 0.6,
            parcels: 123_456_789,
            mass: 1.5e-20,
            elutriated_mass: 0.0,
            cg_iterations: 42,
        };
        let mut w = ProbeWriter::create(&p).unwrap();
        w.write_row(&row).unwrap();
        assert_eq!(w.rows(), &[row]);
        // Flushed after each row: readable while the writer is still open.
        let text = fs::read_to_string(&p).unwrap();
        let first = text.lines().next().unwrap();
        assert_eq!(
            first,
            "time,dt,pressure_drop,bed_height,max_solids_fraction,parcels,mass,elutriated_mass,cg_iterations"
        );
        assert_eq!(text.lines().count(), 2);
        assert_eq!(parse_probes_csv(&text).unwrap(), vec![row]);
        drop(w);
        // create() starts a fresh file.
        let w = ProbeWriter::create(&p).unwrap();
        assert!(w.rows().is_empty());
        assert_eq!(fs::read_to_string(&p).unwrap().lines().count(), 1);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn summary_json_is_pretty_and_parses() {
        let dir = temp_dir("json");
        fs::create_dir_all(&dir).unwrap();
        let p = dir.join("summary.json");
        let v = serde_json::json!({ "case": "demo", "steps": 10, "warnings": [] });
        write_summary_json(&p, &v).unwrap();
        let text = fs::read_to_string(&p).unwrap();
        assert!(text.contains("\n  \"case\": \"demo\""));
        assert_eq!(serde_json::from_str::<serde_json::Value>(&text).unwrap(), v);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn vtk_header_and_counts() {
        let dir = temp_dir("vtk");
        fs::create_dir_all(&dir).unwrap();
        let p = dir.join("cells.vtk");
        let (nx, ny) = (3, 2);
        let eps: Vec<f32> = (0..6).map(|k| k as f32 * 0.1).collect();
        let vel = vec![[1.0f32, -2.0]; 6];
        let fields: [(&str, &[f32]); 1] = [("solids fraction", &eps)];
        let vectors: [(&str, &[[f32; 2]]); 1] = [("gas_velocity", &vel)];
        write_vtk_cells(&p, nx, ny, 0.01, 0.02, &fields, &vectors).unwrap();
        let text = fs::read_to_string(&p).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "# vtk DataFile Version 3.0");
        assert_eq!(lines[2], "ASCII");
        assert_eq!(lines[3], "DATASET STRUCTURED_POINTS");
        assert_eq!(lines[4], "DIMENSIONS 4 3 1");
        assert_eq!(lines[6], "SPACING 0.01 0.02 1");
        assert_eq!(lines[7], "CELL_DATA 6");
        assert_eq!(lines[8], "SCALARS solids_fraction float 1");
        assert_eq!(lines[9], "LOOKUP_TABLE default");
        assert_eq!(lines[10].parse::<f32>().unwrap(), 0.0);
        assert_eq!(lines[15].parse::<f32>().unwrap(), eps[5]);
        assert_eq!(lines[16], "VECTORS gas_velocity float");
        assert_eq!(&lines[17..], &["1 -2 0"; 6]);
        let short: [(&str, &[f32]); 1] = [("eps", &eps[..5])];
        assert!(write_vtk_cells(&p, nx, ny, 0.01, 0.02, &short, &[]).is_err());
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn reals_round_trip_and_stay_short() {
        for x in [0.0, 1.0, -2.5, 1e-30, 6.02e23, 0.1 + 0.2, f64::MIN_POSITIVE] {
            let s = fmt_real(x);
            assert_eq!(s.parse::<f64>().unwrap(), x, "{s}");
            assert!(s.len() < 30, "{s}");
        }
        assert_eq!(fmt_real(1.5e-7f32), "1.5e-7");
        assert_eq!(fmt_real(0.25f32), "0.25");
    }
}
