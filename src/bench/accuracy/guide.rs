//! What `fluidbed check` says about a case's settings against the committed accuracy sweep
//! (`docs/bench/accuracy.json`, made by `fluidbed bench accuracy`): for each swept numerical
//! setting, whether the case's value is at least as fine as the least-resolved swept level
//! that stayed within 10 % and 3 % of the reference.

use crate::io::case::Case;
use serde_json::Value;

/// The committed sweep, compiled in so an installed binary carries it.
pub const COMMITTED_SWEEP: &str = include_str!("../../../docs/bench/accuracy.json");

/// A swept setting, how to read it from a sweep row and from a case, and which way is finer.
struct Setting {
    varied: &'static str,
    label: &'static str,
    unit: &'static str,
    of_row: fn(&Value) -> Option<f64>,
    of_case: fn(&Case) -> f64,
    /// Larger values are finer (parcels per cell); else smaller are (cell size, Δt, tolerance).
    larger_is_finer: bool,
}

fn parcels_per_bed_cell(c: &Case) -> f64 {
    let dy = c.domain.height / c.domain.ny as f64;
    c.bed.parcels as f64 / (c.domain.nx as f64 * c.bed.height / dy)
}

const SETTINGS: [Setting; 4] = [
    Setting {
        varied: "grid",
        label: "cell size",
        unit: " m",
        of_row: |r| r["cell_size"].as_f64(),
        of_case: |c| c.domain.width / c.domain.nx as f64,
        larger_is_finer: false,
    },
    Setting {
        varied: "parcels per cell",
        label: "parcels per bed cell",
        unit: "",
        of_row: |r| r["parcels_per_bed_cell"].as_f64(),
        of_case: parcels_per_bed_cell,
        larger_is_finer: true,
    },
    Setting {
        varied: "time step",
        label: "dt_max",
        unit: " s",
        of_row: |r| r["dt_max"].as_f64(),
        of_case: |c| c.numerics.dt_max,
        larger_is_finer: false,
    },
    Setting {
        varied: "cg tolerance",
        label: "cg_tolerance",
        unit: "",
        of_row: |r| r["settings"]["cg_tolerance"].as_f64(),
        of_case: |c| c.numerics.cg_tolerance,
        larger_is_finer: false,
    },
];

/// Three significant digits.
fn sig3(x: f64) -> String {
    if x != 0.0 && (x.abs() < 1e-2 || x.abs() >= 1e4) {
        format!("{x:.2e}")
    } else if x == 0.0 {
        "0".into()
    } else {
        let decimals = (2 - x.abs().log10().floor() as i32).max(0) as usize;
        format!("{x:.decimals$}")
    }
}

/// The sweep's bed closest to `case`: the same case name, else the jet bed for a case with a
/// jet and the bubbling bed otherwise.
fn bed_for<'a>(sweep: &'a [Value], case: &Case) -> Option<&'a Value> {
    sweep
        .iter()
        .find(|b| b["case"].as_str() == Some(case.name.as_str()))
        .or_else(|| {
            let want = if case.gas.jet_velocity > 0.0 {
                "jet"
            } else {
                "bubbling"
            };
            sweep.iter().find(|b| b["bed"].as_str() == Some(want))
        })
}

/// The lines `fluidbed check` prints: one per swept setting. `sweep_json` is the text of an
/// accuracy.json; an unreadable one gives one line saying so.
pub fn placement(case: &Case, sweep_json: &str) -> Vec<String> {
    let Ok(Value::Array(beds)) = serde_json::from_str::<Value>(sweep_json) else {
        return vec!["accuracy: the committed sweep is unreadable".into()];
    };
    let Some(bed) = bed_for(&beds, case) else {
        return vec!["accuracy: the committed sweep has no bed".into()];
    };
    let rows = bed["rows"].as_array().cloned().unwrap_or_default();
    let floor = bed["floor"]["combined"].as_f64().unwrap_or(f64::NAN);
    let same = bed["case"].as_str() == Some(case.name.as_str());
    let mut lines = vec![format!(
        "accuracy against the committed sweep (docs/bench/accuracy.md, the {} bed at {} × the shipped resolution{}, noise floor {:.1} %):",
        bed["bed"].as_str().unwrap_or("?"),
        bed["scale"].as_f64().unwrap_or(f64::NAN),
        if same { "" } else { ", the nearest swept bed" },
        100.0 * floor
    )];
    for s in &SETTINGS {
        // The levels of this setting: its own runs and the baseline.
        let levels: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| r["varied"] == s.varied || r["varied"] == "baseline")
            .filter_map(|r| Some(((s.of_row)(r)?, r["errors"]["combined"].as_f64()?)))
            .collect();
        if levels.is_empty() {
            continue;
        }
        let value = (s.of_case)(case);
        let finer = |a: f64, b: f64| if s.larger_is_finer { a >= b } else { a <= b };
        let mut verdict = Vec::new();
        for target in [0.03, 0.10] {
            // The least-resolved level within the target (a finer setting is taken to be at
            // least as accurate).
            let coarsest = levels
                .iter()
                .filter(|(_, e)| *e <= target)
                .map(|&(v, _)| v)
                .reduce(|a, b| if finer(a, b) { b } else { a });
            match coarsest {
                Some(level) if finer(value, level) => {
                    verdict.push(format!(
                        "within the {:.0} % settings ({} {}{})",
                        100.0 * target,
                        if s.larger_is_finer { "≥" } else { "≤" },
                        sig3(level),
                        s.unit
                    ));
                    break;
                }
                Some(level) => verdict.push(format!(
                    "outside the {:.0} % settings ({} {}{})",
                    100.0 * target,
                    if s.larger_is_finer { "≥" } else { "≤" },
                    sig3(level),
                    s.unit
                )),
                None => verdict.push(format!("no swept level within {:.0} %", 100.0 * target)),
            }
        }
        let (lo, hi) = levels
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &(v, _)| {
                (l.min(v), h.max(v))
            });
        let swept = format!("{}–{}{}", sig3(lo), sig3(hi), s.unit);
        let range = if value < lo || value > hi {
            if finer(value, lo) && finer(value, hi) {
                format!("; finer than every swept level ({swept})")
            } else {
                format!("; coarser than every swept level ({swept}): not covered by the sweep")
            }
        } else {
            String::new()
        };
        lines.push(format!(
            "  {} {}{}: {}{range}",
            s.label,
            sig3(value),
            s.unit,
            verdict.join(", ")
        ));
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::io::case::load_case;
    use std::path::PathBuf;

    fn case(set: &[&str]) -> Case {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("cases/hernandez_bubbling.toml");
        load_case(
            &path,
            &set.iter().map(|s| s.to_string()).collect::<Vec<_>>(),
        )
        .unwrap()
    }

    /// A sweep of the bubbling bed: parcels per bed cell 20 (12 % error), 40 (5 %, the
    /// baseline) and 80 (2 %).
    fn sweep() -> String {
        let row = |varied: &str, ppc: f64, err: f64| {
            format!(
                r#"{{"varied":"{varied}","cell_size":0.02,"parcels_per_bed_cell":{ppc},"dt_max":2e-4,"settings":{{"cg_tolerance":1e-6}},"errors":{{"combined":{err}}}}}"#
            )
        };
        format!(
            r#"[{{"bed":"bubbling","case":"hernandez_bubbling","scale":0.25,"floor":{{"combined":0.01}},"rows":[{},{},{}]}}]"#,
            row("parcels per cell", 20.0, 0.12),
            row("baseline", 40.0, 0.05),
            row("parcels per cell", 80.0, 0.02)
        )
    }

    fn line<'a>(lines: &'a [String], label: &str) -> &'a str {
        lines
            .iter()
            .find(|l| l.trim_start().starts_with(label))
            .unwrap()
    }

    #[test]
    fn parcels_per_cell_placed_against_the_levels() {
        // 250 000 parcels on 90 × 60 bed cells: 46.3 per cell, between the 5 % and 2 % levels.
        let lines = placement(&case(&[]), &sweep());
        let l = line(&lines, "parcels per bed cell");
        assert!(l.contains("outside the 3 % settings (≥ 80.0)"), "{l}");
        assert!(l.contains("within the 10 % settings (≥ 40.0)"), "{l}");
        let rich = placement(&case(&["bed.parcels=500000"]), &sweep());
        assert!(line(&rich, "parcels per bed cell").contains("within the 3 % settings"));
        let poor = placement(&case(&["bed.parcels=50000"]), &sweep());
        let l = line(&poor, "parcels per bed cell");
        assert!(
            l.contains("outside the 10 % settings") && l.contains("coarser than every swept"),
            "{l}"
        );
        assert!(lines[0].contains("noise floor 1.0 %"), "{}", lines[0]);
    }

    #[test]
    fn the_committed_sweep_covers_both_shipped_beds() {
        let beds: Vec<Value> = serde_json::from_str(COMMITTED_SWEEP).unwrap();
        for name in ["hernandez_bubbling", "kuipers_single_bubble"] {
            assert!(
                beds.iter().any(|b| b["case"] == name),
                "no {name} in the sweep"
            );
        }
        let lines = placement(&case(&[]), COMMITTED_SWEEP);
        assert_eq!(lines.len(), 1 + SETTINGS.len(), "{lines:?}");
    }
}
