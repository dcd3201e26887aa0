//! Pixel tests of the figures.

use super::*;
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};

/// A fresh folder under the system temporary folder.
fn temp_dir(tag: &str) -> PathBuf {
    static N: AtomicU64 = AtomicU64::new(0);
    let n = N.fetch_add(1, Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("fluidbed_plot_{tag}_{}_{n}", std::process::id()));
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
fn field_map_png_is_the_written_map() {
    // The snapshots' and statistics maps' bytes are the figure field_map writes.
    let dir = temp_dir("map_bytes");
    let path = dir.join("map.png");
    let values = corner_values();
    let map = sample_map(&values);
    field_map(&path, &map).unwrap();
    assert_eq!(
        field_map_png(&path, &map).unwrap(),
        std::fs::read(&path).unwrap()
    );
    // A map whose values do not fill its cells is refused, naming the file.
    let short = FieldMap {
        values: &values[1..],
        ..sample_map(&values)
    };
    let e = field_map_png(&path, &short).unwrap_err().to_string();
    assert!(e.contains("map.png"), "{e}");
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
    assert!(matches!(&err, Error::Output(m) if m.contains("bad.png") && m.contains("5 values")));
    assert!(field_maps(&path, &[], 1).is_err());
    let mut plot = sample_plot("t");
    plot.y_range = Some((f64::NAN, 1.0));
    let err = line_plot(&path, &plot).unwrap_err();
    assert!(matches!(&err, Error::Output(m) if m.contains("bad.png")));
    assert!(!path.exists());
}
