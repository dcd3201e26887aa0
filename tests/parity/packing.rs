//! Passes 1b–1c, the implicit packing correction and its move.

use super::*;

/// The packing correction (assemble, the CG on the packing system, the face velocity, the
/// parcel move) on both backends from the same mid-run state, for each model's packing stress,
/// as it is and with its densest cells packed past εmax (`closures::overpacked_stiffness`).
#[test]
fn packing_correction_matches_cpu() {
    let (_, params, parcels, plain) = mid_run_state(150);
    let mut packed = plain.clone();
    let mut densest: Vec<usize> = (0..packed.solids_fraction.len()).collect();
    densest.sort_by(|&a, &b| plain.solids_fraction[b].total_cmp(&plain.solids_fraction[a]));
    for (k, &c) in densest.iter().take(12).enumerate() {
        packed.solids_fraction[c] = params.packing_limit + 0.005 * (k + 1) as f32;
    }
    // Each column's top bed cell packed past εmax under an emptied cell: the free surface of a
    // packed layer, where the face carries no flux (`packed_layer_free_surface`).
    let mut surface = plain.clone();
    let (nx, ny) = (params.nx as usize, params.ny as usize);
    for i in 0..nx {
        if let Some(j) = (1..ny - 1)
            .rev()
            .find(|&j| plain.solids_fraction[i + j * nx] > 0.3)
        {
            surface.solids_fraction[i + j * nx] = params.packing_limit + 0.04;
            surface.solids_fraction[i + (j + 1) * nx] = 0.0;
        }
    }
    for (model, fields) in [
        (STRESS_MPPIC, &plain),
        (STRESS_KTGF_STRESS, &plain),
        (STRESS_MPPIC, &packed),
        (STRESS_KTGF_STRESS, &packed),
        (STRESS_MPPIC, &surface),
        (STRESS_KTGF_STRESS, &surface),
    ] {
        let fields_in = fields;
        let fields = fields.clone();
        let mut p = params;
        p.stress_model = model;
        let Some((mut cpu, mut gpu)) = both("packing_correction", &p, &parcels, &fields) else {
            return;
        };
        let pc = Preconditioner::Multigrid;
        let rc = cpu
            .packing_correction(crate::common::cg(1e-6, 1000, 4), pc)
            .unwrap();
        let rg = gpu
            .packing_correction(crate::common::cg(1e-6, 1000, 4), pc)
            .unwrap();
        println!("model {model}\ncpu {rc:?}\ngpu {rg:?}");
        assert!(rc.converged && rg.converged && rc.iterations > 0);
        cpu.packing_move();
        gpu.packing_move();
        let (sc, sg) = (cpu.step_stats().unwrap(), gpu.step_stats().unwrap());
        assert_eq!(sc.parcels_removed, sg.parcels_removed);
        let (pcpu, fc) = download(&mut cpu);
        let (pgpu, fg) = download(&mut gpu);
        // The system is assembled by the same f32 formulas (a few ulp apart at most).
        assert_close(
            "packing_stiffness",
            &fc.packing_stiffness,
            &fg.packing_stiffness,
            1e-5,
        );
        assert_close(
            "packing_coef_x",
            &fc.packing_coef_x,
            &fg.packing_coef_x,
            1e-5,
        );
        assert_close(
            "packing_coef_y",
            &fc.packing_coef_y,
            &fg.packing_coef_y,
            1e-5,
        );
        assert_close("packing_diag", &fc.packing_diag, &fg.packing_diag, 1e-5);
        if std::ptr::eq(fields_in, &surface) {
            // The surface faces are closed on both backends (zero, not a few ulp).
            let closed = |f: &Fields| {
                (nx..nx * ny)
                    .filter(|&k| {
                        let (a, b) = (fields.solids_fraction[k - nx], fields.solids_fraction[k]);
                        a > params.packing_limit && b == 0.0 && f.packing_coef_y[k] == 0.0
                    })
                    .count()
            };
            assert!(
                closed(&fc) >= nx / 2,
                "{} of {nx} surfaces closed",
                closed(&fc)
            );
            assert_eq!(closed(&fc), closed(&fg));
        }
        // Both solutions satisfy ‖r‖ ≤ 1e-6 ‖b‖ (b = εp ≲ 0.62): εp* agrees to ~κ·1e-6 of it.
        assert_close(
            "packing_fraction",
            &fc.packing_fraction,
            &fg.packing_fraction,
            1e-5,
        );
        // u_c is a difference of neighbouring εp* over h: the solutions' ~1e-7 absolute
        // disagreement becomes ~1e-7/Δεp* of the velocity where εp* is nearly flat.
        assert_close(
            "packing_velocity_x",
            &fc.packing_velocity_x,
            &fg.packing_velocity_x,
            1e-3,
        );
        assert_close(
            "packing_velocity_y",
            &fc.packing_velocity_y,
            &fg.packing_velocity_y,
            1e-3,
        );
        // The distributor faces carry the first interior faces' support, never a pull into it
        // (on both backends: bit for bit, a copy of the face above or zero).
        let nx = p.nx as usize;
        for f in [&fc, &fg] {
            for i in 0..nx {
                let above = f.packing_velocity_y[nx + i];
                assert_eq!(
                    f.packing_velocity_y[i],
                    above.max(0.0),
                    "distributor face {i}"
                );
            }
        }
        // εp is restored to εp_prev before the moved parcels are scattered again, so that
        // scatter keeps εp_prev at the last step's final εp (bit for bit: copies).
        assert_eq!(fc.solids_fraction_prev, fields.solids_fraction_prev);
        assert_eq!(fg.solids_fraction_prev, fields.solids_fraction_prev);
        // The scatter of the moved parcels: the positions below agree to 1e-6 of the domain,
        // which moves a parcel's fixed-point CIC weight (2^-15 of a cell) by at most one count.
        assert_close(
            "solids_fraction after the move",
            &fc.solids_fraction,
            &fg.solids_fraction,
            1e-4,
        );
        assert_ne!(
            fc.solids_fraction, fields.solids_fraction,
            "the move re-scatters"
        );
        // The parcels moved by u_c Δt ≲ 1e-5 m: positions to 1e-6 of the domain (f32 rounding of
        // x + Δt u with the velocity's 1e-3 above), velocities to 1e-3 of the largest.
        assert_close("parcel_pos", &flat(&pcpu.pos), &flat(&pgpu.pos), 1e-6);
        assert_close("parcel_vel", &flat(&pcpu.vel), &flat(&pgpu.vel), 1e-3);
        let moved = pcpu
            .pos
            .iter()
            .zip(&parcels.pos)
            .filter(|(a, b)| a != b)
            .count();
        println!("{moved} parcels moved");
        assert!(moved > 0, "the correction must move parcels");
    }
}

/// A repeated correction that keeps only part of its u_c as velocity
/// (`numerics.packing_repeat_velocity`, `Params::packing_velocity_weight`): the parcels go
/// where a full correction takes them, their velocity changes by the weight times as much,
/// and both backends agree.
#[test]
fn packing_move_keeps_the_weighted_share_of_u_c_on_both_backends() {
    let (_, params, parcels, mut fields) = mid_run_state(150);
    let mut densest: Vec<usize> = (0..fields.solids_fraction.len()).collect();
    densest.sort_by(|&a, &b| fields.solids_fraction[b].total_cmp(&fields.solids_fraction[a]));
    for &c in densest.iter().take(12) {
        fields.solids_fraction[c] = params.packing_limit + 0.03;
    }
    let moved = |b: &mut dyn Backend, weight: f32| {
        let mut p = params;
        p.packing_velocity_weight = weight;
        b.upload(&parcels, &fields).unwrap();
        b.set_params(&p).unwrap();
        let r = b
            .packing_correction(crate::common::cg(1e-6, 1000, 4), Preconditioner::Multigrid)
            .unwrap();
        assert!(r.converged && r.iterations > 0);
        b.packing_move();
        download(b).0
    };
    let mut cpu = CpuBackend::new(params);
    let full = moved(&mut cpu, 1.0);
    let half = moved(&mut cpu, 0.5);
    // Positions do not depend on the weight: the same f32 operations, bit for bit.
    assert_eq!(full.pos, half.pos);
    // v0 + 0.5 u against v0 + u: f32 rounding of the two sums, ~1e-7 of the speed.
    let mut changed = 0;
    for k in 0..parcels.len() {
        for d in 0..2 {
            let (v0, vf, vh) = (parcels.vel[k][d], full.vel[k][d], half.vel[k][d]);
            assert!(
                ((vh - v0) - 0.5 * (vf - v0)).abs() <= 1e-6 * (1.0 + v0.abs()),
                "parcel {k}: {v0} -> {vf} (full), {vh} (half)"
            );
            changed += (vf != v0) as usize;
        }
    }
    assert!(changed > 0, "the correction must change velocities");
    let Some(ctx) =
        require_gpu_or_skip("packing_move_keeps_the_weighted_share_of_u_c_on_both_backends")
    else {
        return;
    };
    let mut gpu = GpuBackend::new(ctx, &params).expect("GPU backend builds");
    let half_gpu = moved(&mut gpu, 0.5);
    // As in packing_correction_matches_cpu: positions to 1e-6, velocities to 1e-3.
    assert_close("parcel_pos", &flat(&half.pos), &flat(&half_gpu.pos), 1e-6);
    assert_close("parcel_vel", &flat(&half.vel), &flat(&half_gpu.vel), 1e-3);
}
