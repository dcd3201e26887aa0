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
