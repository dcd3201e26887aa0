//! Cell fields as PNG maps (SPEC §8): viridis on a fixed linear scale, integer-scaled cells with
//! the bottom of the bed at the bottom, a colour bar with ticks and labels, a vertical caption
//! and a title. Text uses the `font8x8` glyphs. The solids-fraction snapshot is one such map.

use crate::{Error, Result};
use std::path::Path;

use font8x8::{UnicodeFonts, BASIC_FONTS, GREEK_FONTS, LATIN_FONTS};

use super::write_atomic;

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

/// Colour of a cell value on the linear scale vmin..vmax (a valid range, see [`colour_range`]).
fn cell_colour(value: f32, vmin: f32, vmax: f32) -> Rgb {
    if value.is_finite() {
        colormap((value - vmin) / (vmax - vmin))
    } else {
        NON_FINITE
    }
}

/// The colour scale actually used: `vmin..vmax` when both are finite and increasing, else 0..1
/// (a picture with a visible fallback scale beats a failed output step).
fn colour_range(vmin: f32, vmax: f32) -> (f32, f32) {
    if vmin.is_finite() && vmax.is_finite() && vmax > vmin && (vmax - vmin).is_finite() {
        (vmin, vmax)
    } else {
        (0.0, 1.0)
    }
}

/// Labels for the ticks at vmin, the middle and vmax. Decimals follow the range so the middle
/// label keeps two to three significant digits (0..0.6 gives 0.00, 0.30, 0.60); very large
/// magnitudes or very narrow ranges switch to exponent notation.
fn tick_labels(vmin: f32, vmax: f32) -> [String; 3] {
    let values = [vmin, vmin + 0.5 * (vmax - vmin), vmax];
    let range = f64::from(vmax - vmin);
    let magnitude = f64::from(vmin.abs().max(vmax.abs()));
    if magnitude >= 1e5 || range < 1e-4 {
        values.map(|v| format!("{v:.2e}"))
    } else {
        let decimals = (2 - range.log10().ceil() as i32).clamp(0, 6) as usize;
        values.map(|v| format!("{v:.decimals$}"))
    }
}

/// Minimum height of the field in the picture (px); cells are scaled up to reach it.
const MIN_FIELD_PX: usize = 400;
/// Cap on the field width (px) when choosing the scale, so a wide, shallow grid does not
/// produce a gigantic image.
const MAX_FIELD_W_PX: usize = 4000;
const MARGIN: usize = 12;
/// Integer scale of the 8x8 glyphs: crisp pixels, no font rasteriser needed.
const TEXT_SCALE: usize = 2;
/// font8x8 cells are 8x8 with the spacing built in (glyphs leave the right column and the
/// bottom row free, lower-case descenders excepted).
const GLYPH_PX: usize = 8;
/// Horizontal advance of one character (px).
const ADVANCE: usize = GLYPH_PX * TEXT_SCALE;
const TEXT_H: usize = GLYPH_PX * TEXT_SCALE;
const BAR_GAP: usize = 16;
const BAR_W: usize = 18;
const TICK_LEN: usize = 5;

fn text_width(text: &str) -> usize {
    text.chars().count() * ADVANCE
}

/// 8x8 bitmap of `ch`, row 0 at the top, bit 0 the leftmost pixel. ASCII, Latin-1 and Greek
/// (for symbols like ε or °) come from font8x8; anything else is drawn as '?'.
fn glyph(ch: char) -> [u8; 8] {
    BASIC_FONTS
        .get(ch)
        .or_else(|| LATIN_FONTS.get(ch))
        .or_else(|| GREEK_FONTS.get(ch))
        .or_else(|| BASIC_FONTS.get('?'))
        .unwrap_or_default()
}

/// Pixel geometry of a field map; shared by the renderer and the tests.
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
    /// Row where the vertical caption's first character ends (the caption reads upwards).
    caption_bottom: usize,
    width: usize,
    height: usize,
}

impl Layout {
    fn new(nx: usize, ny: usize, labels: &[String], title: &str, caption: &str) -> Self {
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
        // Centred beside the field, or from the top down when it is longer than the field.
        let caption_len = text_width(caption);
        let caption_bottom = field_y + caption_len.max((field_h.max(1) + caption_len) / 2);
        // Tall enough for the vertical caption even on a very shallow field.
        let height = field_y + field_h.max(caption_len) + MARGIN;
        Layout {
            scale,
            field_x,
            field_y,
            field_w,
            field_h,
            bar_x,
            label_x,
            caption_x,
            caption_bottom,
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
            for (gy, bits) in glyph(ch).iter().enumerate() {
                for gx in (0..GLYPH_PX).filter(|&gx| bits & (1 << gx) != 0) {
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

/// Encode a cell field as an RGB 8-bit PNG map with a colour bar.
///
/// * `field`: cell-centred values, row-major, index `i + j*nx`, with `j = 0` the bottom row
///   (gravity along −y); the picture shows the bottom of the bed at the bottom.
/// * `vmin..vmax`: the FIXED linear colour scale, so maps of one run compare frame by frame;
///   values outside take the end colours. A range that is not finite and increasing falls back
///   to 0..1. The colour bar is labelled at vmin, the middle and vmax.
/// * `caption`: what the colours mean (with units), written vertically beside the colour bar.
/// * `title`: one line above the field (for example the simulated time).
///
/// Cells are integer-scaled blocks, the field at least 400 px tall. Non-finite cells are magenta.
///
/// # Panics
/// If `field.len() != nx * ny` (a caller bug; the `write_*` functions report it as an error
/// instead).
pub fn field_png(
    nx: usize,
    ny: usize,
    field: &[f32],
    vmin: f32,
    vmax: f32,
    caption: &str,
    title: &str,
) -> Vec<u8> {
    assert_eq!(field.len(), nx * ny, "field is not nx*ny");
    let (vmin, vmax) = colour_range(vmin, vmax);
    let labels = tick_labels(vmin, vmax);
    let lay = Layout::new(nx, ny, &labels, title, caption);
    let mut img = Canvas::new(lay.width, lay.height, BACKGROUND);
    draw_field(&mut img, &lay, nx, ny, field, vmin, vmax);
    draw_colour_bar(&mut img, &lay, &labels);
    img.text_up(lay.caption_x, lay.caption_bottom, caption, INK);
    img.text(lay.field_x, MARGIN, title, INK);
    encode_png(&img)
}

/// The solids-fraction snapshot: [`field_png`] of the cell solids fraction (dimensionless) on
/// the scale 0..`vmax` (the packing limit εmax; a non-positive or non-finite `vmax` falls back
/// to 1), captioned "solids fraction" and titled with the simulated `time` (s) as `t = 1.23 s`.
///
/// # Panics
/// If `field.len() != nx * ny` ([`write_solids_fraction_png`] reports it as an error instead).
pub fn solids_fraction_png(nx: usize, ny: usize, field: &[f32], vmax: f32, time: f64) -> Vec<u8> {
    let title = format!("t = {time:.2} s");
    field_png(nx, ny, field, 0.0, vmax, "solids fraction", &title)
}

/// [`solids_fraction_png`] written atomically to `path` (units and layout as there).
pub fn write_solids_fraction_png(
    path: &Path,
    nx: usize,
    ny: usize,
    field: &[f32],
    vmax: f32,
    time: f64,
) -> Result<()> {
    check_len(path, nx, ny, field)?;
    write_atomic(path, &solids_fraction_png(nx, ny, field, vmax, time))
}

/// The error a `write_*` function returns instead of the renderer's panic on a wrong length.
fn check_len(path: &Path, nx: usize, ny: usize, field: &[f32]) -> Result<()> {
    if field.len() == nx * ny {
        return Ok(());
    }
    Err(Error::Output(format!(
        "cannot write '{}': field has {} values, expected nx*ny = {}",
        path.display(),
        field.len(),
        nx * ny
    )))
}

fn draw_field(
    img: &mut Canvas,
    lay: &Layout,
    nx: usize,
    ny: usize,
    field: &[f32],
    vmin: f32,
    vmax: f32,
) {
    for j in 0..ny {
        let y = lay.cell_row_top(ny, j);
        for i in 0..nx {
            let c = cell_colour(field[i + j * nx], vmin, vmax);
            img.fill_rect(lay.field_x + i * lay.scale, y, lay.scale, lay.scale, c);
        }
    }
    // The frame marks the domain walls where the bed meets the white background.
    draw_frame(img, lay.field_x, lay.field_y, lay.field_w, lay.field_h);
}

/// Vertical colour bar beside the field, same height, with ticks and `labels` at the bottom,
/// middle and top.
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
    let mut enc = ::png::Encoder::new(&mut bytes, img.width as u32, img.height as u32);
    enc.set_color(::png::ColorType::Rgb);
    enc.set_depth(::png::BitDepth::Eight);
    // Encoding into memory can only fail on inconsistent sizes, which Canvas rules out.
    let mut writer = enc.write_header().expect("PNG header");
    writer.write_image_data(&img.rgb).expect("PNG image data");
    writer.finish().expect("PNG end");
    bytes
}

#[cfg(test)]
mod tests {
    use super::super::temp_dir;
    use super::*;

    const CAPTION: &str = "solids fraction";

    /// Decode a PNG into (width, height, RGB bytes).
    fn decode(bytes: &[u8]) -> (usize, usize, Vec<u8>) {
        let mut reader = ::png::Decoder::new(bytes).read_info().expect("PNG header");
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).expect("PNG frame");
        assert_eq!(info.color_type, ::png::ColorType::Rgb);
        assert_eq!(info.bit_depth, ::png::BitDepth::Eight);
        buf.truncate(info.buffer_size());
        (info.width as usize, info.height as usize, buf)
    }

    fn pixel(rgb: &[u8], width: usize, x: usize, y: usize) -> Rgb {
        let k = 3 * (x + y * width);
        [rgb[k], rgb[k + 1], rgb[k + 2]]
    }

    fn labels(l: [&str; 3]) -> Vec<String> {
        l.map(String::from).to_vec()
    }

    #[test]
    fn colormap_ends_and_clamping() {
        assert_eq!(colormap(0.0), VIRIDIS[0]);
        assert_eq!(colormap(1.0), VIRIDIS[8]);
        assert_eq!(colormap(-3.0), VIRIDIS[0]);
        assert_eq!(colormap(7.0), VIRIDIS[8]);
        assert_eq!(colormap(0.5), VIRIDIS[4]);
        assert_eq!(cell_colour(f32::NAN, 0.0, 0.6), NON_FINITE);
        assert_eq!(cell_colour(f32::INFINITY, 0.0, 0.6), NON_FINITE);
        assert_eq!(cell_colour(-1.0, -1.0, 3.0), VIRIDIS[0]);
        assert_eq!(cell_colour(1.0, -1.0, 3.0), VIRIDIS[4]);
    }

    #[test]
    fn ranges_and_tick_labels() {
        assert_eq!(colour_range(0.0, 0.6), (0.0, 0.6));
        for (lo, hi) in [
            (0.0, 0.0),
            (0.0, -1.0),
            (0.0, f32::NAN),
            (f32::MIN, f32::MAX),
        ] {
            assert_eq!(colour_range(lo, hi), (0.0, 1.0), "{lo}..{hi}");
        }
        assert_eq!(tick_labels(0.0, 0.6), ["0.00", "0.30", "0.60"]);
        assert_eq!(tick_labels(0.0, 1.0), ["0.00", "0.50", "1.00"]);
        assert_eq!(tick_labels(0.0, 5000.0), ["0", "2500", "5000"]);
        assert_eq!(tick_labels(-1.5, 1.5), ["-1.5", "0.0", "1.5"]);
        assert_eq!(tick_labels(0.0, 2e-6), ["0.00e0", "1.00e-6", "2.00e-6"]);
    }

    #[test]
    fn png_size_colours_and_orientation() {
        let (nx, ny, vmax) = (5, 8, 0.6f32);
        let mut field = vec![0.3f32; nx * ny];
        field[0] = vmax; // bottom-left cell (i = 0, j = 0)
        field[1] = 2.0 * vmax; // above the scale: clamps to the top colour
        field[2] = f32::NAN;
        field[(ny - 1) * nx] = 0.0; // top-left cell (i = 0, j = ny-1)
        let bytes = solids_fraction_png(nx, ny, &field, vmax, 1.234);
        let (w, h, rgb) = decode(&bytes);

        let lay = Layout::new(
            nx,
            ny,
            &labels(["0.00", "0.30", "0.60"]),
            "t = 1.23 s",
            CAPTION,
        );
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
        let (x, y) = centre(2, 0);
        assert_eq!(pixel(&rgb, w, x, y), NON_FINITE);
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
        let (x, y) = centre(3, 3);
        assert_eq!(pixel(&rgb, w, x, y), VIRIDIS[4], "half of vmax");
        // Bottom pixel row of the field belongs to j = 0.
        let y_last = lay.field_y + lay.field_h - 1;
        assert_eq!(pixel(&rgb, w, lay.field_x, y_last), top);

        // Colour bar: top colour at the top, bottom colour at the bottom.
        let bx = lay.bar_x + BAR_W / 2;
        assert_eq!(pixel(&rgb, w, bx, lay.field_y), top);
        assert_eq!(pixel(&rgb, w, bx, y_last), VIRIDIS[0]);
    }

    #[test]
    fn field_png_uses_its_own_range() {
        let field = [-2.0f32, 0.0, 2.0, 5.0];
        let bytes = field_png(4, 1, &field, -2.0, 2.0, "u (m/s)", "mean");
        let (w, _, rgb) = decode(&bytes);
        let lay = Layout::new(4, 1, &labels(["-2.0", "0.0", "2.0"]), "mean", "u (m/s)");
        let y = lay.field_y + lay.scale / 2;
        let at = |i: usize| pixel(&rgb, w, lay.field_x + i * lay.scale + lay.scale / 2, y);
        let top = *VIRIDIS.last().unwrap();
        assert_eq!(
            [at(0), at(1), at(2), at(3)],
            [VIRIDIS[0], VIRIDIS[4], top, top]
        );
    }

    #[test]
    fn png_has_text_ink() {
        let bytes = solids_fraction_png(4, 4, &[0.1; 16], 0.6, 0.5);
        let (w, h, rgb) = decode(&bytes);
        let lay = Layout::new(
            4,
            4,
            &labels(["0.00", "0.30", "0.60"]),
            "t = 0.50 s",
            CAPTION,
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

    /// Every printable ASCII character is drawn with its own font8x8 glyph, pixel for pixel,
    /// in the vertical caption: no character falls back to '?' or to a blank.
    #[test]
    fn caption_renders_every_printable_ascii_character() {
        let caption: String = (' '..='~').collect();
        let bytes = field_png(2, 2, &[0.5; 4], 0.0, 1.0, &caption, "");
        let (w, h, rgb) = decode(&bytes);
        let lay = Layout::new(2, 2, &labels(["0.00", "0.50", "1.00"]), "", &caption);
        assert_eq!((w, h), (lay.width, lay.height));
        let question = BASIC_FONTS.get('?').unwrap();
        for (k, ch) in caption.chars().enumerate() {
            let bits = BASIC_FONTS.get(ch).expect("font8x8 has all of ASCII");
            assert_eq!(glyph(ch), bits);
            if ch != ' ' {
                assert_ne!(bits, [0; 8], "{ch:?} has no ink");
            }
            if ch != '?' {
                assert_ne!(bits, question, "{ch:?} is drawn as '?'");
            }
            for (gy, row) in bits.iter().enumerate() {
                for gx in 0..GLYPH_PX {
                    // Same mapping as Canvas::text_up, one sample per font pixel.
                    let u = k * ADVANCE + gx * TEXT_SCALE;
                    let v = gy * TEXT_SCALE;
                    let (x, y) = (lay.caption_x + v, lay.caption_bottom - u);
                    let inked = pixel(&rgb, w, x, y) == INK;
                    assert_eq!(inked, row & (1 << gx) != 0, "{ch:?} pixel ({gx}, {gy})");
                }
            }
        }
    }

    #[test]
    fn non_ascii_text_uses_latin_and_greek_glyphs() {
        assert_eq!(Some(glyph('ε')), GREEK_FONTS.get('ε'));
        assert_eq!(Some(glyph('°')), LATIN_FONTS.get('°'));
        assert_eq!(Some(glyph('€')), BASIC_FONTS.get('?'));
    }

    #[test]
    fn write_png_rejects_wrong_length() {
        let dir = temp_dir("pnglen");
        let e = write_solids_fraction_png(&dir.join("x.png"), 3, 3, &[0.0; 8], 0.6, 0.0);
        assert!(e.unwrap_err().to_string().contains("expected nx*ny = 9"));
    }
}
