//! Pass 6, `gather_advect`.

use super::*;

#[test]
fn gather_advect_matches_cpu() {
    let (_, mut params, mut parcels, fields) = mid_run_state(150);
    // Exercise the rare statistics too: a speed cap low enough to bite on some parcels, and a
    // few parcels just below the outlet moving up, which leave in this gather.
    params.max_parcel_speed = 0.05;
    // The gather that moves the parcels (with the projection it only updates the velocities,
    // and pass 6b moves them: tests/parity/packing_projection.rs).
    params.packing_projection = 0;
    let h = params.dy * params.ny as f32;
    for k in 0..7 {
        parcels.pos[k][1] = h - 1e-6;
        parcels.vel[k] = [0.0, 0.04];
    }
    let Some((mut cpu, mut gpu)) = both("gather_advect", &params, &parcels, &fields) else {
        return;
    };
    cpu.gather_advect();
    gpu.gather_advect();
    let (sc, sg) = (cpu.step_stats().unwrap(), gpu.step_stats().unwrap());
    let (pc, _) = download(&mut cpu);
    let (pg, fg) = download(&mut gpu);
    // The GPU gather also adds the moved parcels to the next step's scatter sums: they must be
    // a scatter of the parcels it left, bit for bit (integer sums, same counts per parcel).
    let mut sums = vec![0i32; fg.accumulators.len()];
    fluidbed::cpu::scatter::scatter(&params, &pg, &mut sums);
    assert!(
        sums == fg.accumulators,
        "the gather's sums differ from a scatter of its parcels in {} of {} counts",
        sums.iter()
            .zip(&fg.accumulators)
            .filter(|(a, b)| a != b)
            .count(),
        sums.len()
    );
    assert_eq!(
        pc.alive, pg.alive,
        "the same parcels must leave through the outlet"
    );
    assert_eq!(sc.parcels_removed, sg.parcels_removed);
    assert_eq!(sc.parcels_speed_capped, sg.parcels_speed_capped);
    assert!(
        sc.parcels_removed > 0 && sc.parcels_speed_capped > 0,
        "the test should remove and cap parcels: removed {}, capped {}",
        sc.parcels_removed,
        sc.parcels_speed_capped
    );
    assert_eq!(sg.non_finite, 0);
    assert_close("parcel_vel", &flat(&pc.vel), &flat(&pg.vel), 1e-5);
    assert_close("parcel_drag", &pc.drag, &pg.drag, 1e-5);
    // Positions move by Δt·v (≤ 2e-4 s · a few m/s): their error is Δt times the velocity
    // error, far below one ulp of a position of ~0.1 m; compare the displacements.
    let disp = |p: &Parcels| -> Vec<f32> {
        p.pos
            .iter()
            .zip(&parcels.pos)
            .flat_map(|(a, b)| [a[0] - b[0], a[1] - b[1]])
            .collect()
    };
    assert_close("parcel displacement", &disp(&pc), &disp(&pg), 1e-4);
    assert_stat(
        "max_parcel_speed",
        sc.max_parcel_speed,
        sg.max_parcel_speed,
        1e-5,
    );
}
