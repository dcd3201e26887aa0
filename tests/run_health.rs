//! Physical bands as run health (issue 30, `src/run/health.rs`): a run whose bed pressure drop
//! leaves the band its bed weight sets, or whose bed leaves the column faster than its inflow
//! can carry it, says so in its status and on stderr (quantity, time, value) and runs on; a bed
//! blown out on purpose (inflow above the terminal velocity) says it is elutriating; the
//! shipped reduced bubbling bed stays "ok". The reduced bubbling bed of the issue (30 × 42
//! cells, 20 000 parcels, CPU), a few tenths of a second each.

use std::path::Path;
use std::process::{Command, Output};

mod common;

fn reduced_run(out: &Path, end: &str, extra: &[&str]) -> (Output, serde_json::Value) {
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/hernandez_bubbling.toml");
    let mut c = Command::new(env!("CARGO_BIN_EXE_fluidbed"));
    c.arg("run")
        .arg(&case)
        .args(["--backend", "cpu", "--quiet", "--force"]);
    for s in [
        "domain.nx=30",
        "domain.ny=42",
        "bed.parcels=20000",
        "output.snapshots=false",
    ]
    .iter()
    .chain(extra)
    {
        c.args(["--set", s]);
    }
    let o = c
        .args(["--end-time", end, "--out"])
        .arg(out)
        .output()
        .unwrap();
    let summary =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    (o, summary)
}

/// The run's probe rows (after the run-id line).
fn rows(out: &Path) -> Vec<fluidbed::io::output::ProbeRow> {
    fluidbed::io::output::parse_probes_csv(
        &std::fs::read_to_string(out.join("probes.csv")).unwrap(),
    )
    .unwrap()
}

/// e = 0.999 with ktgf-stress: the algebraic Θ runs to its cap and the bed is blown out of
/// the column (31 % of its mass by 0.1 s, Δp −908 Pa, against an inflow of an eighth of the
/// terminal velocity). Until the physics keeps Θ physical as dissipation vanishes, the status
/// must say so; once it does, the run must be physical: Δp inside its band at every output
/// after the start-up and no mass lost.
#[test]
fn a_bed_blown_out_by_a_vanishing_dissipation_is_not_ok() {
    let out = common::temp_out_dir("health-e999");
    let (o, s) = reduced_run(
        &out,
        "0.3",
        &["particles.restitution=0.999", "model.stress=ktgf-stress"],
    );
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "the run goes on: {err}");
    let h = &s["health"];
    if s["status"] == "ok" {
        // Physical: every output after the start-up inside the band, nothing out.
        let (lo, hi) = (
            h["pressure_drop_band"][0].as_f64().unwrap(),
            h["pressure_drop_band"][1].as_f64().unwrap(),
        );
        let start_up = h["start_up"].as_f64().unwrap();
        for r in rows(&out).iter().filter(|r| r.time > start_up) {
            assert!(
                (lo..=hi).contains(&r.pressure_drop),
                "Δp {} at {} s outside [{lo}, {hi}]",
                r.pressure_drop,
                r.time
            );
            assert_eq!(r.elutriated_mass, 0.0, "mass out at {} s", r.time);
        }
        return;
    }
    assert_eq!(s["status"], "unphysical", "{s}");
    // Named on stderr (quiet or not): the quantity, the time, the value.
    let named = err.lines().any(|l| {
        l.starts_with("warning: unphysical: ")
            && l.contains(" at t = ")
            && (l.contains("left the column") || l.contains("pressure drop"))
    });
    assert!(named, "{err}");
    assert!(
        h["elutriation_exceeded"]["share"].as_f64().unwrap() > 0.01
            || h["pressure_drop_outside_outputs"].as_u64().unwrap() > 0,
        "{h}"
    );
    // It agrees with what the run recorded: more than the 1 % allowance out of the column.
    let last = *rows(&out).last().unwrap();
    let share = last.elutriated_mass / (last.mass + last.elutriated_mass);
    assert!((share - h["elutriated_share"].as_f64().unwrap()).abs() < 1e-9);
    std::fs::remove_dir_all(&out).ok();
}

/// The stress suite's inflow-8 bed: 8 m/s against a terminal velocity of 5.0 m/s carries the
/// bed out on purpose, which is "elutriating", not "unphysical" (its Δp, 4.5 W while the bed
/// is accelerated, is below the packed bed's Ergun drop at 8 m/s).
#[test]
fn a_bed_blown_out_on_purpose_is_elutriating() {
    let out = common::temp_out_dir("health-inflow-8");
    let (o, s) = reduced_run(&out, "0.4", &["gas.inlet_velocity=8"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert_eq!(s["status"], "elutriating", "{}", s["health"]);
    assert!(
        err.lines().any(|l| l.starts_with("warning: elutriating: ")),
        "{err}"
    );
    assert!(!err.contains("unphysical"), "{err}");
    std::fs::remove_dir_all(&out).ok();
}

/// The shipped bed as reduced: inside both bands, "ok" (the bands do not misfire on a bed that
/// bubbles as it should).
#[test]
fn the_reduced_bubbling_bed_is_healthy() {
    let out = common::temp_out_dir("health-reduced");
    let (o, s) = reduced_run(&out, "0.5", &[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert_eq!(s["health"]["status"], "ok", "{}", s["health"]);
    assert_eq!(s["health"]["pressure_drop_outside_outputs"], 0);
    assert!(!err.contains("unphysical"), "{err}");
    std::fs::remove_dir_all(&out).ok();
}
