//! The bounded granular temperature, CPU against GPU where its bound binds.

use super::*;

/// The bounded granular temperature (`closures::bounded_granular_temperature` and its WGSL
/// twin) where its bound binds: the mid-run state at e = 0.999, where the unbounded balance runs
/// to Θ's cap in compressing dense cells. The CPU field must differ from the unbounded closure
/// in some cells (else this test would not reach the bound) and the GPU must match it.
#[test]
fn bounded_granular_temperature_matches_cpu_where_it_binds() {
    let (_, params, parcels, fields) = mid_run_state(150);
    let mut p = params;
    p.restitution = 0.999;
    p.stress_model = STRESS_KTGF_STRESS;
    let Some((mut cpu, mut gpu)) = both("bounded_theta", &p, &parcels, &fields) else {
        return;
    };
    cpu.stress();
    gpu.stress();
    let (_, fc) = download(&mut cpu);
    let (_, fg) = download(&mut gpu);
    let g = p.grid();
    let bound_binds = (0..g.n_cells())
        .filter(|&c| {
            let (i, j) = g.cell_ij(c);
            let eps = fields.solids_fraction[c];
            let grad = fluidbed::cpu::stress::solids_velocity_gradient(&p, &g, &fields, i, j);
            let g0 =
                fluidbed::physics::closures::radial_distribution(eps, p.packing_limit, p.g0_max);
            let free = fluidbed::physics::closures::algebraic_granular_temperature(
                eps,
                grad,
                fields.drag_coefficient[c],
                p.particle_density,
                p.particle_diameter,
                p.restitution,
                g0,
                p.theta_min,
                p.theta_max,
            );
            fc.granular_temperature[c] < free
        })
        .count();
    println!("the bound binds in {bound_binds} cells");
    assert!(bound_binds > 0, "no cell reaches the compression bound");
    // Same tolerance as the plain stress parity: the same f32 formulas, a few ulp apart.
    assert_close(
        "granular_temperature",
        &fc.granular_temperature,
        &fg.granular_temperature,
        1e-5,
    );
}
