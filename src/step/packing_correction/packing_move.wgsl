// packing_move.wgsl — pass 1c (SPEC §3.3): every parcel moved by the packing correction's u_c,
// then scattered again (pass 1 on the moved parcels) in the same invocation, so the parcels are
// read once (loads are the cost: common.wgsl): a separate scatter would load position, velocity
// and the alive flag again.
// Composed after scatter_sums_*.wgsl, scatter_run.wgsl (run_add) and scatter.wgsl (the
// scatter's bindings) by move_gpu.rs; the host clears the sums before and decodes after
// (scatter_clear, scatter_decode). packing_velocity (packing_correction.wgsl) wrote u_c.
// CPU twins: cpu.rs packing_move, then src/step/scatter/cpu.rs.

// u_c per face: packing_face.wgsl (composed before this file) binds it and interpolates it.

// What moving one parcel did: its new position and velocity, and the rare statistics.
struct Moved {
    pos: vec2<f32>,
    vel: vec2<f32>,
    speed_capped: u32,
    removed: u32,
}

// One invocation per SCATTER_RUN consecutive parcels, as `scatter`: each live parcel is moved
// (move_parcel), then added with `scatter`'s own run_add, so the sums are those a scatter of the
// moved parcels gives, bit for bit.
@compute @workgroup_size(WG)
fn packing_move(@builtin(global_invocation_id) gid: vec3<u32>,
                @builtin(num_workgroups) nwg: vec3<u32>) {
    let parcels = run_parcels(linear_index(gid, nwg));
    var state = run_start();
    var moved = Moved(vec2<f32>(0.0), vec2<f32>(0.0), 0u, 0u);
    for (var k = parcels.x; k < parcels.y; k++) {
        if (parcel_alive[k] == 0u || !move_parcel(k, &moved)) {
            continue;
        }
        run_add(&state, moved.pos, moved.vel, parcel_drag[k]);
    }
    run_finish(&state);
    if (moved.speed_capped != 0u) {
        atomicAdd(&step_stats[STAT_PARCELS_SPEED_CAPPED], moved.speed_capped);
    }
    if (moved.removed != 0u) {
        atomicAdd(&step_stats[STAT_PARCELS_REMOVED], moved.removed);
    }
}

// Parcel k: move by u_c Δt (interpolated like a_int, bounded to max_stress_accel Δt), add
// packing_velocity_weight · u_c to the velocity, bounce off the walls and the distributor as
// gather_advect does; false (and removed) if it left through the outlet.
fn move_parcel(k: u32, moved: ptr<function, Moved>) -> bool {
    let h = params.dy * f32(params.ny);
    let dt = params.dt;
    let pos = parcel_pos[k];
    let u_c = packing_face_velocity_at(pos);
    var ux = u_c.x;
    var uy = u_c.y;
    let cap = params.max_stress_accel * dt;
    let u = sqrt(ux * ux + uy * uy);
    if (u > cap) {
        ux *= cap / u;
        uy *= cap / u;
    }
    let vel = parcel_vel[k];
    // A repeated correction may add only part of u_c (Params::packing_velocity_weight).
    var nvx = vel.x + params.packing_velocity_weight * ux;
    var nvy = vel.y + params.packing_velocity_weight * uy;
    let speed = sqrt(nvx * nvx + nvy * nvy);
    if (speed > params.max_parcel_speed) {
        nvx *= params.max_parcel_speed / speed;
        nvy *= params.max_parcel_speed / speed;
        (*moved).speed_capped += 1u;
    }
    let b = wall_bounce(pos.x + dt * ux, pos.y + dt * uy, nvx, nvy);
    parcel_pos[k] = b.xy;
    parcel_vel[k] = b.zw;
    if (b.y >= h) {
        parcel_alive[k] = 0u;
        (*moved).removed += 1u;
        return false;
    }
    (*moved).pos = b.xy;
    (*moved).vel = b.zw;
    return true;
}
