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

use fluidbed::physics::closures::Friction;

/// `model.friction`: the stress pass adds the Johnson–Jackson p_f of each cell's εp to the
/// isotropic stress, the same in both KTGF models, on both backends.
#[test]
fn friction_adds_the_same_frictional_pressure_in_both_ktgf_models() {
    let (_, params, parcels, fields) = mid_run_state(150);
    let limit = params.packing_limit;
    let (fr, n, gap_n, onset) = (0.05, 2.0, 5.0, 0.5);
    for model in [STRESS_KTGF_PRESSURE, STRESS_KTGF_STRESS] {
        let mut off = params;
        off.stress_model = model;
        let mut on = off;
        (
            on.friction_coefficient,
            on.friction_exponent,
            on.friction_gap_exponent,
            on.friction_onset,
        ) = (fr, n, gap_n, onset);
        let Some((mut cpu_off, mut gpu_off)) = both("friction", &off, &parcels, &fields) else {
            return;
        };
        let (mut cpu_on, mut gpu_on) = both("friction", &on, &parcels, &fields).unwrap();
        for b in [
            &mut cpu_off as &mut dyn Backend,
            &mut gpu_off,
            &mut cpu_on,
            &mut gpu_on,
        ] {
            b.stress();
        }
        let [c_off, g_off, c_on, g_on] = [
            download(&mut cpu_off).1,
            download(&mut gpu_off).1,
            download(&mut cpu_on).1,
            download(&mut gpu_on).1,
        ];
        let mut acted = 0;
        for (k, &eps) in c_on.solids_fraction.iter().enumerate() {
            let pf =
                fluidbed::physics::closures::frictional_pressure(eps, Friction::of(&on), limit);
            acted += (pf > 0.0) as usize;
            for (what, with, without) in [("cpu", &c_on, &c_off), ("gpu", &g_on, &g_off)] {
                let added = with.isotropic_solid_stress[k] - without.isotropic_solid_stress[k];
                // The sum rounds once in f32 (and the device's pow a few ulp more): 1e-5 of
                // the larger of p_f and the stress it is added to, plus a 1e-6 Pa floor.
                let scale = pf.max(with.isotropic_solid_stress[k].abs());
                assert!(
                    (added - pf).abs() <= 1e-5 * scale + 1e-6,
                    "model {model}, {what}, cell {k} at εp {eps}: added {added} Pa, p_f {pf} Pa"
                );
            }
        }
        assert!(acted > 10, "only {acted} cells above the onset");
    }
}
