//! `sample_statistics`.

use super::*;

/// Statistics sampling (`statistics_sample`, `statistics_pressure_drop`) on the GPU against the
/// CPU twin: three samples of the mid-run state with a fixed and a mean-of-extremes threshold.
/// The per-cell sums are f32 additions of identical inputs (the indicator's product is exact),
/// so they must agree bit for bit; the pressure-drop mean and variance go through a division and
/// products the shader compiler may fuse, so they are compared to 1e-5 (a few ulp of each of
/// three Welford updates).
#[test]
fn statistics_sampling_matches_cpu() {
    let (case, params, parcels, fields) = mid_run_state(150);
    let Some((mut cpu, mut gpu)) = both("statistics", &params, &parcels, &fields) else {
        return;
    };
    let mut cpu_stats = StepStats::default();
    for b in [&mut cpu as &mut dyn Backend, &mut gpu as &mut dyn Backend] {
        b.scatter();
        let s = b.step_stats().unwrap();
        // Both backends reduce the same εp field: the extremes and so the threshold agree.
        if b.name().starts_with("cpu") {
            cpu_stats = s;
        } else {
            assert_eq!(s.max_solids_fraction, cpu_stats.max_solids_fraction);
            assert_eq!(s.max_gas_fraction, cpu_stats.max_gas_fraction);
        }
        let mean_of_extremes = fluidbed::run::bubble_threshold(&case, &s);
        assert!(
            mean_of_extremes > 0.1 && mean_of_extremes < 0.6,
            "{mean_of_extremes}"
        );
        for threshold in [0.3, mean_of_extremes, 0.45] {
            b.sample_statistics(threshold).unwrap();
        }
    }
    let (sc, sg) = (cpu.statistics().unwrap(), gpu.statistics().unwrap());
    let (_, fc) = download(&mut cpu);
    let (_, fg) = download(&mut gpu);
    for (name, c, g) in [
        (
            "solids_fraction_sum",
            &fc.solids_fraction_sum,
            &fg.solids_fraction_sum,
        ),
        ("bubble_count", &fc.bubble_count, &fg.bubble_count),
        ("emulsion_count", &fc.emulsion_count, &fg.emulsion_count),
        (
            "emulsion_solids_velocity_y_sum",
            &fc.emulsion_solids_velocity_y_sum,
            &fg.emulsion_solids_velocity_y_sum,
        ),
        ("pressure_sum", &fc.pressure_sum, &fg.pressure_sum),
    ] {
        assert_eq!(c, g, "{name} differs between the backends");
    }
    // The sampled state has bubbles and emulsion: the indicator did something.
    assert!(fc.bubble_count.iter().any(|&b| b > 0.0) && fc.emulsion_count.iter().any(|&e| e > 0.0));
    assert_eq!(sc.samples, 3);
    assert_eq!(sg.samples, 3);
    assert_eq!(sc.threshold_sum, sg.threshold_sum);
    assert_stat(
        "pressure_drop_mean",
        sc.pressure_drop_mean,
        sg.pressure_drop_mean,
        1e-5,
    );
    assert_stat(
        "pressure_drop_m2",
        sc.pressure_drop_m2,
        sg.pressure_drop_m2,
        1e-5,
    );
}
