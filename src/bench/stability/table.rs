//! The suite's files: `stability.csv` (every run, every number) and `stability.md` (the table
//! and the overrides of each scenario), both written atomically.

use super::{scenarios, RunResult};
use crate::io::output::{write_atomic, write_csv};
use crate::Result;
use std::path::Path;

/// The CSV's columns, in order.
pub const CSV_COLUMNS: [&str; 27] = [
    "scenario",
    "model",
    "outcome",
    "reason",
    "packing_limit",
    "peak_solids_fraction",
    "overpacked_outputs",
    "peak_step_solids_fraction",
    "grid_mass_error",
    "grid_mass_error_scattered",
    "parcel_mass_error",
    "dt_min",
    "dt_median",
    "steps",
    "simulated_time",
    "end_time",
    "wall_time",
    "emptied_at",
    "max_parcel_speed",
    "median_parcel_speed",
    "bed_height_change",
    "max_parcel_displacement",
    "p99_parcel_displacement",
    "max_window_displacement",
    "p99_window_displacement",
    "case",
    "overrides",
];

/// One CSV row of `r` (numbers in their shortest exact form; NaN where the run gave none).
fn csv_row(r: &RunResult) -> Vec<String> {
    vec![
        r.scenario.clone(),
        r.model.clone(),
        r.outcome.label().into(),
        r.outcome.reason().into(),
        r.packing_limit.to_string(),
        r.peak_solids_fraction.to_string(),
        r.overpacked_outputs.to_string(),
        r.peak_step_solids_fraction.to_string(),
        r.grid_mass_error.to_string(),
        r.grid_mass_error_scattered.to_string(),
        r.parcel_mass_error.to_string(),
        r.dt_min.to_string(),
        r.dt_median.to_string(),
        r.steps.to_string(),
        r.simulated_time.to_string(),
        r.end_time.to_string(),
        r.wall_time.to_string(),
        r.emptied_at.map_or(String::new(), |t| t.to_string()),
        r.max_parcel_speed.to_string(),
        r.median_parcel_speed.to_string(),
        r.bed_height_change.to_string(),
        r.max_parcel_displacement.to_string(),
        r.p99_parcel_displacement.to_string(),
        r.max_window_displacement.to_string(),
        r.p99_window_displacement.to_string(),
        r.case_file.display().to_string(),
        r.overrides.join(" "),
    ]
}

/// `x` in scientific notation with `digits` decimals, "0" for zero, "–" for NaN.
fn sci(x: f64, digits: usize) -> String {
    if x.is_nan() {
        "–".into()
    } else if x == 0.0 {
        "0".into()
    } else {
        format!("{x:.digits$e}")
    }
}

/// `x` with `decimals` decimals, "–" for NaN.
fn fixed(x: f64, decimals: usize) -> String {
    if x.is_nan() {
        "–".into()
    } else {
        format!("{x:.decimals$}")
    }
}

/// The Markdown table of `results`, then each scenario's overrides. `heading` goes first.
pub fn markdown(results: &[RunResult], heading: &str) -> String {
    let mut md = format!("{heading}\n\n");
    md.push_str(
        "| scenario | model | outcome | peak εp (outputs) | outputs > εmax+0.02 | grid mass err: alive / scattered | parcel mass err | Δt min (s) | Δt median (s) | steps | t (s) | wall (s) | notes |\n",
    );
    md.push_str("|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
    for r in results {
        let outcome = match &r.outcome {
            super::Outcome::Completed => "completed".to_string(),
            super::Outcome::Diverged(why) => format!("**diverged**: {why}"),
            super::Outcome::Refused(why) => format!("refused before start: {why}"),
        };
        let mut notes = Vec::new();
        if let Some(t) = r.emptied_at {
            notes.push(format!("empty at {t:.3} s"));
        }
        if r.scenario == "no-inflow" {
            notes.push(format!(
                "at the end: parcel speed max {} m/s, median {} m/s; bed height change {} mm; parcels moved up to {} mm from the start (99 % within {} mm), up to {} mm in the last {} s (99 % within {} mm)",
                sci(r.max_parcel_speed, 2),
                sci(r.median_parcel_speed, 2),
                fixed(r.bed_height_change * 1e3, 2),
                fixed(r.max_parcel_displacement * 1e3, 1),
                fixed(r.p99_parcel_displacement * 1e3, 1),
                fixed(r.max_window_displacement * 1e3, 1),
                scenarios::STILL_WINDOW,
                fixed(r.p99_window_displacement * 1e3, 1)
            ));
        }
        let grid = format!(
            "{} / {}",
            sci(r.grid_mass_error, 1),
            sci(r.grid_mass_error_scattered, 1)
        );
        md.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            r.scenario,
            r.model,
            outcome.replace('|', "\\|"),
            fixed(r.peak_solids_fraction, 4),
            r.overpacked_outputs,
            grid,
            sci(r.parcel_mass_error, 1),
            sci(r.dt_min, 2),
            sci(r.dt_median, 2),
            r.steps,
            fixed(r.simulated_time, 3),
            fixed(r.wall_time, 1),
            notes.join("; ")
        ));
    }
    md.push_str("\n## Scenarios (each also gets `--set model.stress=<model>`, `output.end_time`, `output.interval`)\n\n");
    md.push_str("| scenario | case | overrides |\n|---|---|---|\n");
    for s in scenarios::all() {
        if results.iter().any(|r| r.scenario == s.name) {
            let sets: Vec<String> = s
                .base
                .reduction()
                .iter()
                .chain(s.overrides)
                .map(|o| format!("`{o}`"))
                .collect();
            md.push_str(&format!(
                "| {} | `{}` | {} |\n",
                s.name,
                s.base.file(),
                sets.join(" ")
            ));
        }
    }
    md
}

/// Write `stability.csv` and `stability.md` into `dir` (created), atomically.
pub fn write(dir: &Path, results: &[RunResult], heading: &str) -> Result<()> {
    std::fs::create_dir_all(dir)
        .map_err(|e| crate::Error::Output(format!("cannot create '{}': {e}", dir.display())))?;
    write_csv(
        &dir.join("stability.csv"),
        &CSV_COLUMNS,
        results.iter().map(csv_row),
    )?;
    write_atomic(
        &dir.join("stability.md"),
        markdown(results, heading).as_bytes(),
    )
}
