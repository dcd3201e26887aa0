//! What a run writes at its end besides the fields: summary.json (its statistics, extremes,
//! time-step limits) and the bubble files of `statistics/` (bubbles.csv, bubble_counts.csv).

use super::*;
use crate::analysis::{interior_solids_fraction, BubbleSummary};

pub(super) fn summary_json(case: &Case, backend: &str, r: &RunRecord) -> serde_json::Value {
    let last = r.probes.last().copied().unwrap_or_default();
    let fold = |f: fn(&ProbeRow) -> f64, max: bool| {
        r.probes
            .iter()
            .map(f)
            .fold(if max { f64::MIN } else { f64::MAX }, |a, b| {
                if max {
                    a.max(b)
                } else {
                    a.min(b)
                }
            })
    };
    serde_json::json!({
        "case": case.name,
        "backend": backend,
        "adapter": if backend.starts_with("cpu") { "none (CPU)".to_string() } else { backend.to_string() },
        "machine": super::machine::summary(),
        "stress_model": case.model.stress.as_str(),
        "steps": r.steps,
        "simulated_time": r.simulated_time,
        "wall_time": r.wall_time,
        "parcel_steps_per_second": r.parcel_steps / r.wall_time.max(1e-9),
        // Totals over the run (restarts included): outputs (probe rows, snapshots, ParaView
        // files) and checkpoints, each with its count.
        "output_write_seconds": r.output_write_seconds,
        "outputs_written": r.outputs_written,
        "checkpoint_write_seconds": r.checkpoint_write_seconds,
        "checkpoints_written": r.checkpoints_written,
        // "unphysical": finished, but Δp or the mass out left its physical band (run::health);
        // "overpacked": a cell went past εmax + PACKING_TOLERANCE after the start-up;
        // "elutriating": the bed was carried out by an inflow above the terminal velocity.
        "status": if r.failure.is_some() {
            "failed"
        } else if r.interrupted.is_some() {
            "interrupted"
        } else if r.health.status() == Some("unphysical") {
            "unphysical"
        } else if r.overpacking.steps > 0 {
            "overpacked"
        } else {
            r.health.status().unwrap_or("ok")
        },
        "health": r.health.summary(&super::health::Bands::of(case, settle_time(case))),
        "overpacking": r.overpacking.line(case.particles.packing_limit),
        "failure": r.failure,
        "warnings": r.warnings,
        "bed_weight_pressure": case.bed_weight_pressure(),
        "statistics": statistics_summary(case, r),
        "dt_limits": dt_limit_histogram(r),
        "packing_correction": {
            "solves": r.packing_solves,
            "iterations": r.packing_iterations,
            "unconverged": r.packing_unconverged,
            "repeated": r.packing_repeats,
            "steps_repeating": r.packing_repeat_steps,
        },
        "final": {
            "time": last.time,
            "pressure_drop": last.pressure_drop,
            "bed_height": last.bed_height,
            "max_solids_fraction": last.max_solids_fraction,
            "parcels": last.parcels,
            "mass": last.mass,
            "elutriated_mass": last.elutriated_mass,
        },
        "extremes": {
            "pressure_drop_min": fold(|p| p.pressure_drop, false),
            "pressure_drop_max": fold(|p| p.pressure_drop, true),
            "bed_height_max": fold(|p| p.bed_height, true),
            "max_solids_fraction": r.max_solids_fraction_seen,
        },
    })
}

/// The `statistics` entry of summary.json.
pub(super) fn statistics_summary(case: &Case, r: &RunRecord) -> serde_json::Value {
    let s = &r.statistics;
    let st = &case.statistics;
    let Some((first, last)) = r.statistics_window.filter(|_| s.samples > 0) else {
        return serde_json::json!({
            "samples": 0,
            "start": st.start,
            "interval": st.interval,
            "note": "no sample was taken: statistics.start is at or after the end of the run",
        });
    };
    serde_json::json!({
        "samples": s.samples,
        "start": st.start,
        "interval": st.interval,
        "first_sample": first,
        "last_sample": last,
        "bubble_threshold": match st.bubble_threshold {
            Some(t) => serde_json::json!(t),
            None => serde_json::json!("mean of extremes"),
        },
        "mean_bubble_threshold": s.threshold_sum as f64 / s.samples as f64,
        "pressure_drop_mean": s.pressure_drop_mean,
        "pressure_drop_std": s.pressure_drop_std(),
        "bubbles_per_sample": r.bubbles.iter().map(|b| b.summary.count as f64).sum::<f64>()
            / r.bubbles.len().max(1) as f64,
        "mean_bubble_diameter": mean_of(r.bubbles.iter().flat_map(|b| b.summary.diameters.iter().copied())),
        "min_bubble_cells": st.min_bubble_cells,
        "min_bubble_diameter": st.min_bubble_diameter,
        "small_voids_per_sample": r.bubbles.iter().map(|b| b.summary.small_voids as f64).sum::<f64>()
            / r.bubbles.len().max(1) as f64,
        "solids_fraction_in_bubbles": mean_of(r.bubbles.iter().map(|b| solids_fraction_in_bubbles(&b.summary)).filter(|v| v.is_finite())),
        "interior_solids_fraction_in_bubbles": mean_of(r.bubbles.iter().map(|b| interior_solids_fraction(&b.summary.bubbles)).filter(|v| v.is_finite())),
        "sampling_wall_time": r.statistics_wall_time,
        "sampling_share_of_wall_time": r.statistics_wall_time / r.wall_time.max(1e-9),
        "stress_budget": r.stress_budget.summary(),
        "files": "statistics/time_averages.csv, one PNG map per quantity, bubbles.csv, bubble_counts.csv, stress_budget.csv, probes/<name>_profile.csv",
    })
}

/// `statistics/bubbles.csv` (one row per bubble per sample) and `statistics/bubble_counts.csv`
/// (one row per sample), atomically, each headed by the run id `# run_id = …`.
pub fn write_bubbles(dir: &Path, run_id: &str, samples: &[BubbleSample]) -> Result<()> {
    let comment = output::run_id_comment(run_id);
    std::fs::create_dir_all(dir)
        .map_err(|e| Error::Output(format!("cannot create '{}': {e}", dir.display())))?;
    let bubbles = samples.iter().flat_map(|s| {
        s.summary.bubbles.iter().enumerate().map(|(k, b)| {
            let [x, y] = b.centroid;
            let shape = (b.cells, b.area, b.equivalent_diameter);
            let inside = (
                b.enclosed_cells,
                b.interior_cells,
                b.interior_solids_fraction,
            );
            (
                s.time,
                s.summary.threshold,
                k,
                shape.0,
                shape.1,
                shape.2,
                x,
                y,
                b.mean_solids_fraction,
                inside.0,
                inside.1,
                inside.2,
            )
        })
    });
    output::write_csv_with_comment(
        &dir.join("bubbles.csv"),
        Some(&comment),
        &[
            "time",
            "threshold",
            "bubble",
            "cells",
            "area",
            "equivalent_diameter",
            "x",
            "y",
            "solids_fraction",
            "enclosed_cells",
            "interior_cells",
            "interior_solids_fraction",
        ],
        bubbles,
    )?;
    let counts = samples.iter().map(|s| {
        let largest = s
            .summary
            .largest
            .as_ref()
            .map_or(0.0, |b| b.equivalent_diameter);
        let largest_interior = s
            .summary
            .largest
            .as_ref()
            .map_or(f64::NAN, |b| b.interior_solids_fraction);
        (
            s.time,
            s.summary.threshold,
            s.summary.count,
            s.summary.small_voids,
            largest,
            largest_interior,
            total_area(&s.summary),
            solids_fraction_in_bubbles(&s.summary),
            interior_solids_fraction(&s.summary.bubbles),
        )
    });
    output::write_csv_with_comment(
        &dir.join("bubble_counts.csv"),
        Some(&comment),
        &[
            "time",
            "threshold",
            "bubbles",
            "small_voids",
            "largest_diameter",
            "largest_interior_solids_fraction",
            "total_area",
            "solids_fraction_in_bubbles",
            "interior_solids_fraction",
        ],
        counts,
    )
}

/// Area of all bubbles of a sample (m² per unit depth).
pub(super) fn total_area(s: &BubbleSummary) -> f64 {
    s.bubbles.iter().fold(0.0, |a, b| a + b.area)
}

/// Area-weighted mean solids fraction inside the bubbles of a sample (NaN without bubbles).
pub(super) fn solids_fraction_in_bubbles(s: &BubbleSummary) -> f64 {
    let area = total_area(s);
    if area > 0.0 {
        s.bubbles
            .iter()
            .map(|b| b.area * b.mean_solids_fraction)
            .sum::<f64>()
            / area
    } else {
        f64::NAN
    }
}

/// Mean of the values (NaN when there are none; JSON writes it as null).
pub(super) fn mean_of(values: impl Iterator<Item = f64>) -> f64 {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), v| (s + v, n + 1));
    if n == 0 {
        f64::NAN
    } else {
        sum / n as f64
    }
}

/// How many steps each bound set Δt, by name (summary.json `dt_limits`).
pub(super) fn dt_limit_histogram(r: &RunRecord) -> serde_json::Value {
    let mut m = serde_json::Map::new();
    for (limit, n) in DtLimit::ALL.iter().zip(r.dt_limits) {
        m.insert(limit.as_str().to_string(), n.into());
    }
    serde_json::Value::Object(m)
}
