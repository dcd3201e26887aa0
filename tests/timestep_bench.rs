//! `fluidbed bench timestep` counts what it times: on a small bed whose Δt sits at `dt_max`
//! (a seeded bed at rest, far below every Courant bound), each variant takes the window's
//! simulated time over its own `dt_max` in steps, reports that Δt as its median and minimum,
//! and attributes every timed step to the bound that set it.

use fluidbed::backend::Backend;
use fluidbed::bench::timestep::{timestep_bench, timestep_table, TimestepBench, Variant};
use fluidbed::state::DtLimit;
use std::path::Path;

#[test]
fn each_variant_steps_at_its_own_dt_max_and_every_step_is_attributed() {
    let base: Vec<String> = [
        "domain.nx=12",
        "domain.ny=18",
        "bed.parcels=2000",
        "output.snapshots=false",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let variants = [
        Variant::parse("coarse=numerics.dt_max=2e-4").unwrap(),
        Variant::parse("fine=numerics.dt_max=1e-4").unwrap(),
    ];
    let make = |_: &str, p: &fluidbed::params::Params| -> fluidbed::Result<Box<dyn Backend>> {
        Ok(Box::new(fluidbed::cpu::CpuBackend::new(*p)))
    };
    let bench = TimestepBench {
        case: Path::new("cases/hernandez_bubbling.toml"),
        from: None,
        sets: &base,
        variants: &variants,
        backends: &["cpu"],
        warmup_time: 0.002,
        time: 0.004,
        rounds: 2,
    };
    let results = timestep_bench(&bench, &make, &|_| {}).unwrap();
    assert_eq!(results.len(), 2);
    for (r, dt) in results.iter().zip([2e-4, 1e-4]) {
        // Δt is f32 and the simulated time f64: the window ends at the first step whose time
        // reaches its round's end, so up to one step per round more than window / Δt.
        let expected = (0.004 / dt) as usize;
        assert!(
            r.steps >= expected && r.steps <= expected + 2,
            "{}: {} steps, expected {expected} (+2)",
            r.variant,
            r.steps
        );
        assert!((r.median_dt - dt).abs() < 1e-9 && (r.min_dt - dt).abs() < 1e-9);
        assert_eq!(r.limits.iter().sum::<usize>(), r.steps);
        let k = DtLimit::ALL
            .iter()
            .position(|l| *l == DtLimit::DtMax)
            .unwrap();
        assert_eq!(
            r.limits[k], r.steps,
            "{}: a bed at rest steps at dt_max",
            r.variant
        );
        assert!(r.wall > 0.0 && r.simulated >= 0.004 - 1e-9);
        // The inflow ramps up over the window (0.2 s ramp), so every step's pressure differs
        // from the last and its solve iterates; a bed at 0.58 < εmax needs no repeat.
        assert!(
            r.pressure_iterations >= r.steps as u64,
            "{}: {} pressure CG iterations in {} steps",
            r.variant,
            r.pressure_iterations,
            r.steps
        );
        assert_eq!(r.packing_repeats, 0, "{}", r.variant);
    }
    let table = timestep_table(&results);
    assert!(table.contains("| coarse |") && table.contains("| fine |"));
    assert!(table.contains("| pressure CG iterations per step |"));
}

/// `--from`: every variant starts from the checkpoint's state and time, with its own settings.
/// A run writes a checkpoint at 0.006 s with `dt_max` 2·10⁻⁴ s; the bench's window, 0.004 s after
/// it, starts there and steps at the variant's 10⁻⁴ s, so it has twice the run's steps.
#[test]
fn from_a_checkpoint_the_window_starts_at_its_time_with_the_variant_settings() {
    let dir = std::env::temp_dir().join(format!("fluidbed-timestep-from-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let sets = [
        "domain.nx=12",
        "domain.ny=18",
        "bed.parcels=2000",
        "output.snapshots=false",
        "output.vtk_fields=false",
        "numerics.dt_max=2e-4",
    ];
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_fluidbed"));
    cmd.args([
        "run",
        "cases/hernandez_bubbling.toml",
        "--backend",
        "cpu",
        "--quiet",
    ]);
    for s in sets {
        cmd.args(["--set", s]);
    }
    cmd.args(["--end-time", "0.006", "--out"]).arg(&dir);
    let status = cmd.status().expect("fluidbed run");
    assert!(status.success());
    let checkpoint =
        fluidbed::io::checkpoint::Checkpoint::read(&dir.join("checkpoint.bin")).unwrap();
    let t0 = checkpoint.header.solver.time;
    assert!(t0 >= 0.006 - 1e-9, "checkpoint at {t0} s");
    let base: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let variants = [Variant::parse("fine=numerics.dt_max=1e-4").unwrap()];
    let make = |_: &str, p: &fluidbed::params::Params| -> fluidbed::Result<Box<dyn Backend>> {
        Ok(Box::new(fluidbed::cpu::CpuBackend::new(*p)))
    };
    let bench = TimestepBench {
        case: Path::new("cases/hernandez_bubbling.toml"),
        from: Some(&checkpoint),
        sets: &base,
        variants: &variants,
        backends: &["cpu"],
        warmup_time: 0.0,
        time: 0.004,
        rounds: 1,
    };
    let r = &timestep_bench(&bench, &make, &|_| {}).unwrap()[0];
    assert!(
        (r.window_start - t0).abs() < 1e-12,
        "window from {} s, checkpoint at {t0} s",
        r.window_start
    );
    // As in the test above: up to one step more than window / Δt (f32 Δt, f64 time).
    assert!((40..=41).contains(&r.steps), "{} steps", r.steps);
    assert!((r.median_dt - 1e-4).abs() < 1e-9);
    let _ = std::fs::remove_dir_all(&dir);
}
