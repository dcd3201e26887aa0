//! Pass 6b, the velocity projection at εmax and its move.

use super::*;
use fluidbed::physics::packing::PROJECTION_MAX_ITERATIONS;
use fluidbed::state::CgReport;

/// `gather_advect` (velocities only) and `packing_projection` on both backends, from the mid-run
/// state with the bed squashed to 97 % of its height and every parcel falling 0.3 m/s faster,
/// so the move would pack the bed past εmax and the projection has work to do.
#[test]
fn packing_projection_matches_cpu() {
    let Some((params, mut cpu, mut gpu)) = squashed_bed(0, "packing_projection") else {
        return;
    };
    // Up to three passes, each on both backends with the pass's floor, as `Solver::step` runs
    // them: a later pass only where a cell is still 0.005 past εmax.
    for pass in 0..3 {
        let rc = projection_pass_on_both(&params, &mut cpu, &mut gpu, pass);
        if pass == 0 {
            assert!(rc.iterations > 0);
            let packed = download(&mut cpu).1.projection_rhs;
            assert!(
                packed.iter().filter(|&&r| r > 0.0).count() > 10,
                "the test should pack cells past εmax"
            );
        }
        if rc.iterations == 0 {
            break;
        }
    }
    cpu.projection_move();
    gpu.projection_move();
    let (sc, sg) = (cpu.step_stats().unwrap(), gpu.step_stats().unwrap());
    let (pc, fc) = download(&mut cpu);
    let (pg, fg) = download(&mut gpu);
    // εp* is a scatter of the parcels moved by the new velocities, which differ by a few ulp
    // (the gather's parity bound): a parcel's counts change by one where its moved position
    // crosses a fixed-point quantum, ~1e-6 of εp.
    assert_close(
        "projection_predicted_fraction",
        &fc.projection_predicted_fraction,
        &fg.projection_predicted_fraction,
        1e-5,
    );
    // εp* − εmax − floor over Δt: εp*'s error over Δt, relative to the largest excess rate.
    assert_close(
        "projection_rhs",
        &fc.projection_rhs,
        &fg.projection_rhs,
        1e-4,
    );
    // The system: the same D (the same εp, and no cell below the dense margin packed past εmax
    // in one step here) and the same f32 formulas.
    assert_close(
        "projection_coef_x",
        &fc.projection_coef_x,
        &fg.projection_coef_x,
        1e-6,
    );
    assert_close(
        "projection_coef_y",
        &fc.projection_coef_y,
        &fg.projection_coef_y,
        1e-6,
    );
    assert_close(
        "projection_diag",
        &fc.projection_diag,
        &fg.projection_diag,
        1e-6,
    );
    // Both solves stop at 1e-6 relative residual from the same start and the same system;
    // what differs is the order of the f32 reductions (α, β), ~1e-6 of φ after ~100 iterations.
    assert_close(
        "projection_potential",
        &fc.projection_potential,
        &fg.projection_potential,
        1e-4,
    );
    // w = −∇φ: a difference of neighbouring φ over h turns φ's absolute error into ~1e-5 of w_y.
    // The sideways w_x is ~1/70 of w_y here, so the same absolute error is ~1e-3 of its own
    // largest.
    assert_close(
        "projection_velocity_y",
        &fc.projection_velocity_y,
        &fg.projection_velocity_y,
        1e-4,
    );
    assert_close(
        "projection_velocity_x",
        &fc.projection_velocity_x,
        &fg.projection_velocity_x,
        5e-3,
    );
    assert_eq!(pc.alive, pg.alive, "the same parcels must leave");
    assert_eq!(sc.parcels_removed, sg.parcels_removed);
    assert!(sc.parcels_removed >= 7, "removed {}", sc.parcels_removed);
    // w's error in every parcel's velocity (the gather's own is ~1e-6).
    assert_close("parcel_vel", &flat(&pc.vel), &flat(&pg.vel), 1e-4);
    assert_stat(
        "max_parcel_speed",
        sc.max_parcel_speed,
        sg.max_parcel_speed,
        1e-4,
    );
    // The projection's move adds the moved parcels to the next step's sums: they must be a
    // scatter of the parcels it left, bit for bit.
    assert_sums_are_a_scatter(&params, &pg, &fg);
}

/// The same on the parcel operator (`numerics.packing_projection_operator = "parcels"`): the
/// faces' w in the velocities, then K from the block moments, the active set, the push and the
/// move, on both backends.
#[test]
fn packing_projection_on_parcels_matches_cpu() {
    let parcels_operator = fluidbed::params::PROJECTION_OPERATOR_PARCELS;
    let Some((params, mut cpu, mut gpu)) =
        squashed_bed(parcels_operator, "packing_projection (parcels)")
    else {
        return;
    };
    let mut passes = 0;
    for pass in 0..3 {
        let rc = projection_pass_on_both(&params, &mut cpu, &mut gpu, pass);
        if pass == 0 {
            assert!(rc.iterations > 0);
            // K of the first pass: the same integer moments and the same f32 formulas (the
            // division 1/h is WGSL's 2.5 ulp).
            let (fc, fg) = (download(&mut cpu).1, download(&mut gpu).1);
            assert_close(
                "projection_stencil",
                &flat9(&fc.projection_stencil),
                &flat9(&fg.projection_stencil),
                1e-5,
            );
            assert!(
                fc.projection_rhs.iter().filter(|&&r| r > 0.0).count() > 10,
                "the test should pack cells past εmax"
            );
            // D's right-hand side (the excess, and a joined cell's room to εmax) and diagonal:
            // the same D on both sides, so εp*'s error over Δt.
            assert_close(
                "projection_rhs",
                &fc.projection_rhs,
                &fg.projection_rhs,
                1e-4,
            );
            assert_close(
                "projection_diag",
                &fc.projection_diag,
                &fg.projection_diag,
                1e-5,
            );
        }
        passes += 1;
        if rc.iterations == 0 {
            break;
        }
    }
    println!("{passes} passes");
    cpu.projection_move();
    gpu.projection_move();
    let (sc, sg) = (cpu.step_stats().unwrap(), gpu.step_stats().unwrap());
    let (pc, fc) = download(&mut cpu);
    let (pg, fg) = download(&mut gpu);
    // As for the faces: εp* from positions a few ulp apart.
    assert_close(
        "projection_predicted_fraction",
        &fc.projection_predicted_fraction,
        &fg.projection_predicted_fraction,
        1e-5,
    );
    // Both solves stop at 1e-6 of the right-hand side; the f32 reductions' order differs
    // (the CPU sums in f64), ~1e-6 of λ per solve over a few hundred iterations.
    assert_close(
        "projection_potential",
        &fc.projection_potential,
        &fg.projection_potential,
        1e-4,
    );
    assert_close(
        "projection_first_potential",
        &fc.projection_first_potential,
        &fg.projection_first_potential,
        1e-4,
    );
    assert_eq!(pc.alive, pg.alive, "the same parcels must leave");
    assert_eq!(sc.parcels_removed, sg.parcels_removed);
    // The push is a difference of neighbouring λ over h: λ's error, ~1e-4 of the largest push;
    // the velocities keep at most the push, so their error is bounded by it.
    assert_close("parcel_vel", &flat(&pc.vel), &flat(&pg.vel), 1e-4);
    assert_close("parcel_pos", &flat(&pc.pos), &flat(&pg.pos), 1e-6);
    assert_sums_are_a_scatter(&params, &pg, &fg);
}

/// Pass `pass` of the projection on both backends with the pass's floor, as `Solver::step` runs
/// it; both must converge and agree on whether there was anything to do. The CPU's report.
fn projection_pass_on_both(
    params: &Params,
    cpu: &mut CpuBackend,
    gpu: &mut GpuBackend,
    pass: u32,
) -> CgReport {
    let mut p = *params;
    p.projection_floor = fluidbed::physics::packing::projection_floor(p.solids_decode, pass);
    for b in [cpu as &mut dyn Backend, gpu as &mut dyn Backend] {
        b.set_params(&p).unwrap();
    }
    let max_iterations = PROJECTION_MAX_ITERATIONS as u32;
    let rc = cpu
        .projection_pass(crate::common::cg(1e-6, max_iterations, 4), pass == 0)
        .unwrap();
    let rg = gpu
        .projection_pass(crate::common::cg(1e-6, max_iterations, 4), pass == 0)
        .unwrap();
    println!("pass {pass}: cpu {rc:?}\ngpu {rg:?}");
    assert!(rc.converged && rg.converged);
    assert_eq!(rc.iterations == 0, rg.iterations == 0, "pass {pass}");
    rc
}

/// Both backends from the mid-run state with the bed squashed to 97 % of its height and every
/// parcel falling 0.3 m/s faster (a few just below the outlet moving up, to leave in the move),
/// on the projection's `operator`, after the scatter (the same integers on both sides, so the
/// same dense region) and `gather_advect` (velocities only).
fn squashed_bed(operator: u32, test: &str) -> Option<(Params, CpuBackend, GpuBackend)> {
    let (_, mut params, mut parcels, fields) = mid_run_state(150);
    params.packing_projection = 1;
    params.projection_operator = operator;
    params.packing_velocity_weight = 0.0;
    for (p, v) in parcels.pos.iter_mut().zip(parcels.vel.iter_mut()) {
        p[1] *= 0.97;
        v[1] -= 0.3;
    }
    let h = params.dy * params.ny as f32;
    for k in 0..7 {
        parcels.pos[k][1] = h - 1e-6;
        parcels.vel[k] = [0.0, 2.0];
    }
    let (mut cpu, mut gpu) = both(test, &params, &parcels, &fields)?;
    cpu.scatter();
    gpu.scatter();
    cpu.gather_advect();
    gpu.gather_advect();
    Some((params, cpu, gpu))
}

/// The move adds the moved parcels to the next step's sums: they must be a scatter of the
/// parcels it left, bit for bit.
fn assert_sums_are_a_scatter(params: &Params, parcels: &Parcels, f: &Fields) {
    let mut sums = vec![0i32; f.accumulators.len()];
    fluidbed::cpu::scatter::scatter(params, parcels, &mut sums);
    assert!(
        sums == f.accumulators,
        "the move's sums differ from a scatter of its parcels in {} of {} counts",
        sums.iter()
            .zip(&f.accumulators)
            .filter(|(a, b)| a != b)
            .count(),
        sums.len()
    );
}

fn flat9(v: &[[f32; 9]]) -> Vec<f32> {
    v.iter().flatten().copied().collect()
}
