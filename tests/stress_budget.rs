//! The stress budget (issue 27): a short run of a small bubbling bed writes
//! `statistics/stress_budget.csv` and summary.json's `stress_budget`, with finite positive
//! magnitudes for the terms the model has and exactly zero for those it lacks; and the budget's
//! split of the solid stress adds up, face by face, to the a_int the solver applied, on the CPU
//! and (where an adapter exists) the GPU backend.

use fluidbed::analysis::stress_budget::*;
use fluidbed::backend::Backend;
use fluidbed::cpu::CpuBackend;
use fluidbed::gpu::{require_gpu_or_skip, GpuBackend};
use fluidbed::init::seed_parcels;
use fluidbed::params::Params;
use fluidbed::solver::{case_grid, Solver};
use std::path::Path;
use std::process::Command;

mod common;

/// The bubbling bed at 15 × 21 cells and 4 000 parcels: bubbles by 0.2 s, 0.3 s in ~10 s.
const SMALL: [&str; 6] = [
    "domain.nx=15",
    "domain.ny=21",
    "bed.parcels=4000",
    "output.end_time=0.3",
    "statistics.start=0.1",
    "statistics.interval=0.05",
];

fn run(out: &Path, model: &str, extra: &[&str]) -> (Vec<BudgetRow>, serde_json::Value) {
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/hernandez_bubbling.toml");
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_fluidbed"));
    cmd.args(["run", case.to_str().unwrap(), "--backend", "cpu", "--quiet"])
        .args(["--force", "--out", out.to_str().unwrap()]);
    for s in SMALL.iter().chain(extra) {
        cmd.args(["--set", s]);
    }
    cmd.args(["--set", &format!("model.stress={model}")]);
    let o = cmd.output().expect("fluidbed runs");
    assert!(
        o.status.success(),
        "{model}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let rows = read_stress_budget(&out.join("statistics/stress_budget.csv")).unwrap();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    (rows, summary)
}

/// Runs `model` and checks that exactly the terms in `has` are positive, the rest zero.
fn check(model: &str, extra: &[&str], has: &[&str]) {
    check_with(model, extra, has, &[]);
}

/// As [`check`], with terms `may` that may act or not (finite and non-negative either way).
fn check_with(model: &str, extra: &[&str], has: &[&str], may: &[&str]) {
    let out = common::temp_out_dir(&format!("budget-{model}-{}", extra.len()));
    let (rows, summary) = run(&out, model, extra);
    let names: Vec<&str> = rows.iter().map(|r| r.0.as_str()).collect();
    assert_eq!(
        names,
        [TERMS.as_slice(), &["gravity"]].concat(),
        "{model}: the rows"
    );
    for (name, mean, p90, net) in &rows {
        assert!(
            mean.is_finite() && p90.is_finite() && net.is_finite(),
            "{model}: {name} {mean} {p90} {net}"
        );
        if name == "gravity" {
            assert_eq!((*mean, *p90, *net), (9.81, 9.81, 9.81));
        } else if may.contains(&name.as_str()) {
            assert!(
                *mean >= 0.0 && *net <= *mean * (1.0 + 1e-6),
                "{model}: {name}"
            );
        } else if has.contains(&name.as_str()) {
            assert!(
                *mean > 0.0 && *p90 > 0.0,
                "{model}: {name} should act: {mean}"
            );
            // A cell's net part is at most its face RMS (|mean of two| ≤ their RMS).
            assert!(
                *net > 0.0 && *net <= *mean * (1.0 + 1e-6),
                "{model}: {name} net {net}"
            );
        } else {
            // Zero, not small: a term the model lacks is never evaluated.
            assert_eq!(
                (*mean, *p90, *net),
                (0.0, 0.0, 0.0),
                "{model}: {name} should be absent"
            );
        }
    }
    let s = &summary["statistics"]["stress_budget"];
    // 0.1, 0.15, …, 0.3 s: the samples the statistics took, each with a bed.
    assert_eq!(s["samples"], summary["statistics"]["samples"], "{s}");
    assert_eq!(s["samples"].as_u64(), Some(5), "{s}");
    assert!(s["bed_cells_per_sample"].as_f64().unwrap() > 50.0, "{s}");
    let pp = s["terms"]["solid_pressure"]["mean"].as_f64().unwrap();
    assert_eq!(pp, rows[SOLID_PRESSURE].1, "summary and CSV agree");
    // The gas carries the bed: its gradient over the emulsion is of the order of εp g
    // (≈ 5 m/s² at εp ≈ 0.55); a factor 3 either way only guards a unit or a sign slip.
    let gas = rows[GAS_PRESSURE].1;
    assert!(
        (1.7..17.0).contains(&gas),
        "{model}: gas pressure term {gas}"
    );
    let _ = std::fs::remove_dir_all(&out);
}

/// The shipped guard at εmax: no correction and no limiter; the faces' w/Δt acts only in
/// steps with a cell past εmax, so it is allowed, not required, in this small bed's samples.
#[test]
fn ktgf_pressure_has_no_viscous_term() {
    check_with(
        "ktgf-pressure",
        &[],
        &["solid_pressure", "gas_pressure"],
        &["packing_projection"],
    );
}

#[test]
fn ktgf_stress_has_every_term_but_the_explicit_limiter() {
    check_with(
        "ktgf-stress",
        &[],
        &["solid_pressure", "viscous", "gas_pressure"],
        &["packing_projection"],
    );
}

/// With the guard at εmax as a projection the correction beside it fixes positions only; the
/// projection's own w/Δt is zero in a sampled step with nothing past εmax (this small bed's),
/// so its value is pinned by the unit test `known_gradients_give_known_means`, and here it is
/// only allowed.
#[test]
fn the_projection_keeps_the_correction_on_positions() {
    check_with(
        "ktgf-stress",
        &[
            "model.limiter_threshold=1",
            "numerics.packing_projection=true",
            "numerics.packing_projection_operator=faces",
        ],
        &[
            "solid_pressure",
            "viscous",
            "packing_correction",
            "gas_pressure",
        ],
        &["packing_projection"],
    );
}

#[test]
fn mppic_with_implicit_packing_is_all_packing_correction() {
    // Its τ is the implicit correction's stress: no explicit stress field at all.
    check("mppic", &[], &["packing_correction", "gas_pressure"]);
}

#[test]
fn explicit_packing_shows_the_limiter_and_no_correction() {
    check(
        "ktgf-pressure",
        &[
            common::LIMITER.as_slice(),
            &["numerics.packing=explicit", "numerics.dt_max=2e-4"],
        ]
        .concat(),
        &["solid_pressure", "limiter", "gas_pressure"],
    );
}

/// The small bed as `ktgf-stress`, with explicit packing if asked.
fn parity_case(explicit: bool) -> fluidbed::io::case::Case {
    // With the limiter, so that its term is in the sum.
    let mut set: Vec<&str> = [SMALL.as_slice(), common::LIMITER.as_slice()].concat();
    set.push("model.stress=ktgf-stress");
    if explicit {
        set.extend(["numerics.packing=explicit", "numerics.dt_max=2e-4"]);
    }
    common::shipped_case("hernandez_bubbling.toml", &set)
}

/// Steps `case` on `backend` to 0.15 s, then checks that solid pressure, limiter and viscous
/// term sum to the downloaded a_int at every face.
fn parts_sum_to_a_int<B: Backend>(case: &fluidbed::io::case::Case, backend: B, what: &str) {
    let explicit = case.numerics.packing == fluidbed::io::case::Packing::Explicit;
    let mut s = Solver::new(case, backend, &seed_parcels(case)).unwrap();
    while s.time < 0.15 {
        s.step().unwrap();
    }
    let (_, f) = common::download(&mut s.backend);
    let faces = budget_faces(&s.params, &f, None, None);
    let solid = |t: &[f32; N_TERMS]| t[SOLID_PRESSURE] + t[LIMITER] + t[VISCOUS];
    let (mut worst, mut scale, mut limiter) = (0.0f32, 0.0f32, 0.0f32);
    for (t, a) in faces
        .x
        .iter()
        .zip(&f.stress_accel_x)
        .chain(faces.y.iter().zip(&f.stress_accel_y))
    {
        worst = worst.max((solid(t) - a).abs());
        scale = scale.max(a.abs());
        limiter = limiter.max(t[LIMITER].abs());
    }
    // The split subtracts the limiter the stress pass added to p_p and adds it back: f32
    // rounding of stresses up to ~1e3 Pa, 1e-5 of the largest a_int. The viscous part is the
    // pass's own arithmetic (bit-equal on the CPU); on the GPU the fields are the GPU's, and
    // WGSL's sqrt/pow of the closures enter only through those fields, so the same bound holds.
    // Nonzero: the implicit KTGF bed at 0.15 s carries little stress (max |a_int| ≈ 0.16 m/s²).
    assert!(scale > 1e-3, "{what}: a_int {scale}");
    assert!(
        worst <= 1e-5 * scale,
        "{what}: parts differ from a_int by {worst} of {scale}"
    );
    assert_eq!(explicit, limiter > 0.0, "{what}: limiter {limiter}");
}

#[test]
fn the_parts_sum_to_the_applied_stress_on_the_cpu() {
    for explicit in [false, true] {
        let case = parity_case(explicit);
        let p = Params::from_case(&case, &case_grid(&case));
        parts_sum_to_a_int(
            &case,
            CpuBackend::new(p),
            &format!("cpu, explicit {explicit}"),
        );
    }
}

#[test]
fn the_parts_sum_to_the_applied_stress_on_the_gpu() {
    let Some(ctx) = require_gpu_or_skip("stress_budget") else {
        return;
    };
    let case = parity_case(true);
    let p = Params::from_case(&case, &case_grid(&case));
    let gpu = GpuBackend::new(ctx, &p).expect("GPU backend builds");
    parts_sum_to_a_int(&case, gpu, "gpu, explicit");
}
