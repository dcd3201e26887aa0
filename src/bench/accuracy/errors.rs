//! A run's errors against the reference: time-averaged fields, bubble size, bed height and
//! pressure drop.

use super::*;

/// The errors of a run against the reference (fractions, not %).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Errors {
    /// RMSD of the time-averaged εp field on the coarser grid, over the reference bed's mean εp.
    pub solids_fraction: f64,
    /// RMSD of the lateral bubble-probability profile (probability itself, 0–1: a fraction of
    /// the time, not relative to the profile, whose mean is near zero where bubbles are rare).
    pub bubble_profile: f64,
    pub pressure_drop: f64,
    pub pressure_drop_std: f64,
    /// Relative error of the time-averaged bed height (the bed expansion).
    pub bed_height: f64,
    /// Mean relative error of the largest bubble's diameter at fixed times (jet bed; NaN else).
    pub bubble_diameter: f64,
    /// The largest of the above, the standard deviation left out (its own sampling error over
    /// the window is the floor's size; it is reported, not ranked on).
    pub combined: f64,
}

pub(super) fn errors(
    run: &RunMeasurement,
    reference: &RunMeasurement,
    m: &BedMeasures,
    height: f64,
) -> Errors {
    if run.solids_fraction.values.is_empty() {
        let nan = f64::NAN;
        return Errors {
            solids_fraction: nan,
            bubble_profile: nan,
            pressure_drop: nan,
            pressure_drop_std: nan,
            bed_height: nan,
            bubble_diameter: nan,
            combined: nan,
        };
    }
    let y = m.profile_height / height;
    let bubble_diameter = if m.bubble_times.is_empty() {
        f64::NAN
    } else {
        let at = |series: &[(f64, f64)]| -> Vec<(f64, f64)> {
            m.bubble_times
                .iter()
                .filter_map(|&t| series.iter().find(|(s, _)| (s - t).abs() < 1e-3).copied())
                .collect()
        };
        metrics::series_relative_error(
            &at(&run.largest_bubble),
            &at(&reference.largest_bubble),
            1e-3,
        )
        .unwrap_or(f64::NAN)
    };
    let mut e = Errors {
        solids_fraction: metrics::field_rmsd(&run.solids_fraction, &reference.solids_fraction)
            / metrics::mean_where_above(&reference.solids_fraction, 0.1),
        bubble_profile: metrics::profile_rmsd(
            &run.bubble_probability,
            &reference.bubble_probability,
            y,
        ),
        pressure_drop: metrics::relative_error(
            run.pressure_drop_mean,
            reference.pressure_drop_mean,
        ),
        pressure_drop_std: metrics::relative_error(
            run.pressure_drop_std,
            reference.pressure_drop_std,
        ),
        bed_height: metrics::relative_error(run.bed_height_mean, reference.bed_height_mean),
        bubble_diameter,
        combined: 0.0,
    };
    e.combined = [
        e.solids_fraction,
        e.bubble_profile,
        e.pressure_drop,
        e.bed_height,
        e.bubble_diameter,
    ]
    .into_iter()
    .filter(|v| !v.is_nan())
    .fold(0.0, f64::max);
    if run.facts.status != "ok" && run.facts.status != "overpacked" {
        e.combined = f64::NAN;
    }
    e
}

/// The sweep's errors of one finished run against another (`fluidbed bench accuracy --compare
/// RUN --against REFERENCE`): each folder's `case.toml`, `summary.json`, `probes.csv` and
/// `statistics/`; both runs need the same statistics window for the numbers to mean anything.
pub fn compare_runs(run: &Path, reference: &Path, bed: Bed) -> Result<Errors> {
    let case_of = |dir: &Path| load_case(&dir.join("case.toml"), &[]);
    let (run_case, reference_case) = (case_of(run)?, case_of(reference)?);
    let start = reference_case.statistics.start;
    let mut m = measures(bed, &reference_case, reference_case.output.end_time);
    m.statistics_start = start;
    let run_m = measure(run, &run_case, start, false)?;
    let reference_m = measure(reference, &reference_case, start, false)?;
    Ok(errors(
        &run_m,
        &reference_m,
        &m,
        reference_case.domain.height,
    ))
}
