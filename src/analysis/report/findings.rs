//! The report's "The paper's four findings" section (issue 27): each finding of the paper as a
//! measure computed from the runs' own statistics files, with its sampling uncertainty, and a
//! verdict that says only whether a difference exceeds twice its standard error and which way
//! it points. No constant is tuned to a finding: the measures are fixed here, before any run.

use super::*;
use crate::analysis::plot::line_plots;

/// Batches of the batch-means estimate. Five batches of the bubbling bed's ≥ 100 samples are
/// ≥ 2 s each, several bubble passages (≈ 0.3 s), so the batch means are nearly independent.
pub const BATCHES: usize = 5;
/// A difference beyond this many standard errors is one the sampling does not explain (about
/// 95 % for normally distributed batch means).
pub const SIGNIFICANCE: f64 = 2.0;
/// Equivalent diameter above which a void counts toward breakage (m): the paper's broken
/// bubble is two or more such bubbles at once (six cells of the jet bed).
pub const BREAKAGE_DIAMETER: f64 = 0.03;
/// Half-width of the window of the single bubble's local line fit (s): five samples at the jet
/// bed's 0.01 s interval.
pub const JET_FIT_HALF_WIDTH: f64 = 0.025;
/// Times after the jet opened at which the single bubble's size is compared (s).
pub const JET_TIMES: [f64; 3] = [0.2, 0.3, 0.4];

/// A value (SI) and its standard error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    pub value: f64,
    pub std_error: f64,
}

impl Estimate {
    /// `self − other`, the errors independent.
    pub fn minus(self, other: Estimate) -> Estimate {
        Estimate {
            value: self.value - other.value,
            std_error: self.std_error.hypot(other.std_error),
        }
    }
    /// |value| beyond [`SIGNIFICANCE`] standard errors.
    pub fn significant(self) -> bool {
        self.value.abs() > SIGNIFICANCE * self.std_error
    }
    fn show(self, scale: f64, decimals: usize) -> String {
        format!(
            "{:.*} ± {:.*}",
            decimals,
            scale * self.value,
            decimals,
            scale * self.std_error
        )
    }
}

fn show(e: Option<Estimate>, scale: f64, decimals: usize) -> String {
    e.map_or("–".into(), |e| e.show(scale, decimals))
}

/// Batch means of a time-ordered series: the mean of `batches` equal contiguous batches (the
/// `len % batches` earliest samples left out) and the standard error σ_B/√B of that mean, σ_B
/// the sample standard deviation of the batch means. `None` with fewer than two samples a batch.
pub fn batch_means(values: &[f64], batches: usize) -> Option<Estimate> {
    let n = values.len() / batches.max(1);
    if batches < 2 || n < 2 {
        return None;
    }
    let skip = values.len() - n * batches;
    let means: Vec<f64> = values[skip..]
        .chunks(n)
        .map(|c| c.iter().sum::<f64>() / n as f64)
        .collect();
    let mean = means.iter().sum::<f64>() / batches as f64;
    let var = means.iter().map(|m| (m - mean).powi(2)).sum::<f64>() / (batches - 1) as f64;
    Some(Estimate {
        value: mean,
        std_error: (var / batches as f64).sqrt(),
    })
}

/// The value at `t0` of a noisy transient (a growing bubble has no stationary mean): the
/// least-squares line through the finite samples within `half_width` of `t0`, and the standard
/// error of its value at `t0` from the residuals, s² (1/n + (t0 − t̄)²/Sxx). `None` with fewer
/// than three samples.
pub fn local_linear(points: &[(f64, f64)], t0: f64, half_width: f64) -> Option<Estimate> {
    let w: Vec<(f64, f64)> = points
        .iter()
        .filter(|p| (p.0 - t0).abs() <= half_width + 1e-9 && p.1.is_finite())
        .copied()
        .collect();
    let n = w.len() as f64;
    if w.len() < 3 {
        return None;
    }
    let tm = w.iter().map(|p| p.0).sum::<f64>() / n;
    let ym = w.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = w.iter().map(|p| (p.0 - tm).powi(2)).sum();
    let sxy: f64 = w.iter().map(|p| (p.0 - tm) * (p.1 - ym)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    let s2 = w
        .iter()
        .map(|p| (p.1 - ym - slope * (p.0 - tm)).powi(2))
        .sum::<f64>()
        / (n - 2.0);
    Some(Estimate {
        value: ym + slope * (t0 - tm),
        std_error: (s2 * (1.0 / n + (t0 - tm).powi(2) / sxx)).sqrt(),
    })
}

/// Rows of a per-bubble table grouped by their sample time (the rows of one sample are
/// consecutive): (time, row indices).
fn by_sample(time: &[f64]) -> Vec<(f64, Vec<usize>)> {
    let mut out: Vec<(f64, Vec<usize>)> = Vec::new();
    for (k, &t) in time.iter().enumerate() {
        match out.last_mut() {
            Some((last, rows)) if *last == t => rows.push(k),
            _ => out.push((t, vec![k])),
        }
    }
    out
}

/// Samples with at least two bubbles larger than [`BREAKAGE_DIAMETER`], from the per-bubble
/// rows (time, equivalent diameter): their count and the first one's time.
pub fn breakage(time: &[f64], diameter: &[f64]) -> (usize, Option<f64>) {
    let broken: Vec<f64> = by_sample(time)
        .into_iter()
        .filter(|(_, rows)| {
            rows.iter()
                .filter(|&&k| diameter[k] > BREAKAGE_DIAMETER)
                .count()
                >= 2
        })
        .map(|(t, _)| t)
        .collect();
    (broken.len(), broken.first().copied())
}

/// Per sample, the area-weighted mean over its bubbles of `value(row)`: samples without a
/// bubble are left out. Rows: (time, area).
fn area_weighted(time: &[f64], area: &[f64], value: impl Fn(usize) -> f64) -> Vec<f64> {
    by_sample(time)
        .into_iter()
        .filter_map(|(_, rows)| {
            let a: f64 = rows.iter().map(|&k| area[k]).sum();
            (a > 0.0).then(|| rows.iter().map(|&k| area[k] * value(k)).sum::<f64>() / a)
        })
        .collect()
}

/// Per sample, the share of the probe line's points below the sample's bubble threshold in
/// the centre band (|x − xc| ≤ W/6) minus that in the two wall bands (|x − xc| ≥ W/3), and the
/// share over the whole line. `line`: (time, x, εp) rows in time order; `thresholds`: (time,
/// threshold) of the statistics samples; a probe time takes the nearest sample's threshold
/// (it moves little between samples), none farther than `tolerance`.
pub fn probability_contrast(
    line: &[(f64, f64, f64)],
    thresholds: &[(f64, f64)],
    centre: f64,
    width: f64,
    tolerance: f64,
) -> (Vec<f64>, Vec<f64>) {
    let (mut contrast, mut overall) = (Vec::new(), Vec::new());
    let times: Vec<f64> = line.iter().map(|r| r.0).collect();
    for (t, rows) in by_sample(&times) {
        let Some(&(_, threshold)) = thresholds.iter().find(|s| (s.0 - t).abs() <= tolerance) else {
            continue;
        };
        let share = |keep: &dyn Fn(f64) -> bool| {
            let pts: Vec<&(f64, f64, f64)> = rows
                .iter()
                .map(|&k| &line[k])
                .filter(|r| keep(r.1))
                .collect();
            let below = pts.iter().filter(|r| r.2 < threshold).count();
            below as f64 / pts.len().max(1) as f64
        };
        let off = |x: f64| (x - centre).abs();
        contrast.push(share(&|x| off(x) <= width / 6.0) - share(&|x| off(x) >= width / 3.0));
        overall.push(share(&|_| true));
    }
    (contrast, overall)
}

/// The single bubble of one jet run.
struct JetBubble {
    /// Largest-bubble equivalent diameter at each of [`JET_TIMES`] (m).
    size: Vec<Option<Estimate>>,
    /// Samples with a broken bubble and the first one (s after the opening).
    broken: usize,
    first_broken: Option<f64>,
    samples: usize,
}

fn jet_bubble(r: &RunData) -> Result<JetBubble> {
    let (count, largest) = bubble_series(r)?;
    let bubbles = Table::read(&r.dir.join("statistics/bubbles.csv"))?;
    let opened = r.case.gas.jet_start_time;
    let time: Vec<f64> = bubbles.column("time")?.iter().map(|t| t - opened).collect();
    let (broken, first_broken) = breakage(&time, &bubbles.column("equivalent_diameter")?);
    Ok(JetBubble {
        size: JET_TIMES
            .iter()
            .map(|&t| local_linear(&largest, t, JET_FIT_HALF_WIDTH))
            .collect(),
        broken,
        first_broken,
        samples: count.len(),
    })
}

/// The bubbling bed's measures of one run, each a batch-means estimate over its samples.
struct BubblingMeasures {
    /// Area-weighted mean |x − xc|/(W/2) of the bubbles (0: on the axis, 1: at a wall).
    lateral_offset: Option<Estimate>,
    /// Area-weighted mean height of the bubbles (m).
    height: Option<Estimate>,
    /// Mean εp over the bubbles' interior cells.
    interior_solids: Option<Estimate>,
    /// Centre-minus-wall void share at 0.25 m, and the share over the whole line.
    contrast: Option<Estimate>,
    void_share: Option<Estimate>,
    samples: usize,
}

fn bubbling_measures(r: &RunData) -> Result<BubblingMeasures> {
    let width = r.case.domain.width;
    let centre = 0.5 * width;
    let b = Table::read(&r.dir.join("statistics/bubbles.csv"))?;
    let (time, area, x, y) = (
        b.column("time")?,
        b.column("area")?,
        b.column("x")?,
        b.column("y")?,
    );
    let offset = area_weighted(&time, &area, |k| (x[k] - centre).abs() / (0.5 * width));
    let height = area_weighted(&time, &area, |k| y[k]);
    let counts = Table::read(&r.dir.join("statistics/bubble_counts.csv"))?;
    let interior: Vec<f64> = counts
        .column("interior_solids_fraction")?
        .into_iter()
        .filter(|v| v.is_finite())
        .collect();
    let thresholds: Vec<(f64, f64)> = counts
        .column("time")?
        .into_iter()
        .zip(counts.column("threshold")?)
        .collect();
    let probe = Table::read(&r.dir.join("probes/lateral_0.25m.csv"))?;
    let line: Vec<(f64, f64, f64)> = probe
        .column("time")?
        .into_iter()
        .zip(probe.column("x")?)
        .zip(probe.column("solids_fraction")?)
        .map(|((t, x), e)| (t, x, e))
        .collect();
    // Probes are written on the output clock, samples on the statistics clock from their start.
    let tolerance = 0.5 * r.case.statistics.interval;
    let (contrast, share) = probability_contrast(&line, &thresholds, centre, width, tolerance);
    Ok(BubblingMeasures {
        lateral_offset: batch_means(&offset, BATCHES),
        height: batch_means(&height, BATCHES),
        interior_solids: batch_means(&interior, BATCHES),
        contrast: batch_means(&contrast, BATCHES),
        void_share: batch_means(&share, BATCHES),
        samples: thresholds.len(),
    })
}

/// "as the paper finds", "opposite to the paper" or "no difference beyond 2 s.e." for a
/// difference the paper expects of sign `expected`.
fn verdict(d: Option<Estimate>, expected: f64) -> &'static str {
    match d {
        None => "not measurable (too few samples)",
        Some(d) if !d.significant() => "no difference beyond 2 standard errors",
        Some(d) if d.value * expected > 0.0 => "as the paper finds",
        Some(_) => "opposite to the paper",
    }
}

fn diff(a: Option<Estimate>, b: Option<Estimate>) -> Option<Estimate> {
    Some(a?.minus(b?))
}

fn find<'a>(runs: &[&'a RunData], model: StressModel, e: f64) -> Option<&'a RunData> {
    runs.iter()
        .find(|r| r.combo.model == model && (r.combo.restitution - e).abs() < 1e-9)
        .copied()
}

/// Finding 1's figure: `ktgf-pressure` against `ktgf-stress`, largest bubble and bubble count
/// on one time axis.
fn ktgf_jet_figure(o: &ReportOptions, runs: &[&RunData]) -> Result<()> {
    let (mut size, mut count) = (Vec::new(), Vec::new());
    for r in runs.iter().filter(|r| r.combo.model != StressModel::Mppic) {
        let (c, d) = bubble_series(r)?;
        let style = SeriesStyle::Line;
        size.push(Series {
            name: r.combo.label(),
            points: d.into_iter().map(|(t, d)| (t, 1e3 * d)).collect(),
            style,
        });
        count.push(Series {
            name: r.combo.label(),
            points: c,
            style,
        });
    }
    let x_range = Some((0.0, o.jet_end_time));
    line_plots(
        &fig(o, "finding1_ktgf_pressure_vs_stress.png"),
        &[
            LinePlot {
                title: "Jet bed: largest bubble, ktgf-pressure against ktgf-stress".into(),
                x_label: "time after the jet opened (s)".into(),
                y_label: "equivalent diameter (mm)".into(),
                series: size,
                x_range,
                y_range: None,
            },
            LinePlot {
                title: "Jet bed: bubbles at once".into(),
                x_label: "time after the jet opened (s)".into(),
                y_label: "bubbles".into(),
                series: count,
                x_range,
                y_range: None,
            },
        ],
    )
}

/// The section: one table and verdict per finding.
pub(super) fn findings_section(
    o: &ReportOptions,
    jet: &[&RunData],
    bubbling: &[&RunData],
    md: &mut String,
) -> Result<()> {
    md.push_str(&format!(
        "## The paper's four findings, with their sampling uncertainty\n\n\
         Each measure is fixed in `src/analysis/report/findings.rs`, not fitted to the paper. The bubbling bed's are batch means ({BATCHES} contiguous batches of its samples; ± one standard error of their mean). \
         The single bubble is a transient, so its size at a time is a least-squares line through the samples within ±{JET_FIT_HALF_WIDTH} s (± the standard error of the line's value there). \
         A verdict says whether a difference exceeds {SIGNIFICANCE} standard errors and which way it points; one seed per run, so the jet bed's run-to-run scatter is not in its error.\n\n"
    ));
    // 1. The single bubble.
    ktgf_jet_figure(o, jet)?;
    md.push_str(&format!(
        "### 1. Single-bubble size and breakage (jet bed)\n\nThe paper: the solid pressure alone gives a larger bubble that does not break; the full stress breaks it. \
         Breakage here: a sample with two or more bubbles above {:.0} mm at once.\n\n\
         ![ktgf-pressure against ktgf-stress](figures/finding1_ktgf_pressure_vs_stress.png)\n\n\
         | run | {} | samples with a broken bubble | first (s) |\n|---|{}---|---|\n",
        1e3 * BREAKAGE_DIAMETER,
        JET_TIMES
            .iter()
            .map(|t| format!("largest at {t:.1} s (mm)"))
            .collect::<Vec<_>>()
            .join(" | "),
        "---|".repeat(JET_TIMES.len())
    ));
    let mut jets = Vec::new();
    for r in jet {
        let b = jet_bubble(r)?;
        md.push_str(&format!(
            "| {} | {} | {} of {} | {} |\n",
            r.combo.label(),
            b.size
                .iter()
                .map(|s| show(*s, 1e3, 1))
                .collect::<Vec<_>>()
                .join(" | "),
            b.broken,
            b.samples,
            b.first_broken.map_or("–".into(), |t| format!("{t:.2}"))
        ));
        jets.push((r.combo, b));
    }
    md.push('\n');
    let last = JET_TIMES.len() - 1;
    for e in RESTITUTIONS {
        let get = |m: StressModel| {
            jets.iter()
                .find(|(c, _)| c.model == m && (c.restitution - e).abs() < 1e-9)
                .map(|(_, b)| b)
        };
        if let (Some(p), Some(s)) = (get(StressModel::KtgfPressure), get(StressModel::KtgfStress)) {
            let d = diff(p.size[last], s.size[last]);
            md.push_str(&format!(
                "- e = {e:.2}: ktgf-pressure minus ktgf-stress at {:.1} s: {} mm, {}; broken samples {} (pressure) and {} (stress), where the paper has none and some.\n",
                JET_TIMES[last],
                show(d, 1e3, 1),
                verdict(d, 1.0),
                p.broken,
                s.broken
            ));
        }
    }
    md.push('\n');
    // 2–4. The bubbling bed.
    let measures: Vec<(&RunData, BubblingMeasures)> = bubbling
        .iter()
        .map(|r| Ok((*r, bubbling_measures(r)?)))
        .collect::<Result<_>>()?;
    let get = |m: StressModel, e: f64| {
        find(bubbling, m, e).and_then(|r| {
            measures
                .iter()
                .find(|(q, _)| std::ptr::eq(*q, r))
                .map(|(_, b)| b)
        })
    };
    md.push_str("### 2. Bubble path toward the centre and the surface (bubbling bed)\n\nThe paper: with the full stress the bubbles rise through the centre and form mostly near the surface; with the solid pressure alone they form through the whole bed and more near the bottom. \
        Measures: the bubbles' area-weighted mean distance from the axis, |x − xc|/(W/2) (0 on the axis, 1 at a wall), and their area-weighted mean height.\n\n\
        | run | samples | distance from the axis | mean height (mm) |\n|---|---|---|---|\n");
    for (r, b) in &measures {
        md.push_str(&format!(
            "| {} | {} | {} | {} |\n",
            r.combo.label(),
            b.samples,
            show(b.lateral_offset, 1.0, 3),
            show(b.height, 1e3, 0)
        ));
    }
    md.push('\n');
    for e in RESTITUTIONS {
        let (p, s) = (
            get(StressModel::KtgfPressure, e),
            get(StressModel::KtgfStress, e),
        );
        if let (Some(p), Some(s)) = (p, s) {
            let d_off = diff(s.lateral_offset, p.lateral_offset);
            let d_h = diff(s.height, p.height);
            md.push_str(&format!(
                "- e = {e:.2}, ktgf-stress minus ktgf-pressure: distance from the axis {} ({}), height {} mm ({}).\n",
                show(d_off, 1.0, 3),
                verdict(d_off, -1.0),
                show(d_h, 1e3, 0),
                verdict(d_h, 1.0)
            ));
        }
    }
    md.push_str("\n### 3. Solids inside bubbles against the restitution coefficient (bubbling bed)\n\nThe paper: from 5 % at e = 0.90 to 30 % at e = 0.99. Measure: each sample's mean εp over its bubbles' interior cells (as Fig. 6; samples whose bubbles have no interior left out).\n\n| model | e = 0.90 | e = 0.99 | e = 0.99 minus e = 0.90 | verdict |\n|---|---|---|---|---|\n");
    for m in MODELS {
        let (a, b) = (get(m, 0.90), get(m, 0.99));
        let (a, b) = (
            a.and_then(|x| x.interior_solids),
            b.and_then(|x| x.interior_solids),
        );
        let d = diff(b, a);
        md.push_str(&format!(
            "| {} | {} | {} | {} | {} |\n",
            m.as_str(),
            show(a, 1.0, 3),
            show(b, 1.0, 3),
            show(d, 1.0, 3),
            verdict(d, 1.0)
        ));
    }
    md.push_str("\n### 4. Bubble probability at 0.25 m (bubbling bed)\n\nThe paper: with the full stress the bubbles pass through the centre, closer to the measurement; with the solid pressure alone the probability fluctuates across the whole width. \
        Measure, per sample on the probe line: the share of points below the sample's bubble threshold in the central third (|x − xc| ≤ W/6) minus that in the outer thirds (|x − xc| ≥ W/3), and the share over the whole line. \
        This counts every void, the small ones too, unlike Fig. 4's profile; Table 2 compares the profiles with a measurement where one is given.\n\n\
        | run | centre minus walls | share over the line |\n|---|---|---|\n");
    for (r, b) in &measures {
        md.push_str(&format!(
            "| {} | {} | {} |\n",
            r.combo.label(),
            show(b.contrast, 1.0, 3),
            show(b.void_share, 1.0, 3)
        ));
    }
    md.push('\n');
    for e in RESTITUTIONS {
        if let (Some(p), Some(s)) = (
            get(StressModel::KtgfPressure, e),
            get(StressModel::KtgfStress, e),
        ) {
            let d = diff(s.contrast, p.contrast);
            md.push_str(&format!(
                "- e = {e:.2}, ktgf-stress minus ktgf-pressure, centre minus walls: {} ({}).\n",
                show(d, 1.0, 3),
                verdict(d, 1.0)
            ));
        }
    }
    md.push('\n');
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn batch_means_by_hand() {
        // 1..=10 in 5 batches: means 1.5, 3.5, 5.5, 7.5, 9.5; their s.d. √(40/4) = √10, so the
        // standard error is √10/√5 = √2.
        let v: Vec<f64> = (1..=10).map(f64::from).collect();
        let e = batch_means(&v, 5).unwrap();
        assert_eq!(e.value, 5.5);
        assert!((e.std_error - 2f64.sqrt()).abs() < 1e-12);
        // 12 samples: the two earliest are left out, so the batches are (3,4)…(11,12).
        let v: Vec<f64> = (1..=12).map(f64::from).collect();
        assert_eq!(batch_means(&v, 5).unwrap().value, 7.5);
        // A constant series has no error; too few samples give none.
        let c = batch_means(&[2.0; 20], 5).unwrap();
        assert_eq!((c.value, c.std_error), (2.0, 0.0));
        assert!(batch_means(&[1.0; 9], 5).is_none());
    }

    #[test]
    fn local_line_by_hand() {
        // Exactly on y = 2 + 3t: the value anywhere on the line, no error.
        let p: Vec<(f64, f64)> = (0..10)
            .map(|k| (0.01 * k as f64, 2.0 + 0.03 * k as f64))
            .collect();
        let e = local_linear(&p, 0.05, 0.025).unwrap();
        assert!((e.value - 2.15).abs() < 1e-12 && e.std_error < 1e-12);
        // ±0.1 alternating about y = 1 at t = −1, 0, 1: the line through (−1, 1.1), (0, 0.9),
        // (1, 1.1) is flat at 31/30; residuals 1/15, −2/15, 1/15 give s² = 6/225, and at the
        // centre the error is √(s²/3) = √2/15.
        let p = [(-1.0, 1.1), (0.0, 0.9), (1.0, 1.1)];
        let e = local_linear(&p, 0.0, 1.0).unwrap();
        assert!((e.value - 31.0 / 30.0).abs() < 1e-12);
        assert!((e.std_error - 2f64.sqrt() / 15.0).abs() < 1e-12);
        assert!(local_linear(&p[..2], 0.0, 1.0).is_none());
    }

    #[test]
    fn breakage_needs_two_large_bubbles_in_one_sample() {
        let time = [0.1, 0.1, 0.2, 0.2, 0.2, 0.3];
        let d = [0.05, 0.02, 0.04, 0.031, 0.01, 0.08];
        assert_eq!(breakage(&time, &d), (1, Some(0.2)));
        assert_eq!(breakage(&[0.1], &[0.5]), (0, None));
    }

    #[test]
    fn contrast_of_a_central_void() {
        // Six points across a 0.6 m bed, centre 0.3: x = 0.05 … 0.55. A void at the two
        // central points (|x − 0.3| ≤ 0.1) in the first sample; all dense in the second; the
        // third has no statistics sample within 0.05 s and is skipped.
        let xs = [0.05, 0.15, 0.25, 0.35, 0.45, 0.55];
        let mut line = Vec::new();
        for (t, void) in [(1.0, true), (1.1, false), (1.2, true)] {
            for &x in &xs {
                let central = (x - 0.3f64).abs() <= 0.1;
                line.push((t, x, if void && central { 0.1 } else { 0.58 }));
            }
        }
        let thresholds = [(1.0004, 0.3), (1.1, 0.3)];
        let (c, s) = probability_contrast(&line, &thresholds, 0.3, 0.6, 0.05);
        // Centre: |x − 0.3| ≤ 0.1, the points at 0.25 and 0.35; walls: |x − 0.3| ≥ 0.2, those
        // at 0.05 and 0.55, none below the threshold.
        assert_eq!(c, vec![1.0, 0.0]);
        assert_eq!(s, vec![2.0 / 6.0, 0.0]);
    }

    #[test]
    fn verdicts_need_two_standard_errors() {
        let e = |value, std_error| Some(Estimate { value, std_error });
        assert_eq!(verdict(e(0.05, 0.02), 1.0), "as the paper finds");
        assert_eq!(verdict(e(-0.05, 0.02), 1.0), "opposite to the paper");
        assert_eq!(
            verdict(e(0.03, 0.02), 1.0),
            "no difference beyond 2 standard errors"
        );
        assert_eq!(verdict(None, 1.0), "not measurable (too few samples)");
        let d = Estimate {
            value: 3.0,
            std_error: 3.0,
        }
        .minus(Estimate {
            value: 1.0,
            std_error: 4.0,
        });
        assert_eq!((d.value, d.std_error), (2.0, 5.0));
    }
}
