//! Whole-run parity (issue 3): 200 steps of the reduced bubbling bed (30 × 42 cells, 20 000
//! parcels, ktgf-stress) from the same seeded state on the CPU and the GPU backends.
//!
//! The backends are the same algorithm with different float rounding: the scatter is bit-exact,
//! gas/correct/gather were bit-exact in tests/parity/ on lavapipe, the stress closures
//! differ by a few ulp (WGSL pow/sqrt), and the CG's f32 dot products differ from the CPU's f64
//! ones, so each step's pressure agrees only to about the CG tolerance (1e-6 of ‖b‖). Over 200
//! steps (0.04 s, inside the 0.2 s inflow ramp) these differences do not have time to grow
//! through the bed's instabilities: parcels move a small fraction of a cell, so εp — a sum of
//! fixed-point weights — can differ only where a parcel's position differs, by round-off times
//! the velocity. Bounds:
//! - εp: max |Δεp| over cells ≤ 1e-4 (a 20-parcel cell changes by 0.03 per parcel crossing, so
//!   this also says no parcel took a different path across a cell boundary's CIC weights by more
//!   than a few thousandths of a cell);
//! - pressure drop across the bed within 0.1 % (the CG tolerance is 1e-6 relative; 0.1 % leaves
//!   room for the εp-driven drift of the right-hand side over 200 steps);
//! - the same number of parcels in the domain, and the same time reached (Δt is set from the
//!   reductions, which agree to a few ulp, so Δt may differ in the last bits only).
//!
//! Skips (with a printed line) when no adapter exists, unless FLUIDBED_REQUIRE_GPU=1.

use fluidbed::analysis::probes;
use fluidbed::backend::Backend;
use fluidbed::cpu::CpuBackend;
use fluidbed::gpu::{require_gpu_or_skip, GpuBackend};
use fluidbed::init::seed_parcels;
use fluidbed::io::case::Case;
use fluidbed::params::Params;
use fluidbed::solver::{case_grid, Solver};
use fluidbed::state::{Fields, Parcels};
use std::path::Path;

mod common;

fn run<B: Backend>(case: &Case, backend: B, steps: usize) -> (f64, Parcels, Fields) {
    let mut s = Solver::new(case, backend, &seed_parcels(case)).unwrap();
    for _ in 0..steps {
        let r = s.step().unwrap();
        assert!(
            r.cg.converged,
            "CG did not converge at step {}: {:?}",
            s.steps, r.cg
        );
        assert_eq!(r.stats.non_finite, 0);
        // A statistics sample every 20 steps, at a fixed threshold (the mean-of-extremes one
        // may differ in its last bits between the backends).
        if s.steps.is_multiple_of(20) {
            s.backend.sample_statistics(0.3).unwrap();
        }
    }
    let (p, f) = common::download(&mut s.backend);
    (s.time, p, f)
}

/// The same 200 steps on both backends: (CPU fields, GPU fields), after checking that both
/// reached the same time with the same parcels; None (printed) without an adapter.
fn both_backends(case: &Case, name: &str) -> Option<(Fields, Fields)> {
    let params = Params::from_case(case, &case_grid(case));
    let ctx = require_gpu_or_skip(name)?;
    let gpu = GpuBackend::new(ctx, &params).expect("GPU backend builds");
    let (tg, pg, fg) = run(case, gpu, 200);
    let (tc, pc, fc) = run(case, CpuBackend::new(params), 200);
    println!("time: cpu {tc} s, gpu {tg} s");
    assert!(
        (tg - tc).abs() <= 1e-6 * tc,
        "time reached: cpu {tc}, gpu {tg}"
    );
    assert_eq!(pc.alive_count(), pg.alive_count());
    Some((fc, fg))
}

/// max |a − b| over two fields.
fn max_difference(a: &[f32], b: &[f32]) -> f32 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0f32, f32::max)
}

#[test]
fn two_hundred_steps_agree_on_both_backends() {
    // The explicit packing treatment (the shipped case's implicit one is the next test).
    // Upwind by name: the shipped bed selects van Leer, which has its own test below. The
    // explicit scheme's own dt_max (the schema default): at the shipped 4e-4 s its stress bounds
    // set Δt from reductions that differ between the backends beyond their last bits.
    let case = common::reduced_bubbling_bed_with_limiter(&[
        "numerics.packing=explicit",
        "numerics.dt_max=2e-4",
        "numerics.convection=upwind",
    ]);
    let params = Params::from_case(&case, &case_grid(&case));
    let Some((fc, fg)) = both_backends(&case, "two_hundred_steps_agree_on_both_backends") else {
        return;
    };
    let g = case_grid(&case);
    let worst = max_difference(&fc.solids_fraction, &fg.solids_fraction);
    // How far the bed evolved: parcels are reordered by the sort, so compare fields, not
    // parcels: the largest change of εp since the start must dwarf the backend difference.
    let (_, _, f0) = run(&case, CpuBackend::new(params), 0);
    let evolved = max_difference(&fc.solids_fraction, &f0.solids_fraction);
    let (dpc, dpg) = (
        probes::pressure_drop(&g, &fc),
        probes::pressure_drop(&g, &fg),
    );
    println!(
        "max |Δεp| = {worst:.3e}; pressure drop cpu {dpc:.3} Pa, gpu {dpg:.3} Pa; largest change of εp over the run {evolved:.3e}"
    );
    assert!(
        evolved > 100.0 * worst && evolved > 1e-2,
        "the bed barely evolved (max εp change {evolved}) against a backend difference of {worst}"
    );
    assert!(worst <= 1e-4, "solids fraction differs by {worst:e}");
    assert!(
        (dpc - dpg).abs() <= 1e-3 * dpc.abs(),
        "pressure drop cpu {dpc} vs gpu {dpg}"
    );
    // The statistics of the same run: 10 samples. Each sample's εp agrees to the run's 1e-4, so
    // the sums to 10 × 1e-4; the indicator can only flip in a cell whose εp was within that of
    // the threshold in some sample, so at most a few cells' counts differ.
    let worst_sum = max_difference(&fc.solids_fraction_sum, &fg.solids_fraction_sum);
    let flipped = fc
        .bubble_count
        .iter()
        .zip(&fg.bubble_count)
        .filter(|(a, b)| a != b)
        .count();
    println!("statistics: max |Δ Σεp| = {worst_sum:.3e} over 10 samples, {flipped} cells with another bubble count");
    assert!(
        fc.solids_fraction_sum.iter().any(|&v| v > 5.0),
        "no samples were summed"
    );
    assert!(worst_sum <= 10.0 * 1e-4, "Σεp differs by {worst_sum}");
    assert!(
        flipped <= g.n_cells() / 100,
        "{flipped} cells differ in their bubble count"
    );
}

/// The same 200 steps with the implicit packing correction (`numerics.packing = "implicit"`):
/// its solve and parcel move run every step on both backends. The packing tolerance is
/// tightened to 1e-7 so the stopping test is the solve's round-off floor (8 ε32 ‖D εp*‖, ~1e-5
/// in norm), not the shipped 1e-5 of ‖εp‖ ≈ 10 (up to 1e-4 in a cell by itself). One pass
/// agrees to 1e-6 in positions (tests/parity/); over 200 steps the floor's per-step
/// difference in εp* (≲1e-6 a cell) feeds the next step's correction, whose flux divides a
/// difference of εp* by h and multiplies it by D, so the fields drift further apart than
/// without it (measured: max |Δεp| up to 1.4e-4 on earlier code, 1.6e-5 at the shipped
/// `dt_max` of 7e-4 s, against 1.5e-5 explicit). εp is bounded at 5e-4 —
/// still a thousandth of a parcel's share of a cell — and the pressure drop as above.
#[test]
fn two_hundred_steps_agree_with_implicit_packing() {
    let case = common::reduced_bubbling_bed_with_limiter(&[
        "numerics.packing=implicit",
        "numerics.packing_tolerance=1e-7",
    ]);
    assert_eq!(
        Params::from_case(&case, &case_grid(&case)).packing_implicit,
        1
    );
    let Some((fc, fg)) = both_backends(&case, "two_hundred_steps_agree_with_implicit_packing")
    else {
        return;
    };
    let g = case_grid(&case);
    let worst = max_difference(&fc.solids_fraction, &fg.solids_fraction);
    let moved = fc
        .packing_fraction
        .iter()
        .zip(&fc.packing_rhs)
        .any(|(a, b)| a != b);
    let (dpc, dpg) = (
        probes::pressure_drop(&g, &fc),
        probes::pressure_drop(&g, &fg),
    );
    println!(
        "implicit packing: max |Δεp| = {worst:.3e}; pressure drop cpu {dpc:.3} Pa, gpu {dpg:.3} Pa"
    );
    assert!(moved, "the last step's packing solve changed nothing");
    assert!(worst <= 5e-4, "solids fraction differs by {worst:e}");
    assert!(
        (dpc - dpg).abs() <= 1e-3 * dpc.abs(),
        "pressure drop cpu {dpc} vs gpu {dpg}"
    );
}

/// The same 200 steps with the van Leer gas convection (`numerics.convection = "van-leer"`)
/// and explicit packing, so the bounds of the explicit test hold: one predictor pass agrees to
/// 1e-5 of max |u*| (bit for bit on lavapipe, tests/parity/), and the limiter's switches
/// (opposite-sign or flat neighbour pairs) leave the half-node value continuous, so a rounding
/// difference near one stays a rounding difference. The inflow ramps over 0.01 s (as in
/// tests/parity/): inside the shipped 0.2 s ramp the gas is still too slow at 0.04 s for
/// the scheme to matter (measured: van Leer − upwind max |Δv| 8.2e-4 m/s, the backends 8.6e-4),
/// and the run must differ from the upwind run by ten times what the backends differ by, or it
/// would not show the scheme ran (measured: 24× in v, 45× in u).
#[test]
fn two_hundred_steps_agree_with_van_leer_convection() {
    let ramp = "gas.inflow_ramp_time=0.01";
    let case = common::reduced_bubbling_bed_with_limiter(&[
        "numerics.packing=explicit",
        "numerics.dt_max=2e-4",
        "numerics.convection=van-leer",
        ramp,
    ]);
    let g = case_grid(&case);
    assert_eq!(
        Params::from_case(&case, &g).gas_convection,
        fluidbed::params::CONVECTION_VAN_LEER
    );
    let Some((fc, fg)) = both_backends(&case, "two_hundred_steps_agree_with_van_leer_convection")
    else {
        return;
    };
    let upwind = common::reduced_bubbling_bed_with_limiter(&[
        "numerics.packing=explicit",
        "numerics.dt_max=2e-4",
        "numerics.convection=upwind",
        ramp,
    ]);
    let (_, _, fu) = run(
        &upwind,
        CpuBackend::new(Params::from_case(&upwind, &g)),
        200,
    );
    let worst = max_difference(&fc.solids_fraction, &fg.solids_fraction);
    let (dpc, dpg) = (
        probes::pressure_drop(&g, &fc),
        probes::pressure_drop(&g, &fg),
    );
    println!("van Leer: max |Δεp| = {worst:.3e}; pressure drop cpu {dpc:.3} Pa, gpu {dpg:.3} Pa");
    for (what, c, gp, up) in [
        (
            "u",
            &fc.gas_velocity_x,
            &fg.gas_velocity_x,
            &fu.gas_velocity_x,
        ),
        (
            "v",
            &fc.gas_velocity_y,
            &fg.gas_velocity_y,
            &fu.gas_velocity_y,
        ),
    ] {
        let (backends, scheme) = (max_difference(c, gp), max_difference(c, up));
        println!("{what}: max |cpu − gpu| {backends:.3e} m/s, van Leer − upwind {scheme:.3e} m/s");
        assert!(
            scheme > 10.0 * backends,
            "{what}: van Leer and upwind differ by {scheme:e}, the backends by {backends:e}"
        );
    }
    assert!(worst <= 1e-4, "solids fraction differs by {worst:e}");
    assert!(
        (dpc - dpg).abs() <= 1e-3 * dpc.abs(),
        "pressure drop cpu {dpc} vs gpu {dpg}"
    );
}

/// `fluidbed run --backend gpu` end to end: outputs written, summary names the GPU backend,
/// parcels conserved.
#[test]
fn cli_run_on_the_gpu_backend_writes_its_outputs() {
    if require_gpu_or_skip("cli_run_on_the_gpu_backend_writes_its_outputs").is_none() {
        return;
    }
    let out = common::temp_out_dir("gpu-run");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_fluidbed"))
        .args([
            "run",
            &Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("tests/fixtures/base.toml")
                .display()
                .to_string(),
            "--backend",
            "gpu",
            "--quiet",
            "--out",
            &out.display().to_string(),
        ])
        .status()
        .expect("fluidbed runs");
    assert!(status.success());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(
        summary["backend"].as_str().unwrap().starts_with("gpu"),
        "{summary}"
    );
    assert_eq!(summary["status"], "ok");
    let probes = std::fs::read_to_string(out.join("probes.csv")).unwrap();
    assert!(probes.lines().count() >= 2, "{probes}");
    assert!(out.join("fields.vtk").exists());
    std::fs::remove_dir_all(&out).unwrap();
}

/// Steps that repeat the packing correction (`numerics.packing_repeats`) agree on both
/// backends. The seeded bed squeezed to 0.9 of its height (εp ≈ 0.64 throughout, past
/// εmax + PACKING_OVERSHOOT everywhere) cannot be relieved by one correction, whose flux
/// must carry the excess of the whole bed up through it: the steps after the first repeat. Both backends
/// run the same repeats (the count is set by the step reductions, which agree to a few ulp;
/// a count differing would mean one backend's second correction started from a wrong
/// state), and the fields agree within the implicit-packing bound above (5e-4 in εp) after
/// three steps of up to nine corrections each.
#[test]
fn steps_that_repeat_the_packing_correction_agree_on_both_backends() {
    let case = common::reduced_bubbling_bed_with_limiter(&["numerics.packing_tolerance=1e-7"]);
    let params = Params::from_case(&case, &case_grid(&case));
    let mut parcels = seed_parcels(&case);
    for p in parcels.pos.iter_mut() {
        p[1] *= 0.9;
    }
    fn steps<B: Backend>(case: &Case, backend: B, parcels: &Parcels) -> (Vec<u32>, Fields) {
        let mut s = Solver::new(case, backend, parcels).unwrap();
        let repeats = (0..3).map(|_| s.step().unwrap().packing_repeats).collect();
        (repeats, common::download(&mut s.backend).1)
    }
    let (rc, fc) = steps(&case, CpuBackend::new(params), &parcels);
    println!("cpu: repeats per step {rc:?}");
    // The first step corrects with the start-up's Δt = 0, so nothing: the next ones repeat.
    assert!(rc[1] > 0, "the squeezed bed did not repeat its correction");
    let Some(ctx) =
        require_gpu_or_skip("steps_that_repeat_the_packing_correction_agree_on_both_backends")
    else {
        return;
    };
    let gpu = GpuBackend::new(ctx, &params).expect("GPU backend builds");
    let (rg, fg) = steps(&case, gpu, &parcels);
    println!("gpu: repeats per step {rg:?}");
    assert_eq!(rc, rg, "repeats per step");
    let worst = max_difference(&fc.solids_fraction, &fg.solids_fraction);
    println!("max |Δεp| = {worst:.3e}");
    assert!(worst <= 5e-4, "solids fraction differs by {worst:e}");
}

/// The paper beds' own guard, the projection at εmax on the parcel operator. Its discrete
/// choices (D, the active set's joins, the number of passes) amplify rounding: stepped side by
/// side from one seeded bed the backends agreed bit for bit for ten steps, then the difference
/// grew by e every ~8 steps (docs/decisions/0022, Next), so 200 steps cannot be held to the
/// bounds above. Over 20 steps it measured 1.4e-6; the bound is the limiter's 200-step 1e-4.
#[test]
fn twenty_steps_with_the_paper_beds_guard_agree_on_both_backends() {
    let case = common::reduced_bubbling_bed(&[]);
    let params = Params::from_case(&case, &case_grid(&case));
    assert_eq!(params.packing_projection, 1, "the shipped bed's guard");
    assert_eq!(
        params.projection_operator,
        fluidbed::params::PROJECTION_OPERATOR_PARCELS
    );
    let Some(ctx) =
        require_gpu_or_skip("twenty_steps_with_the_paper_beds_guard_agree_on_both_backends")
    else {
        return;
    };
    let gpu = GpuBackend::new(ctx, &params).expect("GPU backend builds");
    let (tg, pg, fg) = run(&case, gpu, 20);
    let (tc, pc, fc) = run(&case, CpuBackend::new(params), 20);
    assert!((tg - tc).abs() <= 1e-6 * tc, "time: cpu {tc}, gpu {tg}");
    assert_eq!(pc.alive_count(), pg.alive_count());
    let worst = max_difference(&fc.solids_fraction, &fg.solids_fraction);
    let g = case_grid(&case);
    let (dpc, dpg) = (
        probes::pressure_drop(&g, &fc),
        probes::pressure_drop(&g, &fg),
    );
    println!("paper guard, 20 steps: max |Δεp| = {worst:.3e}; pressure drop cpu {dpc:.3} Pa, gpu {dpg:.3} Pa");
    assert!(worst <= 1e-4, "solids fraction differs by {worst:e}");
    assert!(
        (dpc - dpg).abs() <= 1e-3 * dpc.abs(),
        "pressure drop cpu {dpc} vs gpu {dpg}"
    );
}
