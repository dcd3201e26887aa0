// packing_projection.wgsl — pass 6b (SPEC §2.4, §3.3; `numerics.packing_projection`): the
// parcels' new velocities projected so that their solids flux packs no cell past εmax, then the
// move. CPU twin and the equations: cpu.rs (each entry point here is a
// function there). Rust side: gpu.rs.
//
// gather_advect (gather_advect.wgsl) has updated the velocities without moving the parcels and
// added them, where the move would leave them, to the cleared scatter sums: projection_excess
// decodes those as scatter_decode decodes εp. After the solve (the pressure's CG on the
// projection_* buffers), projection_velocity writes w = −∇φ per face, the host clears the sums
// and projection_move moves every parcel and adds it to the next step's sums, as gather_advect
// does without the projection.
// Composed as common.wgsl + scatter_sums_*.wgsl + scatter_run.wgsl + packing_face.wgsl + this
// file.

@group(0) @binding(1) var<storage, read_write> parcel_pos: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read_write> parcel_vel: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read> parcel_drag: array<f32>;
@group(0) @binding(4) var<storage, read_write> parcel_alive: array<u32>;
@group(0) @binding(5) var<storage, read> solids_fraction: array<f32>;
@group(0) @binding(6) var<storage, read_write> step_stats: array<atomic<u32>>;
@group(0) @binding(7) var<storage, read_write> projection_predicted_fraction: array<f32>;
@group(0) @binding(8) var<storage, read_write> projection_rhs: array<f32>;
@group(0) @binding(9) var<storage, read_write> projection_diag: array<f32>;
@group(0) @binding(10) var<storage, read_write> projection_coef_x: array<f32>;
@group(0) @binding(11) var<storage, read_write> projection_coef_y: array<f32>;
@group(0) @binding(12) var<storage, read_write> projection_potential: array<f32>;
@group(0) @binding(15) var<storage, read_write> projection_velocity_x: array<f32>;
@group(0) @binding(16) var<storage, read_write> projection_velocity_y: array<f32>;
// w per face (in .x) for projection_apply's and projection_move's fetches, in the packing
// correction's textures (its move is done for this step; packing_face.wgsl reads them).
@group(0) @binding(17) var packing_face_x_out: texture_storage_2d<rgba32float, write>;
@group(0) @binding(18) var packing_face_y_out: texture_storage_2d<rgba32float, write>;

fn acc(plane: u32, c: u32) -> f32 {
    return i32_to_f32_exact(acc_count(plane, c));
}

// One invocation per cell: εp* from the sums (scatter_decode's εp), and
// max(0, εp* − εmax − floor)/Δt (none at the start-up's Δt = 0); the floor is the pass's
// (Params::projection_floor, src/packing.rs projection_floor).
@compute @workgroup_size(WG)
fn projection_excess(@builtin(global_invocation_id) gid: vec3<u32>,
                     @builtin(num_workgroups) nwg: vec3<u32>) {
    let c = linear_index(gid, nwg);
    if (c >= n_cells()) {
        return;
    }
    let predicted = acc(ACC_SOLIDS, c) * params.solids_decode;
    projection_predicted_fraction[c] = predicted;
    if (storage_params.dt <= 0.0) {
        projection_rhs[c] = 0.0;
        return;
    }
    projection_rhs[c] = max(predicted - params.packing_limit - params.projection_floor, 0.0)
        / params.dt;
}

fn dense(c: u32) -> bool {
    return solids_fraction[c] >= params.packing_limit - PROJECTION_DENSE_MARGIN
        || projection_rhs[c] > 0.0;
}

fn projection_face_coef(a: u32, b: u32) -> f32 {
    if (dense(a) && dense(b)) {
        return max(solids_fraction[a], solids_fraction[b]);
    }
    return 0.0;
}

// One invocation per x-face, then per y-face, then per cell: the face coefficients and the
// diagonal (cpu.rs projection_assemble).
@compute @workgroup_size(WG)
fn projection_assemble(@builtin(global_invocation_id) gid: vec3<u32>,
                       @builtin(num_workgroups) nwg: vec3<u32>) {
    let k = linear_index(gid, nwg);
    let nxf = n_xfaces();
    if (k < nxf) {
        let ij = xface_ij(k);
        var coef = 0.0;
        if (ij.x > 0u && ij.x < params.nx) {
            coef = projection_face_coef(cell(ij.x - 1u, ij.y), cell(ij.x, ij.y));
        }
        projection_coef_x[k] = coef;
        return;
    }
    let ky = k - nxf;
    let nyf = n_yfaces();
    if (ky < nyf) {
        let ij = yface_ij(ky);
        var coef = 0.0;
        if (ij.y > 0u && ij.y < params.ny) {
            coef = projection_face_coef(cell(ij.x, ij.y - 1u), cell(ij.x, ij.y));
        }
        projection_coef_y[ky] = coef;
        return;
    }
    let c = ky - nyf;
    if (c >= n_cells()) {
        return;
    }
    // The solve starts from the last step's φ on D, from its solution (0) off D.
    if (!dense(c)) {
        projection_diag[c] = 1.0;
        projection_potential[c] = 0.0;
        return;
    }
    let ij = cell_ij(c);
    let ix2 = 1.0 / (params.dx * params.dx);
    let iy2 = 1.0 / (params.dy * params.dy);
    let e = solids_fraction[c];
    var d = 1e-6 / (params.dx * params.dy);
    if (ij.x > 0u) {
        d += max(solids_fraction[cell(ij.x - 1u, ij.y)], e) * ix2;
    }
    if (ij.x + 1u < params.nx) {
        d += max(solids_fraction[cell(ij.x + 1u, ij.y)], e) * ix2;
    }
    if (ij.y > 0u) {
        d += max(solids_fraction[cell(ij.x, ij.y - 1u)], e) * iy2;
    }
    if (ij.y + 1u < params.ny) {
        d += max(solids_fraction[cell(ij.x, ij.y + 1u)], e) * iy2;
    }
    projection_diag[c] = d;
}

fn interior_w_y(i: u32, j: u32) -> f32 {
    return -(projection_potential[cell(i, j)] - projection_potential[cell(i, j - 1u)]) / params.dy;
}

// One invocation per x-face, then per y-face: w = −∇φ, zero through the side walls and the
// outlet; the distributor passes on the support of the face above it (packing_wall_velocity in
// src/packing.rs).
@compute @workgroup_size(WG)
fn projection_velocity(@builtin(global_invocation_id) gid: vec3<u32>,
                       @builtin(num_workgroups) nwg: vec3<u32>) {
    let k = linear_index(gid, nwg);
    let nxf = n_xfaces();
    if (k < nxf) {
        let ij = xface_ij(k);
        var w = 0.0;
        if (ij.x > 0u && ij.x < params.nx) {
            w = -(projection_potential[cell(ij.x, ij.y)] - projection_potential[cell(ij.x - 1u, ij.y)])
                / params.dx;
        }
        projection_velocity_x[k] = w;
        textureStore(packing_face_x_out, ij, vec4<f32>(w, 0.0, 0.0, 0.0));
        return;
    }
    let ky = k - nxf;
    if (ky >= n_yfaces()) {
        return;
    }
    let ij = yface_ij(ky);
    var w = 0.0;
    if (ij.y == 0u && storage_params.ny > 1u) {
        w = max(interior_w_y(ij.x, 1u), 0.0);
    } else if (ij.y > 0u && ij.y < params.ny) {
        w = interior_w_y(ij.x, ij.y);
    }
    projection_velocity_y[ky] = w;
    textureStore(packing_face_y_out, ij, vec4<f32>(w, 0.0, 0.0, 0.0));
}

// One invocation per SCATTER_RUN consecutive parcels, between passes: each live parcel's
// velocity plus w, and, where the move would leave it, added to the cleared sums for the next
// pass's εp*.
@compute @workgroup_size(WG)
fn projection_apply(@builtin(global_invocation_id) gid: vec3<u32>,
                    @builtin(num_workgroups) nwg: vec3<u32>) {
    let parcels = run_parcels(linear_index(gid, nwg));
    var state = run_start_solids();
    let h = params.dy * f32(params.ny);
    let dt = params.dt;
    for (var k = parcels.x; k < parcels.y; k++) {
        if (parcel_alive[k] == 0u) {
            continue;
        }
        let pos = parcel_pos[k];
        let vel = parcel_vel[k] + packing_face_velocity_at(pos);
        parcel_vel[k] = vel;
        let b = wall_bounce(pos.x + dt * vel.x, pos.y + dt * vel.y, vel.x, vel.y);
        if (b.y < h) {
            run_add(&state, b.xy, vel, parcel_drag[k]);
        }
    }
    run_finish(&state);
}

// One invocation per SCATTER_RUN consecutive parcels: each live parcel's velocity plus w, moved
// as gather_advect moves it, and added to the next step's sums unless it left the column.
@compute @workgroup_size(WG)
fn projection_move(@builtin(global_invocation_id) gid: vec3<u32>,
                   @builtin(num_workgroups) nwg: vec3<u32>) {
    let parcels = run_parcels(linear_index(gid, nwg));
    var state = run_start();
    var max_speed_bits = 0u;
    var removed = 0u;
    let h = params.dy * f32(params.ny);
    let dt = params.dt;
    for (var k = parcels.x; k < parcels.y; k++) {
        if (parcel_alive[k] == 0u) {
            continue;
        }
        let pos = parcel_pos[k];
        let vel = parcel_vel[k] + packing_face_velocity_at(pos);
        let b = wall_bounce(pos.x + dt * vel.x, pos.y + dt * vel.y, vel.x, vel.y);
        parcel_pos[k] = b.xy;
        parcel_vel[k] = b.zw;
        if (b.y >= h) {
            parcel_alive[k] = 0u;
            removed += 1u;
            continue;
        }
        max_speed_bits = max(max_speed_bits, stat_max_bits(sqrt(b.z * b.z + b.w * b.w)));
        run_add(&state, b.xy, b.zw, parcel_drag[k]);
    }
    run_finish(&state);
    add_move_stats(max_speed_bits, removed);
}

// A move's fastest speed (f32 bits) and parcels that left, into the step's reductions (also
// parcel_move, projection_parcels.wgsl).
fn add_move_stats(max_speed_bits: u32, removed: u32) {
    if (max_speed_bits != 0u) {
        atomicMax(&step_stats[STAT_MAX_PARCEL_SPEED], max_speed_bits);
    }
    if (removed != 0u) {
        atomicAdd(&step_stats[STAT_PARCELS_REMOVED], removed);
    }
}
