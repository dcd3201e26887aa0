//! The fast part of the stress suite (issue 12, `fluidbed bench stability`): a few scenarios,
//! short end times, each held to what the issue asks of every case — it completes (no NaN, no
//! cell past εmax + 0.1, no error midway), no cell above εmax + 0.02 at any output, parcels +
//! elutriated within 1e-6 of the start mass and the grid's Σ εp V ρp within
//! [`GRID_MASS_TOLERANCE`] of the mass of the parcels it was scattered from. Where a case cannot
//! run it must be refused before its first step.
//!
//! The no-inflow bed is the longest of these tests: it runs until its model has settled plus
//! the still window (`scenarios::no_inflow_settled_end_time`: 2.4 s for the KTGF models, 5 s
//! for MP-PIC, which needs 3–4 s). The physics tests run on both backends (`cpu::…` and
//! `gpu::…`, [`on_both_backends`]); the GPU's skip with a printed line where no adapter exists,
//! unless FLUIDBED_REQUIRE_GPU=1.

use fluidbed::bench::stability::{self, run_scenario, Outcome, RunResult, Scenario};
use fluidbed::run::BackendChoice;
use std::path::Path;

/// Parcels + elutriated against the start (the bound). Every parcel carries the same
/// mass, so one parcel lost or counted twice in 20 000 is 5e-5: the bound detects any.
const PARCEL_MASS_TOLERANCE: f64 = 1e-6;

/// Σ εp V ρp over the grid against the parcels it was scattered from (the alive ones and those
/// the last step removed: the output's εp comes from the scatter at the start of that step, so
/// against the alive parcels alone a bed losing parcels through the outlet differs by the last
/// step's removals — up to 6.6e-4 for a bed filling the column, `docs/stability.md`). The scatter's
/// sums are integers (CIC weights of 2^15 per node, indices clamped at the walls), so mass
/// leaves the grid only through the f32 decode of each cell's εp (relative rounding
/// 2^-24 ≈ 6e-8 a cell: at most 2.5e-7 measured over every run of the suite that keeps its
/// parcels); 1e-5 is forty times that. A bed down to its last few parcels sees each one's own
/// rounding instead (four counts of ~1e5, up to half a count each: 1.9e-5; the suite's blown-out
/// beds reach 1.5e-5 at their last outputs). The 8 m/s bed below measured 5.3e-6 in the suite
/// up to its emptying at 0.41 s.
const GRID_MASS_TOLERANCE: f64 = 1e-5;

fn scenario(name: &str) -> Scenario {
    stability::scenarios::all()
        .into_iter()
        .find(|s| s.name == name)
        .unwrap_or_else(|| panic!("no scenario {name}"))
}

fn run(name: &str, model: &str, end_time: f64) -> RunResult {
    run_on(BackendChoice::Cpu, "", name, model, end_time, &[]).expect("the CPU runs")
}

/// Scenario `name` with `model` on `backend`, with further overrides after the scenario's own;
/// `None` when the GPU test `test` is skipped (no adapter, and FLUIDBED_REQUIRE_GPU unset).
fn run_on(
    backend: BackendChoice,
    test: &str,
    name: &str,
    model: &str,
    end_time: f64,
    extra: &[&str],
) -> Option<RunResult> {
    if backend == BackendChoice::Gpu {
        fluidbed::gpu::require_gpu_or_skip(test)?;
    }
    let cases =
        fluidbed::io::case::CaseSet::Dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("cases"));
    let extra: Vec<String> = extra.iter().map(|s| s.to_string()).collect();
    Some(run_scenario(
        &cases,
        &scenario(name),
        model,
        end_time,
        backend,
        &extra,
    ))
}

/// The physics of the suite, instantiated for one backend as `<backend>::<test>`: each calls
/// the generic function of the same name with the backend and its full test name (for the skip
/// line), so a new test runs on every backend.
macro_rules! stability_suite {
    ($backend:ident, $choice:ident, [$($test:ident),* $(,)?]) => {
        mod $backend {
            $(
                #[test]
                fn $test() {
                    super::$test(
                        super::BackendChoice::$choice,
                        concat!(stringify!($backend), "::", stringify!($test)),
                    );
                }
            )*
        }
    };
}

macro_rules! on_both_backends {
    ($($test:ident),* $(,)?) => {
        stability_suite!(cpu, Cpu, [$($test),*]);
        stability_suite!(gpu, Gpu, [$($test),*]);
    };
}

on_both_backends!(
    reduced_bubbling_bed_with_mppic_holds_its_packing_limit,
    reduced_bubbling_bed_with_kinetic_theory_holds_its_packing_limit,
    bed_without_inflow_settles_and_stays_still_with_ktgf_stress,
    bed_without_inflow_settles_and_stays_still_with_mppic,
    bed_blown_out_above_terminal_velocity_keeps_its_mass_accounted,
    strongest_jet_completes,
);

// The CPU only: its guard is ktgf-stress's, which the GPU runs above, and the GPU's stress pass
// for ktgf-pressure is held to the CPU's by tests/parity; a second 5 s GPU run of the parcel
// operator (about 200 s on lavapipe for its 2.4 s) would put CI past its 20 minutes.
stability_suite!(
    cpu_only,
    Cpu,
    [bed_without_inflow_settles_and_stays_still_with_ktgf_pressure]
);

/// What the issue requires of every case of the suite.
fn assert_stable(r: &RunResult) {
    let what = format!("{} with {} ({})", r.scenario, r.model, r.command());
    assert_eq!(r.outcome, Outcome::Completed, "{what}");
    assert!(
        (r.simulated_time - r.end_time).abs() < 1e-3 || r.emptied_at.is_some(),
        "{what}: stopped at {} s of {} s",
        r.simulated_time,
        r.end_time
    );
    assert!(
        r.peak_solids_fraction <= r.packing_limit + fluidbed::run::PACKING_TOLERANCE,
        "{what}: peak cell solids fraction {} at an output, above {} + {}",
        r.peak_solids_fraction,
        r.packing_limit,
        fluidbed::run::PACKING_TOLERANCE
    );
    assert_eq!(r.overpacked_outputs, 0, "{what}");
    assert!(
        r.parcel_mass_error <= PARCEL_MASS_TOLERANCE,
        "{what}: parcels + elutriated off the start mass by {:e}",
        r.parcel_mass_error
    );
    assert!(
        r.grid_mass_error_scattered <= GRID_MASS_TOLERANCE,
        "{what}: grid mass off the scattered parcels' mass by {:e}",
        r.grid_mass_error_scattered
    );
    assert!(
        r.steps > 0 && r.dt_min > 0.0 && r.dt_min <= r.dt_median,
        "{what}"
    );
}

#[test]
fn kinetic_theory_at_restitution_one_is_refused_before_start() {
    for model in ["ktgf-pressure", "ktgf-stress"] {
        let r = run("restitution-1.0", model, 0.05);
        match &r.outcome {
            Outcome::Refused(why) => assert!(
                why.contains("particles.restitution = 1") && !why.contains('\n'),
                "{model}: {why}"
            ),
            other => panic!("{model}: restitution 1.0 gave {other:?}, not a refusal"),
        }
        assert_eq!(r.steps, 0, "{model}: a refusal takes no step");
    }
    // MP-PIC has no granular temperature: e = 1 changes nothing it computes, so it runs.
    assert_stable(&run("restitution-1.0", "mppic", 0.05));
}

fn reduced_bubbling_bed_with_mppic_holds_its_packing_limit(b: BackendChoice, test: &str) {
    if let Some(r) = run_on(b, test, "restitution-0.9", "mppic", 0.3, &[]) {
        assert_stable(&r);
    }
}

fn reduced_bubbling_bed_with_kinetic_theory_holds_its_packing_limit(b: BackendChoice, test: &str) {
    if let Some(r) = run_on(b, test, "restitution-0.9", "ktgf-stress", 0.3, &[]) {
        assert_stable(&r);
    }
}

/// The no-inflow bed: it settles from the seeded uniform 0.58 (no model's equilibrium) and must
/// then be still over the last `STILL_WINDOW` seconds of a run that ends once the model has
/// settled (`scenarios::no_inflow_settled_end_time`: 2.4 s for the KTGF models, 5 s for MP-PIC).
fn assert_settles_and_stays_still(b: BackendChoice, test: &str, model: &str, extra: &[&str]) {
    let s = scenario("no-inflow");
    let end_time = stability::scenarios::no_inflow_settled_end_time(model);
    let Some(r) = run_on(b, test, s.name, model, end_time, extra) else {
        return;
    };
    assert_stable(&r);
    // Settling may compact the bed onto the limiter, no more: compacting the 0.3 m bed from
    // 0.58 to 0.6 lowers it by 0.3 (1 − 0.58/0.6) = 10 mm.
    assert!(
        r.bed_height_change.abs() < 0.01,
        "{model}: bed height changed by {} m",
        r.bed_height_change
    );
    // Still once settled: no parcel crosses a cell (0.7 m / 42) in the window, nor moves at the
    // end fast enough to cross one in the window's time.
    let cell = 0.7 / 42.0;
    let window = stability::scenarios::STILL_WINDOW;
    assert!(
        r.max_window_displacement < cell,
        "{model}: parcels moved up to {} m in the last {window} s (99 % within {} m), a cell is {cell} m",
        r.max_window_displacement,
        r.p99_window_displacement
    );
    let cell_per_window = cell / window;
    assert!(
        r.max_parcel_speed < cell_per_window,
        "{model}: parcels still move at {} m/s (median {} m/s), above {cell_per_window} m/s",
        r.max_parcel_speed,
        r.median_parcel_speed
    );
}

fn bed_without_inflow_settles_and_stays_still_with_ktgf_stress(b: BackendChoice, test: &str) {
    assert_settles_and_stays_still(b, test, "ktgf-stress", &[]);
}

fn bed_without_inflow_settles_and_stays_still_with_ktgf_pressure(b: BackendChoice, test: &str) {
    assert_settles_and_stays_still(b, test, "ktgf-pressure", &[]);
}

/// The guard at εmax only (no limiter below it): with the correction's velocity kept, the bed
/// never came to rest (parcels moved up to 0.230 m in the last 0.4 s, docs/decisions/0002);
/// the velocity projection carries its weight like a pressure.
#[test]
fn bed_without_inflow_settles_and_stays_still_with_the_packing_projection() {
    // CPU only: with the projection's solves and the correction's repeats in every step 5 s
    // took over 5 minutes on lavapipe on a 2-core machine; the GPU half is held to the CPU's by
    // tests/parity/packing_projection.rs.
    assert_settles_and_stays_still(
        BackendChoice::Cpu,
        "bed_without_inflow_settles_and_stays_still_with_the_packing_projection",
        "ktgf-stress",
        &[
            "model.limiter_threshold=1",
            "numerics.packing_projection=true",
            "numerics.packing_projection_operator=faces",
        ],
    );
}

fn bed_without_inflow_settles_and_stays_still_with_mppic(b: BackendChoice, test: &str) {
    assert_settles_and_stays_still(b, test, "mppic", &[]);
}

fn bed_blown_out_above_terminal_velocity_keeps_its_mass_accounted(b: BackendChoice, test: &str) {
    // 8 m/s on 700 µm (terminal velocity 5.0 m/s): every model diverged before 0.2 s until the
    // implicit correction was stiff past εmax (`closures::overpacked_stiffness`).
    let Some(r) = run_on(b, test, "inflow-8", "mppic", 0.4, &[]) else {
        return;
    };
    assert_stable(&r);
    if let Some(t) = r.emptied_at {
        assert!(
            (r.simulated_time - t).abs() < 1e-9,
            "emptied at {t} s, ran to {} s",
            r.simulated_time
        );
    }
}

/// A correction is one linearised solve: at the shipped `dt_max` (7e-4 s) the blown-out bed's
/// parcels, re-scattered after the move, still over-pack cells, and only repeating the
/// correction in those steps (`numerics.packing_repeats`) holds the bound.
#[test]
fn repeated_packing_correction_holds_the_bound_at_twice_the_step() {
    let cases =
        fluidbed::io::case::CaseSet::Dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("cases"));
    let at = |repeats: &str| {
        run_scenario(
            &cases,
            &scenario("inflow-8"),
            "mppic",
            0.4,
            BackendChoice::Cpu,
            &[
                "numerics.dt_max=7e-4".to_string(),
                format!("numerics.packing_repeats={repeats}"),
            ],
        )
    };
    let once = at("0");
    assert_eq!(once.outcome, Outcome::Completed);
    // Without repeats a step leaves a cell at 0.68 (docs/decisions/0009): past the output bound,
    // so this bed tells the repeats' work apart from a bed that never over-packs.
    assert!(
        once.peak_step_solids_fraction > once.packing_limit + fluidbed::run::PACKING_TOLERANCE,
        "one correction a step already holds the bed: {}",
        once.peak_step_solids_fraction
    );
    // The shipped count (32, with repeats that keep none of their velocity).
    let repeated = at("32");
    assert_stable(&repeated);
    // Every step, not only the outputs, within the bound (measured to emptying: 0.6050).
    assert!(
        repeated.peak_step_solids_fraction
            <= repeated.packing_limit + fluidbed::run::PACKING_TOLERANCE,
        "a step left a cell at {}",
        repeated.peak_step_solids_fraction
    );
}

fn strongest_jet_completes(b: BackendChoice, test: &str) {
    // 50 m/s: every model diverged at t = 0.15 s with explicit packing (cells past εmax + 0.1);
    // `mppic` peaked at 0.624 before the correction was stiff past εmax.
    if let Some(r) = run_on(b, test, "jet-50", "mppic", 0.2, &[]) {
        assert_stable(&r);
    }
}

/// The run loop ends a run whose every parcel has left through the outlet, with a last output
/// and a warning that says when, instead of stepping an empty column to its end time.
#[test]
fn run_ends_when_the_last_parcel_has_left() {
    use fluidbed::io::case::load_case;
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/single_parcel.toml");
    // One 500 µm particle near the top of a 12 m column, blown up at 8 m/s: twice its 3.8 m/s
    // terminal velocity, so it leaves within a second of the 2.5 s end time.
    let case = load_case(&path, &["gas.inlet_velocity=8".to_string()]).unwrap();
    let params = fluidbed::params::Params::from_case(&case, &fluidbed::solver::case_grid(&case));
    let backend = fluidbed::cpu::CpuBackend::new(params);
    let mut last_alive = u64::MAX;
    let rec = fluidbed::run::simulate(&case, backend, false, |_, row, _, _| {
        last_alive = row.parcels;
        Ok(())
    })
    .unwrap();
    assert_eq!(rec.failure, None);
    assert_eq!(last_alive, 0, "the last output still holds a parcel");
    let last = rec.probes.last().unwrap();
    assert!(
        last.time < case.output.end_time - 0.5 && (rec.simulated_time - last.time).abs() < 1e-12,
        "ran to {} s (last output at {} s) of {} s",
        rec.simulated_time,
        last.time,
        case.output.end_time
    );
    assert!(
        (last.elutriated_mass - case.bed_mass()).abs() <= 1e-12 * case.bed_mass(),
        "{last:?}"
    );
    assert!(
        rec.warnings
            .iter()
            .any(|w| w.starts_with("every parcel left through the outlet by t = ")),
        "{:?}",
        rec.warnings
    );
}

#[test]
fn the_suite_writes_its_csv_and_table() {
    let cases =
        fluidbed::io::case::CaseSet::Dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("cases"));
    let opts = stability::SuiteOptions {
        cases,
        backend: BackendChoice::Cpu,
        end_time: Some(0.01),
        jobs: 2,
        scenarios: vec!["restitution-1.0".into(), "cells-50-diameters".into()],
        models: vec!["mppic".into(), "ktgf-stress".into()],
        progress: false,
        extra: Vec::new(),
    };
    let results = stability::run_suite(&opts).unwrap();
    let names: Vec<(&str, &str)> = results
        .iter()
        .map(|r| (r.scenario.as_str(), r.model.as_str()))
        .collect();
    assert_eq!(
        names,
        [
            ("restitution-1.0", "mppic"),
            ("restitution-1.0", "ktgf-stress"),
            ("cells-50-diameters", "mppic"),
            ("cells-50-diameters", "ktgf-stress"),
        ]
    );
    let dir = std::env::temp_dir().join(format!("fluidbed-stability-{}", std::process::id()));
    stability::table::write(&dir, &results, "# test").unwrap();
    let csv = std::fs::read_to_string(dir.join("stability.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        stability::table::CSV_COLUMNS.join(",")
    );
    let rows: Vec<&str> = lines.collect();
    assert_eq!(rows.len(), 4, "{csv}");
    assert!(
        rows[1].starts_with("restitution-1.0,ktgf-stress,refused,"),
        "{}",
        rows[1]
    );
    assert!(
        rows[2].starts_with("cells-50-diameters,mppic,completed,"),
        "{}",
        rows[2]
    );
    let md = std::fs::read_to_string(dir.join("stability.md")).unwrap();
    assert!(md.contains("refused before start: "), "{md}");
    assert!(
        md.contains("| cells-50-diameters | `hernandez_bubbling.toml` | `domain.nx=30`"),
        "{md}"
    );
    std::fs::remove_dir_all(&dir).ok();
    // An unknown name is refused naming the valid ones.
    let bad = stability::SuiteOptions {
        scenarios: vec!["jet-99".into()],
        ..opts
    };
    let e = stability::run_suite(&bad).unwrap_err().to_string();
    assert!(
        e.starts_with("--scenario jet-99: unknown (valid: jet-10,"),
        "{e}"
    );
}

/// `fluidbed bench stability` from a folder outside the repository (issue 30: it stopped with
/// `--cases cases: no hernandez_bubbling.toml there`): the shipped cases travel with the
/// binary; `--cases DIR` still reads a folder, and one without the cases is refused by name.
#[test]
fn the_suite_runs_from_any_folder() {
    let dir = std::env::temp_dir().join(format!("fluidbed-stability-cwd-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let suite = |extra: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_fluidbed"))
            .current_dir(&dir)
            .args(["bench", "stability", "--scenario", "cells-50-diameters"])
            .args([
                "--model",
                "mppic",
                "--end-time",
                "0.01",
                "--quiet",
                "--out",
                "out",
            ])
            .args(extra)
            .output()
            .unwrap()
    };
    let o = suite(&[]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let csv = std::fs::read_to_string(dir.join("out/stability.csv")).unwrap();
    let rows: Vec<&str> = csv.lines().skip(1).collect();
    assert_eq!(rows.len(), 1, "{csv}");
    assert!(
        rows[0].starts_with("cells-50-diameters,mppic,completed,"),
        "{}",
        rows[0]
    );
    let o = suite(&["--cases", "nowhere"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        err.contains("--cases nowhere: no hernandez_bubbling.toml there"),
        "{err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
