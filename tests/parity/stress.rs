//! Pass 2, `stress`: every model, CPU against GPU.

use super::*;

#[test]
fn stress_matches_cpu_for_all_three_models() {
    let (case, params, parcels, fields) = mid_run_state(150);
    for (model, implicit) in [STRESS_MPPIC, STRESS_KTGF_PRESSURE, STRESS_KTGF_STRESS]
        .into_iter()
        .flat_map(|m| [(m, 1), (m, 0)])
    {
        let mut p = params;
        p.stress_model = model;
        p.packing_implicit = implicit;
        let Some((mut cpu, mut gpu)) = both("stress", &p, &parcels, &fields) else {
            return;
        };
        cpu.stress();
        gpu.stress();
        let (sc, sg): (StepStats, StepStats) =
            (cpu.stress_stats().unwrap(), gpu.stress_stats().unwrap());
        let (_, fc) = download(&mut cpu);
        let (_, fg) = download(&mut gpu);
        println!("model {model}, implicit packing {implicit}");
        assert_close(
            "granular_temperature",
            &fc.granular_temperature,
            &fg.granular_temperature,
            1e-5,
        );
        assert_close(
            "isotropic_solid_stress",
            &fc.isotropic_solid_stress,
            &fg.isotropic_solid_stress,
            1e-5,
        );
        assert_close(
            "solids_shear_viscosity",
            &fc.solids_shear_viscosity,
            &fg.solids_shear_viscosity,
            1e-5,
        );
        assert_close(
            "solids_bulk_viscosity",
            &fc.solids_bulk_viscosity,
            &fg.solids_bulk_viscosity,
            1e-5,
        );
        assert_close(
            "stress_accel_x",
            &fc.stress_accel_x,
            &fg.stress_accel_x,
            1e-4,
        );
        assert_close(
            "stress_accel_y",
            &fc.stress_accel_y,
            &fg.stress_accel_y,
            1e-4,
        );
        assert_stat(
            "max_stress_wave_speed",
            sc.max_stress_wave_speed,
            sg.max_stress_wave_speed,
            1e-5,
        );
        assert_stat(
            "max_solids_viscosity",
            sc.max_solids_viscosity,
            sg.max_solids_viscosity,
            1e-5,
        );
        assert_stat(
            "max_packing_rate",
            sc.max_packing_rate,
            sg.max_packing_rate,
            1e-5,
        );
        if model == STRESS_KTGF_STRESS {
            assert!(
                sc.max_solids_viscosity > 0.0,
                "the test state must exercise the viscous stress"
            );
            // The compact stencil's side-wall corners (Johnson–Jackson with the wall slip in the
            // wall cells' strain) are compared too: some wall y-face must carry a viscous force.
            let g = case_grid(&case);
            let sheared_wall = (1..g.ny).any(|j| {
                [0, g.last_column()].into_iter().any(|i| {
                    let c = g.cell(i, j);
                    fc.solids_shear_viscosity[c] > 0.0
                        && fc.solids_velocity[c][1] != 0.0
                        && fc.granular_temperature[c] > p.theta_min
                })
            });
            assert!(sheared_wall, "the test state must exercise the wall shear");
        }
    }
}
