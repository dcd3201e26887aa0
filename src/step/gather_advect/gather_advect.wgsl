// gather_advect.wgsl — pass 6 (SPEC §3.3): interpolate gas velocity, pressure gradient, a_int and
// εp to each parcel with the scatter's CIC kernel, update the velocity with implicit drag, move,
// bounce off the side walls and the distributor, remove at the outlet; the moved parcels are
// added to the next step's scatter sums (with `numerics.packing_projection`, the velocity only,
// see advect_parcel). Rust side: gpu.rs. CPU twin:
// cpu.rs `gather_advect` (the CPU scatters at the next step's start).
// Composed as common.wgsl + closures.wgsl + pressure_gradient.wgsl + scatter_sums_*.wgsl +
// scatter_run.wgsl + this file.

@group(0) @binding(1) var<storage, read_write> parcel_pos: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read_write> parcel_vel: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read_write> parcel_drag: array<f32>;
@group(0) @binding(4) var<storage, read_write> parcel_alive: array<u32>;
@group(0) @binding(5) var<storage, read> solids_fraction: array<f32>;
@group(0) @binding(6) var<storage, read> gas_velocity_x: array<f32>;
@group(0) @binding(7) var<storage, read> gas_velocity_y: array<f32>;
@group(0) @binding(8) var<storage, read> pressure: array<f32>;
@group(0) @binding(9) var<storage, read> stress_accel_x: array<f32>;
@group(0) @binding(10) var<storage, read> stress_accel_y: array<f32>;
@group(0) @binding(11) var<storage, read_write> step_stats: array<atomic<u32>>;
// What the parcels read from the face lattices, packed per face by gather_prepare so a parcel
// loads one texel per lattice node instead of three scalars (and the pressure-gradient branches
// run once per face, not four times per parcel): x-faces (ug, ∂p/∂x, a_int,x, 0) at texel (i, j)
// of an (nx + 1) × ny texture, y-faces (vg, ∂p/∂y, a_int,y, 0) at (i, j) of nx × (ny + 1); and
// per cell (εp of the cell, εp of its east neighbour, or of itself on the east wall) at (i, j)
// of nx × ny, so a parcel's four εp nodes are two texels (one per row).
//
// Textures, not storage buffers: a texel fetch is vector code where a storage load loops over
// the lanes (common.wgsl, docs/decisions/0018). The values are the stored f32s either way
// (textureLoad does not filter; tests/parity/ compares with the CPU within a few ulp).
// gather_prepare writes them through the `_out` storage views of the same textures.
@group(0) @binding(12) var gather_face_x: texture_2d<f32>;
@group(0) @binding(13) var gather_face_y: texture_2d<f32>;
@group(0) @binding(14) var gather_solids_pair: texture_2d<f32>;
@group(0) @binding(15) var gather_face_x_out: texture_storage_2d<rgba32float, write>;
@group(0) @binding(16) var gather_face_y_out: texture_storage_2d<rgba32float, write>;
@group(0) @binding(17) var gather_solids_pair_out: texture_storage_2d<rgba32float, write>;

// Row bounds (src/step/stress/gpu.rs ROWS_*, DISPATCH_*; the stress pass's scratch): the occupied
// rows of the last scatter, and the rows gather_prepare covers with its indirect workgroups.
@group(0) @binding(18) var<storage, read_write> stress_rows: array<u32>;
@group(0) @binding(19) var<storage, read_write> stress_dispatch: array<u32>;

// One invocation, before gather_prepare: the rows a parcel's CIC stencil can touch. Every live
// parcel adds nonzero εp to its own row (its weight there is at least one half), so it sits in
// the occupied rows 0..o; its stencil reads cell-centre rows up to one above its own and the
// y-faces up to its north face: cell (and x-face) rows 0..min(o + 1, ny), y-face rows
// 0..min(o + 1, ny + 1). The parcels have not moved since that scatter.
@compute @workgroup_size(1)
fn gather_rows_bound() {
    let rows = min(stress_rows[ROWS_OCCUPIED] + 1u, params.ny + 1u);
    stress_rows[ROWS_GATHER] = rows;
    let cell_rows = min(rows, params.ny);
    let w = workgroups_for((2u * params.nx + 1u) * cell_rows + params.nx * rows);
    stress_dispatch[DISPATCH_GATHER] = w.x;
    stress_dispatch[DISPATCH_GATHER + 1u] = w.y;
    stress_dispatch[DISPATCH_GATHER + 2u] = w.z;
}

// One invocation per face, x-faces first, then one per cell, in the ROWS_GATHER y-face rows and
// the cell rows below them (the whole grid when ROWS_GATHER = ny + 1): pack the face values and
// the εp pairs the parcels interpolate.
@compute @workgroup_size(WG)
fn gather_prepare(@builtin(global_invocation_id) gid: vec3<u32>,
                  @builtin(num_workgroups) nwg: vec3<u32>) {
    let k = linear_index(gid, nwg);
    let y_rows = stress_rows[ROWS_GATHER];
    let rows = min(y_rows, params.ny);
    let nxf = (params.nx + 1u) * rows;
    if (k < nxf) {
        let ij = xface_ij(k);
        textureStore(gather_face_x_out, ij,
                     vec4<f32>(gas_velocity_x[k], pressure_gradient_x(ij.x, ij.y), stress_accel_x[k], 0.0));
        return;
    }
    let ky = k - nxf;
    let nyf = params.nx * y_rows;
    if (ky < nyf) {
        let ij = yface_ij(ky);
        textureStore(gather_face_y_out, ij,
                     vec4<f32>(gas_velocity_y[ky], pressure_gradient_y(ij.x, ij.y), stress_accel_y[ky], 0.0));
        return;
    }
    let c = ky - nyf;
    if (c >= params.nx * rows) {
        return;
    }
    let ij = cell_ij(c);
    let east = cell(min(ij.x + 1u, last_column()), ij.y);
    textureStore(gather_solids_pair_out, ij,
                 vec4<f32>(solids_fraction[c], solids_fraction[east], 0.0, 0.0));
}

// One invocation per SCATTER_RUN consecutive parcels. Each live parcel is advected and, unless it
// left through the outlet, added to the scatter's sums with scatter_run.wgsl's run_add: the next
// step's scatter then only decodes them (GpuBackend::scatter), so the parcels are read once per
// step here instead of once more there (loads are the cost: common.wgsl). The statistics are
// folded per invocation, not one atomic per parcel: that would serialise the cores on one cache
// line and loop over the lanes under its branch.

// What one invocation's parcels add to step_stats.
struct RunStats {
    max_speed_bits: u32,
    non_finite: u32,
    speed_capped: u32,
    removed: u32,
}

@compute @workgroup_size(WG)
fn gather_advect(@builtin(global_invocation_id) gid: vec3<u32>,
                 @builtin(num_workgroups) nwg: vec3<u32>) {
    let parcels = run_parcels(linear_index(gid, nwg));
    var stats = RunStats(0u, 0u, 0u, 0u);
    // With the projection these sums give εp* only (projection_move adds the next step's).
    var state = run_start_sums(storage_params.packing_projection != 0u);
    for (var k = parcels.x; k < parcels.y; k++) {
        if (parcel_alive[k] == 0u) {
            continue;
        }
        let a = advect_parcel(k, &stats);
        if (a.alive) {
            run_add(&state, a.pos, a.vel, a.drag);
        }
    }
    run_finish(&state);
    if (stats.max_speed_bits != 0u) {
        atomicMax(&step_stats[STAT_MAX_PARCEL_SPEED], stats.max_speed_bits);
    }
    if (stats.non_finite != 0u) {
        atomicOr(&step_stats[STAT_NON_FINITE], 1u);
    }
    if (stats.speed_capped != 0u) {
        atomicAdd(&step_stats[STAT_PARCELS_SPEED_CAPPED], stats.speed_capped);
    }
    if (stats.removed != 0u) {
        atomicAdd(&step_stats[STAT_PARCELS_REMOVED], stats.removed);
    }
}

// A parcel after advect_parcel: where it went, and whether it is still in the column.
struct Advected {
    pos: vec2<f32>,
    vel: vec2<f32>,
    drag: f32,
    alive: bool,
}

// One live parcel: gather, implicit drag, move, walls, outlet; folds its statistics into
// `stats` (its new speed into the maximum unless it left through the outlet).
fn advect_parcel(k: u32, stats: ptr<function, RunStats>) -> Advected {
    let nx = params.nx;
    let ny = params.ny;
    let h = params.dy * f32(ny);
    let dt = params.dt;
    let rho = params.particle_density;
    let pos = parcel_pos[k];
    let vel = parcel_vel[k];
    let x = pos.x;
    let y = pos.y;
    // Per-axis weights on the face and centre lattices (the CPU's `interpolate` recomputes them
    // per field; the integers are the same), then the x-face lattice (faces in x, centres in y),
    // the y-face lattice and the cell-centre lattice.
    let x_face = cic_weights(x, params.inv_dx_fixed, FACE_OFFSET, nx + 1u);
    let x_centre = cic_weights(x, params.inv_dx_fixed, CENTRE_OFFSET, nx);
    let y_face = cic_weights(y, params.inv_dy_fixed, FACE_OFFSET, ny + 1u);
    let y_centre = cic_weights(y, params.inv_dy_fixed, CENTRE_OFFSET, ny);
    let lx = lattice(x_face, y_centre);
    let ly = lattice(x_centre, y_face);
    let lc = lattice(x_centre, y_centre);
    let x00 = textureLoad(gather_face_x, vec2<u32>(lx.i0, lx.j0), 0);
    let x10 = textureLoad(gather_face_x, vec2<u32>(lx.i1, lx.j0), 0);
    let x01 = textureLoad(gather_face_x, vec2<u32>(lx.i0, lx.j1), 0);
    let x11 = textureLoad(gather_face_x, vec2<u32>(lx.i1, lx.j1), 0);
    let y00 = textureLoad(gather_face_y, vec2<u32>(ly.i0, ly.j0), 0);
    let y10 = textureLoad(gather_face_y, vec2<u32>(ly.i1, ly.j0), 0);
    let y01 = textureLoad(gather_face_y, vec2<u32>(ly.i0, ly.j1), 0);
    let y11 = textureLoad(gather_face_y, vec2<u32>(ly.i1, ly.j1), 0);
    let ug = bilinear(lx, x00.x, x10.x, x01.x, x11.x);
    let vg = bilinear(ly, y00.x, y10.x, y01.x, y11.x);
    let dpdx = bilinear(lx, x00.y, x10.y, x01.y, x11.y);
    let dpdy = bilinear(ly, y00.y, y10.y, y01.y, y11.y);
    var ax = bilinear(lx, x00.z, x10.z, x01.z, x11.z);
    var ay = bilinear(ly, y00.z, y10.z, y01.z, y11.z);
    let a_mag = sqrt(ax * ax + ay * ay);
    if (a_mag > params.max_stress_accel) {
        let s = params.max_stress_accel / a_mag;
        ax *= s;
        ay *= s;
    }
    // εp at (i1, j) is the pair's second value, except where the CIC weights collapsed both
    // nodes onto one column (i1 = i0 at a wall).
    let e0 = textureLoad(gather_solids_pair, vec2<u32>(lc.i0, lc.j0), 0);
    let e1 = textureLoad(gather_solids_pair, vec2<u32>(lc.i0, lc.j1), 0);
    let one_column = lc.i1 == lc.i0;
    let eps = bilinear(lc, e0.x, select(e0.y, e0.x, one_column), e1.x,
                       select(e1.y, e1.x, one_column));
    let slip = sqrt((ug - vel.x) * (ug - vel.x) + (vg - vel.y) * (vg - vel.y));
    let drag = min(drag_over_solids_fraction(eps, slip, params.gas_density, params.gas_viscosity,
                                             params.particle_diameter),
                   params.max_drag_over_eps);
    // Implicit drag: v' = (v + Δt (D ug + f)) / (1 + Δt D), D = (β/εp)/ρp.
    let d = drag / rho;
    var nvx = (vel.x + dt * (d * ug - dpdx / rho + ax)) / (1.0 + dt * d);
    var nvy = (vel.y + dt * (d * vg - dpdy / rho + params.gravity_y + ay)) / (1.0 + dt * d);
    let speed = sqrt(nvx * nvx + nvy * nvy);
    if (!is_finite(speed)) {
        (*stats).non_finite = 1u;
    }
    if (speed > params.max_parcel_speed) {
        let s = params.max_parcel_speed / speed;
        nvx *= s;
        nvy *= s;
        (*stats).speed_capped += 1u;
    }
    let b = wall_bounce(x + dt * nvx, y + dt * nvy, nvx, nvy);
    // With the projection (packing_projection.wgsl) only the velocity: the parcel moves there.
    // Where this move would leave it goes to the sums, for the projection's εp*.
    if (storage_params.packing_projection != 0u) {
        parcel_vel[k] = vec2<f32>(nvx, nvy);
        parcel_drag[k] = drag;
        return Advected(b.xy, vec2<f32>(nvx, nvy), drag, b.y < h);
    }
    nvx = b.z;
    nvy = b.w;
    parcel_pos[k] = b.xy;
    parcel_vel[k] = b.zw;
    parcel_drag[k] = drag;
    if (b.y >= h) {
        parcel_alive[k] = 0u;
        (*stats).removed += 1u;
        return Advected(b.xy, b.zw, drag, false);
    }
    (*stats).max_speed_bits = max((*stats).max_speed_bits, stat_max_bits(sqrt(nvx * nvx + nvy * nvy)));
    return Advected(b.xy, b.zw, drag, true);
}
