//! A grouped bar chart on a logarithmic axis ([`bar_chart_log`]): one group per run, one bar
//! per term, a marker at each bar's second value (a percentile) and an optional horizontal
//! reference line. Drawn with the parent module's axes, text and PNG writing, so it looks like
//! the line plots; written for the stress budget (issue 27), whose terms span five decades.

use super::*;

/// Width per group and the fixed parts of a [`bar_chart_log`] image's width (pixels).
const GROUP_W: u32 = 130;
const CHART_H: u32 = 520;
/// Two lines of group labels under the axis.
const GROUP_LABEL_AREA: u32 = 56;
const MARKER_W: u32 = 2;

/// One group of bars: its label (a `\n` splits it into two lines) and one (bar, marker) per
/// [`BarChart::bars`] name. A bar ≤ 0 is not drawn (it has no logarithm); "0" marks its place.
#[derive(Debug, Clone)]
pub struct BarGroup {
    pub label: String,
    pub values: Vec<(f64, f64)>,
}

/// A grouped bar chart with a logarithmic value axis.
#[derive(Debug, Clone)]
pub struct BarChart {
    pub title: String,
    pub y_label: String,
    /// Bar names in legend order; each gets the next [`PALETTE`] colour.
    pub bars: Vec<String>,
    /// What the marker on each bar is, for the legend.
    pub marker: String,
    pub groups: Vec<BarGroup>,
    /// A horizontal line across the chart: (legend name, value).
    pub reference: Option<(String, f64)>,
}

/// The decades the chart spans: floor and ceiling of log10 over every positive value.
fn decades(chart: &BarChart) -> std::result::Result<(f64, f64), String> {
    let positive = chart
        .groups
        .iter()
        .flat_map(|g| g.values.iter().flat_map(|&(a, b)| [a, b]))
        .chain(chart.reference.as_ref().map(|r| r.1))
        .filter(|v| v.is_finite() && *v > 0.0);
    let (lo, hi) = positive.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v.log10()), hi.max(v.log10()))
    });
    if lo > hi {
        return Err("no positive value to draw".into());
    }
    // A value within 0.1 decade of the top would sit on the frame: one decade more.
    let top = if hi.ceil() - hi < 0.1 {
        hi.ceil() + 1.0
    } else {
        hi.ceil()
    };
    let lo = lo.floor();
    Ok((lo, if top > lo { top } else { lo + 1.0 }))
}

/// Label of the tick at 10^k: plain decimals from 0.001 to 10 000, else 1e{k}.
fn decade_label(k: f64) -> String {
    let k = k.round() as i32;
    match k {
        -3..=-1 => format!("{:.*}", (-k) as usize, 10f64.powi(k)),
        0..=4 => format!("{}", 10i64.pow(k as u32)),
        _ => format!("1e{k}"),
    }
}

/// Write `chart` as a PNG to `path`: bars from the bottom of the lowest decade, the value axis
/// labelled at every decade, group labels below, a legend of the bars, the marker and the
/// reference line to the right.
pub fn bar_chart_log(path: &Path, chart: &BarChart) -> Result<()> {
    let (lo, hi) = decades(chart).map_err(|e| plot_error(path, e))?;
    if chart
        .groups
        .iter()
        .any(|g| g.values.len() != chart.bars.len())
    {
        return Err(plot_error(path, "a group has not one value per bar"));
    }
    let mut legend: Vec<Series> = chart
        .bars
        .iter()
        .map(|b| Series {
            name: b.clone(),
            points: Vec::new(),
            style: SeriesStyle::Points,
        })
        .collect();
    legend.push(Series {
        name: chart.marker.clone(),
        points: Vec::new(),
        style: SeriesStyle::Line,
    });
    if let Some((name, _)) = &chart.reference {
        legend.push(Series {
            name: name.clone(),
            points: Vec::new(),
            style: SeriesStyle::Line,
        });
    }
    let legend_w = legend_width(&legend, u32::MAX).map_err(|e| plot_error(path, e))?;
    let w = (GROUP_W * chart.groups.len().max(1) as u32 + 120 + legend_w).max(LINE_PLOT_SIZE.0);
    render_png(path, (w, CHART_H), |root| {
        draw_bars(root, chart, (lo, hi), &legend, legend_w)
    })
}

fn draw_bars(
    root: &Area,
    chart: &BarChart,
    (lo, hi): (f64, f64),
    legend: &[Series],
    legend_w: u32,
) -> Drawn {
    let (w, _) = root.dim_in_pixel();
    let (title_area, body) = root.split_vertically(LINE_TITLE_H);
    draw_title(&title_area, &chart.title, TITLE_FONT)?;
    let (chart_area, legend_area) = body.split_horizontally(w - legend_w);
    let n = chart.groups.len() as f64;
    let x_axis = Axis {
        lo: 0.0,
        hi: n,
        ticks: Vec::new(),
        step: 1.0,
    };
    let mut y_axis = Axis::new(lo, hi, 12);
    y_axis.ticks = (lo as i64..=hi as i64).map(|k| k as f64).collect();
    let labels: Vec<String> = y_axis.ticks.iter().map(|&k| decade_label(k)).collect();
    let mut widest = 0.0f64;
    for l in &labels {
        widest = widest.max(text_width(l, TICK_FONT)?);
    }
    let y_area = widest.ceil() as u32 + 2 * TICK_LEN as u32 + 12 + LABEL_FONT as u32;
    let mut plot = ChartBuilder::on(&chart_area)
        .margin(LINE_MARGIN)
        .x_label_area_size(GROUP_LABEL_AREA)
        .y_label_area_size(y_area)
        .build_cartesian_2d(x_axis.clone(), y_axis.clone())?;
    plot.configure_mesh()
        .set_all_tick_mark_size(TICK_LEN)
        .bold_line_style(BLACK.mix(0.12))
        .axis_style(BLACK)
        .x_label_formatter(&no_label)
        .y_label_formatter(&no_label)
        .draw()?;
    let bars = chart.bars.len().max(1) as f64;
    let width = 0.8 / bars;
    let (bx, by) = root.get_base_pixel();
    for (gi, group) in chart.groups.iter().enumerate() {
        for (k, &(value, marker)) in group.values.iter().enumerate() {
            let x0 = gi as f64 + 0.1 + k as f64 * width;
            let x1 = x0 + width;
            if value > 0.0 && value.is_finite() {
                let top = value.log10().clamp(lo, hi);
                plot.draw_series(std::iter::once(Rectangle::new(
                    [(x0, lo), (x1, top)],
                    series_colour(k).filled(),
                )))?;
            } else {
                let (u, v) = plot.backend_coord(&(0.5 * (x0 + x1), lo));
                let anchor = (HPos::Center, VPos::Bottom);
                draw_text(
                    root,
                    "0",
                    (u - bx, v - by - 2),
                    TICK_FONT,
                    anchor,
                    Dir::Across,
                )?;
            }
            if marker > 0.0 && marker.is_finite() {
                let m = marker.log10().clamp(lo, hi);
                plot.draw_series(std::iter::once(PathElement::new(
                    vec![(x0, m), (x1, m)],
                    BLACK.stroke_width(MARKER_W),
                )))?;
            }
        }
        // The group's label, one or two lines, centred under it.
        let (u, v) = plot.backend_coord(&(gi as f64 + 0.5, lo));
        for (line, text) in group.label.split('\n').enumerate() {
            let pos = (
                u - bx,
                v - by + 2 * TICK_LEN + line as i32 * (TICK_FONT as i32 + 4),
            );
            let anchor = (HPos::Center, VPos::Top);
            draw_text(root, text, pos, TICK_FONT, anchor, Dir::Across)?;
        }
    }
    if let Some((_, value)) = &chart.reference {
        let r = value.log10();
        plot.draw_series(std::iter::once(PathElement::new(
            vec![(0.0, r), (n, r)],
            RGBColor(90, 90, 90).stroke_width(LINE_WIDTH),
        )))?;
    }
    plot.draw_series(std::iter::once(PathElement::new(
        vec![(0.0, hi), (n, hi), (n, lo)],
        BLACK.stroke_width(1),
    )))?;
    let mut pixels = chart_pixels(root, &plot, &x_axis, &y_axis);
    for (tick, label) in pixels.y_ticks.iter_mut().zip(labels) {
        tick.1 = label;
    }
    draw_axis_text(root, &pixels, ("", &chart.y_label), (0, y_area as i32))?;
    draw_bar_legend(&legend_area, legend, chart.bars.len())
}

/// The legend: a filled square per bar, then the marker (black) and the reference (grey) as
/// line samples.
fn draw_bar_legend(area: &Area, legend: &[Series], bars: usize) -> Drawn {
    let top = draw_legend_frame(area, legend.len())?;
    for (k, s) in legend.iter().enumerate() {
        let y = top + LEGEND_PAD + LEGEND_ROW * k as i32 + LEGEND_ROW / 2;
        let x = LEGEND_PAD;
        if k < bars {
            let half = LEGEND_ROW / 2 - 4;
            area.draw(&Rectangle::new(
                [
                    (x + LEGEND_SAMPLE / 2 - half, y - half),
                    (x + LEGEND_SAMPLE / 2 + half, y + half),
                ],
                series_colour(k).filled(),
            ))?;
        } else {
            let colour = if k == bars {
                BLACK
            } else {
                RGBColor(90, 90, 90)
            };
            area.draw(&PathElement::new(
                vec![(x, y), (x + LEGEND_SAMPLE, y)],
                colour.stroke_width(LINE_WIDTH),
            ))?;
        }
        let pos = (x + LEGEND_SAMPLE + LEGEND_GAP, y);
        draw_text(
            area,
            &s.name,
            pos,
            LEGEND_FONT,
            (HPos::Left, VPos::Center),
            Dir::Across,
        )?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decades_cover_every_positive_value_and_label_plainly() {
        let chart = BarChart {
            title: String::new(),
            y_label: String::new(),
            bars: vec!["a".into(), "b".into()],
            marker: "p90".into(),
            groups: vec![BarGroup {
                label: "g".into(),
                values: vec![(0.0, 0.0), (0.087, 25.0)],
            }],
            reference: Some(("g".into(), 9.81)),
        };
        assert_eq!(decades(&chart), Ok((-2.0, 2.0)));
        assert_eq!(decade_label(-2.0), "0.01");
        assert_eq!(decade_label(3.0), "1000");
        assert_eq!(decade_label(6.0), "1e6");
    }

    #[test]
    fn a_bar_chart_is_written_as_a_png() {
        let dir = std::env::temp_dir().join(format!("fluidbed-bars-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("bars.png");
        let group = |label: &str, v: f64| BarGroup {
            label: label.into(),
            values: vec![(v, 2.0 * v), (0.0, 0.0), (10.0 * v, 30.0 * v)],
        };
        let chart = BarChart {
            title: "budget".into(),
            y_label: "m/s²".into(),
            bars: vec!["p_p".into(), "viscous".into(), "packing".into()],
            marker: "90th percentile".into(),
            groups: vec![
                group("ktgf-pressure\ne = 0.90", 0.3),
                group("mppic\ne = 0.99", 1.0),
            ],
            reference: Some(("g".into(), 9.81)),
        };
        bar_chart_log(&path, &chart).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        // No positive value at all has no log axis: refused, nothing written.
        let empty = BarChart {
            groups: vec![BarGroup {
                label: "x".into(),
                values: vec![(0.0, 0.0); 3],
            }],
            reference: None,
            ..chart
        };
        assert!(bar_chart_log(&dir.join("none.png"), &empty).is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
