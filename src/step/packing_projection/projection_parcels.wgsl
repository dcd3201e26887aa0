// projection_parcels.wgsl — pass 6b on the parcel operator (`numerics.packing_projection_operator
// = "parcels"`, docs/decisions/0022): K from the parcels' block moments, D and the active set,
// each parcel's push −∇Λ and the move (positions only). CPU twin and the equations:
// parcels_cpu.rs (each entry point here is a function there). The CG is the
// pressure's with this operator (projection_parcels_cg.wgsl); Rust side:
// gpu.rs. Composed after packing_projection.wgsl (its bindings, `dense`,
// the sums and their runs).

struct Stencil {
    k: array<f32, 9>,
}

@group(0) @binding(21) var<storage, read_write> projection_stencil: array<Stencil>;
@group(0) @binding(22) var<storage, read_write> projection_on_d: array<u32>;
@group(0) @binding(23) var<storage, read_write> projection_lambda: array<f32>;
@group(0) @binding(24) var<storage, read_write> projection_first_potential: array<f32>;
// MOMENT_PLANES planes of (nx + 1)(ny + 1) blocks: N, Σ wx, Σ wx²/2^15, Σ wy, Σ wy²/2^15.
@group(0) @binding(25) var<storage, read_write> projection_moments: array<atomic<i32>>;
@group(0) @binding(26) var<storage, read_write> projection_start_velocity: array<vec2<f32>>;
// [0]: cells that joined D in the last parcel_join.
@group(0) @binding(27) var<storage, read_write> projection_joined: array<atomic<u32>>;
// The round's CG scalars: parcel_join acts once the CG has stopped (slot 0).
@group(0) @binding(19) var<storage, read> cg: array<CgScalars>;

fn moment_blocks() -> u32 {
    return (params.nx + 1u) * (params.ny + 1u);
}

// One parcel's εp in the cell that holds all of it.
fn parcel_solids_fraction() -> f32 {
    return params.solids_unit * f32(CIC_ONE) * f32(CIC_ONE) * params.solids_decode;
}

fn regularization() -> f32 {
    return 1e-6 * parcel_solids_fraction() / (params.dx * params.dy);
}

// src/physics/packing.rs projection_excess_floor.
fn excess_floor() -> f32 {
    return max(PROJECTION_EXCESS_FLOOR, PROJECTION_EXCESS_COUNTS * params.solids_decode);
}

// parcels_cpu.rs cic_block: (block, weight toward its upper cell).
fn cic_block(pos: f32, inv_h_fixed: f32, n: u32) -> vec2<i32> {
    let q = sat_sub_nonneg(f32_to_i32_sat(floor(pos * inv_h_fixed)), CENTRE_OFFSET);
    let k0 = q >> CIC_BITS;
    return vec2<i32>(clamp(sat_inc(k0), 0, i32(n)), q & (CIC_ONE - 1));
}

// Where the parcel would be moved by Δt v: (x, y, whether it stays in the column).
fn predicted(pos: vec2<f32>, v: vec2<f32>) -> vec3<f32> {
    let b = wall_bounce(pos.x + params.dt * v.x, pos.y + params.dt * v.y, v.x, v.y);
    let h = params.dy * f32(params.ny);
    return vec3<f32>(b.xy, select(0.0, 1.0, b.y < h));
}

// One invocation per moment slot.
@compute @workgroup_size(WG)
fn parcel_moments_clear(@builtin(global_invocation_id) gid: vec3<u32>,
                        @builtin(num_workgroups) nwg: vec3<u32>) {
    let k = linear_index(gid, nwg);
    if (k < MOMENT_PLANES * moment_blocks()) {
        atomicStore(&projection_moments[k], 0);
    }
}

fn add_moments(b: u32, m0: vec4<i32>, m4: i32) {
    let nb = moment_blocks();
    if (m0.x == 0) {
        return;
    }
    atomicAdd(&projection_moments[b], m0.x);
    atomicAdd(&projection_moments[nb + b], m0.y);
    atomicAdd(&projection_moments[2u * nb + b], m0.z);
    atomicAdd(&projection_moments[3u * nb + b], m0.w);
    atomicAdd(&projection_moments[4u * nb + b], m4);
}

// One invocation per SCATTER_RUN consecutive parcels: the moments of the live parcels at their
// predicted positions (consecutive parcels in one block summed first, as the scatter's runs).
@compute @workgroup_size(WG)
fn parcel_moments(@builtin(global_invocation_id) gid: vec3<u32>,
                  @builtin(num_workgroups) nwg: vec3<u32>) {
    let parcels = run_parcels(linear_index(gid, nwg));
    var open = 0u;
    var m0 = vec4<i32>(0);
    var m4 = 0;
    for (var k = parcels.x; k < parcels.y; k++) {
        if (parcel_alive[k] == 0u) {
            continue;
        }
        let at = predicted(parcel_pos[k], parcel_vel[k]);
        if (at.z == 0.0) {
            continue;
        }
        let bx = cic_block(at.x, params.inv_dx_fixed, params.nx);
        let by = cic_block(at.y, params.inv_dy_fixed, params.ny);
        let b = u32(bx.x) + (params.nx + 1u) * u32(by.x);
        if (b != open) {
            add_moments(open, m0, m4);
            open = b;
            m0 = vec4<i32>(0);
            m4 = 0;
        }
        m0 += vec4<i32>(1, bx.y, (bx.y * bx.y) >> CIC_BITS, by.y);
        m4 += (by.y * by.y) >> CIC_BITS;
    }
    add_moments(open, m0, m4);
}

// parcels_cpu.rs block_entry: K's entry between roles ml and ll of block b.
fn block_entry(b: u32, folded_x: bool, folded_y: bool, ml: u32, ll: u32) -> f32 {
    let nb = moment_blocks();
    let unit = 1.0 / f32(CIC_ONE);
    let n = f32(atomicLoad(&projection_moments[b]));
    let s1 = f32(atomicLoad(&projection_moments[nb + b])) * unit;
    let s2 = f32(atomicLoad(&projection_moments[2u * nb + b])) * unit;
    let t1 = f32(atomicLoad(&projection_moments[3u * nb + b])) * unit;
    let t2 = f32(atomicLoad(&projection_moments[4u * nb + b])) * unit;
    var gx = 0.0;
    if (!folded_x) {
        gx = 1.0 / params.dx;
    }
    var gy = 0.0;
    if (!folded_y) {
        gy = 1.0 / params.dy;
    }
    let sx = select(-1.0, 1.0, ml % 2u == ll % 2u);
    let sy = select(-1.0, 1.0, ml / 2u == ll / 2u);
    let x_part = pair(n, t1, t2, ml / 2u, ll / 2u) * sx;
    let y_part = pair(n, s1, s2, ml % 2u, ll % 2u) * sy;
    return parcel_solids_fraction() * (gx * gx * x_part + gy * gy * y_part);
}

fn pair(n: f32, a1: f32, a2: f32, u: u32, v: u32) -> f32 {
    if (u == 0u && v == 0u) {
        return n - 2.0 * a1 + a2;
    }
    if (u == 1u && v == 1u) {
        return a2;
    }
    return a1 - a2;
}

// The cell of role r of block (bx, by) (parcels_cpu.rs block_cells).
fn role_cell(bx: u32, by: u32, r: u32) -> vec2<u32> {
    let a = min(max(bx, 1u) - 1u, params.nx - 1u);
    let b = min(bx, params.nx - 1u);
    let c = min(max(by, 1u) - 1u, params.ny - 1u);
    let d = min(by, params.ny - 1u);
    return vec2<u32>(select(a, b, r % 2u == 1u), select(c, d, r / 2u == 1u));
}

// K's row of cell c, its D, right-hand side, diagonal and λ's start (`parcel_pass`).
fn assemble_cell(c: u32, first: bool) {
    let ij = cell_ij(c);
    var k = array<f32, 9>(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0);
    for (var dy = 0u; dy < 2u; dy++) {
        for (var dx = 0u; dx < 2u; dx++) {
            let bx = ij.x + dx;
            let by = ij.y + dy;
            let b = bx + (params.nx + 1u) * by;
            if (atomicLoad(&projection_moments[b]) == 0) {
                continue;
            }
            let c0 = role_cell(bx, by, 0u);
            let c1 = role_cell(bx, by, 1u);
            let c2 = role_cell(bx, by, 2u);
            let folded_x = c0.x == c1.x;
            let folded_y = c0.y == c2.y;
            for (var ml = 0u; ml < 4u; ml++) {
                if (any(role_cell(bx, by, ml) != ij)) {
                    continue;
                }
                for (var ll = 0u; ll < 4u; ll++) {
                    let o = role_cell(bx, by, ll) + vec2<u32>(1u) - ij;
                    k[o.x + 3u * o.y] += block_entry(b, folded_x, folded_y, ml, ll);
                }
            }
        }
    }
    projection_stencil[c].k = k;
    let on = dense(c) && k[4] > regularization();
    projection_on_d[c] = select(0u, 1u, on);
    if (!on) {
        projection_rhs[c] = 0.0;
        projection_lambda[c] = 0.0;
        return;
    }
    projection_lambda[c] = select(0.0, projection_first_potential[c], first);
}

@compute @workgroup_size(WG)
fn parcel_assemble_first(@builtin(global_invocation_id) gid: vec3<u32>,
                         @builtin(num_workgroups) nwg: vec3<u32>) {
    let c = linear_index(gid, nwg);
    if (c < n_cells()) {
        assemble_cell(c, true);
    }
}

@compute @workgroup_size(WG)
fn parcel_assemble_later(@builtin(global_invocation_id) gid: vec3<u32>,
                         @builtin(num_workgroups) nwg: vec3<u32>) {
    let c = linear_index(gid, nwg);
    if (c < n_cells()) {
        assemble_cell(c, false);
    }
}

// (K λ)_c in stencil order, neighbours outside the grid clamped in (their entries are zero);
// parcels_cpu.rs stencil_row.
fn lambda_row(c: u32) -> f32 {
    let ij = cell_ij(c);
    let im = max(ij.x, 1u) - 1u;
    let ip = min(ij.x + 1u, params.nx - 1u);
    let jm = max(ij.y, 1u) - 1u;
    let jp = min(ij.y + 1u, params.ny - 1u);
    let k = projection_stencil[c].k;
    var s = 0.0;
    s += k[0] * projection_lambda[cell(im, jm)];
    s += k[1] * projection_lambda[cell(ij.x, jm)];
    s += k[2] * projection_lambda[cell(ip, jm)];
    s += k[3] * projection_lambda[cell(im, ij.y)];
    s += k[4] * projection_lambda[c];
    s += k[5] * projection_lambda[cell(ip, ij.y)];
    s += k[6] * projection_lambda[cell(im, jp)];
    s += k[7] * projection_lambda[cell(ij.x, jp)];
    s += k[8] * projection_lambda[cell(ip, jp)];
    return s;
}

fn entry(c: u32, di: i32, dj: i32) -> f32 {
    return projection_stencil[c].k[u32((di + 1) + 3 * (dj + 1))];
}

// parcels_cpu.rs face_conductance: the preconditioner's conductance of the face
// between cells a (west or south) and b.
fn face_conductance(a: u32, b: u32, x_face: bool) -> f32 {
    var own: f32;
    var corners: f32;
    if (x_face) {
        own = entry(a, 1, 0);
        corners = entry(a, 1, 1) + entry(b, -1, 1) + entry(a, 1, -1) + entry(b, -1, -1);
    } else {
        own = entry(a, 0, 1);
        corners = entry(a, 1, 1) + entry(b, 1, -1) + entry(a, -1, 1) + entry(b, -1, -1);
    }
    return max(-own - 0.25 * corners, 0.0);
}

fn on_d(c: u32) -> bool {
    return projection_on_d[c] != 0u;
}

// One invocation per x-face, then per y-face, then per cell (parcels_cpu.rs
// parcel_faces): the preconditioner's five-point system on D and the diagonal, after the
// assembly and after every round that joined cells.
@compute @workgroup_size(WG)
fn parcel_faces(@builtin(global_invocation_id) gid: vec3<u32>,
                @builtin(num_workgroups) nwg: vec3<u32>) {
    let k = linear_index(gid, nwg);
    let nxf = n_xfaces();
    if (k < nxf) {
        let ij = xface_ij(k);
        var coef = 0.0;
        if (ij.x > 0u && ij.x < params.nx) {
            let a = cell(ij.x - 1u, ij.y);
            let b = cell(ij.x, ij.y);
            if (on_d(a) && on_d(b)) {
                coef = face_conductance(a, b, true) * (params.dx * params.dx);
            }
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
            let a = cell(ij.x, ij.y - 1u);
            let b = cell(ij.x, ij.y);
            if (on_d(a) && on_d(b)) {
                coef = face_conductance(a, b, false) * (params.dy * params.dy);
            }
        }
        projection_coef_y[ky] = coef;
        return;
    }
    let c = ky - nyf;
    if (c >= n_cells()) {
        return;
    }
    if (!on_d(c)) {
        projection_diag[c] = 1.0;
        return;
    }
    let ij = cell_ij(c);
    var d = regularization();
    if (ij.x > 0u) {
        d += face_conductance(cell(ij.x - 1u, ij.y), c, true);
    }
    if (ij.x + 1u < params.nx) {
        d += face_conductance(c, cell(ij.x + 1u, ij.y), true);
    }
    if (ij.y > 0u) {
        d += face_conductance(cell(ij.x, ij.y - 1u), c, false);
    }
    if (ij.y + 1u < params.ny) {
        d += face_conductance(c, cell(ij.x, ij.y + 1u), false);
    }
    projection_diag[c] = d;
}

// One invocation per cell after a round's solve: a cell off D that the push fills past εmax
// joins D, held there; counts the joins. The host records it after every batch of the round's
// CG, so it reads the count with the scalars; it acts only once the CG has stopped on a
// non-zero right-hand side (a zero one ends the rounds, as the CPU's).
@compute @workgroup_size(WG)
fn parcel_join(@builtin(global_invocation_id) gid: vec3<u32>,
               @builtin(num_workgroups) nwg: vec3<u32>) {
    let c = linear_index(gid, nwg);
    if (c >= n_cells() || projection_on_d[c] != 0u || cg[0].done == 0u || cg[0].bb == 0.0) {
        return;
    }
    if (!(projection_stencil[c].k[4] > regularization())) {
        return;
    }
    let floor = excess_floor();
    let p = projection_predicted_fraction[c];
    if (p - params.dt * lambda_row(c) > params.packing_limit + floor) {
        projection_on_d[c] = 1u;
        projection_rhs[c] = (p - params.packing_limit - floor) / params.dt;
        atomicAdd(&projection_joined[0], 1u);
    }
}

// After the first pass's rounds: its λ, the next step's start (φ stays the faces').
@compute @workgroup_size(WG)
fn parcel_keep_first(@builtin(global_invocation_id) gid: vec3<u32>,
                     @builtin(num_workgroups) nwg: vec3<u32>) {
    let c = linear_index(gid, nwg);
    if (c < n_cells()) {
        projection_first_potential[c] = projection_lambda[c];
    }
}

fn lam(i: u32, j: u32) -> f32 {
    return projection_lambda[cell(i, j)];
}

// Across a wall's half cell, the interval beside it (parcels_cpu.rs push_at).
fn unfold(a: u32, b: u32, n: u32) -> vec2<u32> {
    if (a != b || n < 2u) {
        return vec2<u32>(a, b);
    }
    if (a == 0u) {
        return vec2<u32>(0u, 1u);
    }
    return vec2<u32>(n - 2u, n - 1u);
}

// −∇Λ at `pos` (m/s), Λ the last pass's λ.
fn push_at(pos: vec2<f32>) -> vec2<f32> {
    let cx = cic_weights(pos.x, params.inv_dx_fixed, CENTRE_OFFSET, params.nx);
    let cy = cic_weights(pos.y, params.inv_dy_fixed, CENTRE_OFFSET, params.ny);
    let s = weight_fraction(cx.wb);
    let t = weight_fraction(cy.wb);
    let ux = unfold(cx.a, cx.b, params.nx);
    let uy = unfold(cy.a, cy.b, params.ny);
    var px = 0.0;
    if (ux.x != ux.y) {
        px = -((1.0 - t) * (lam(ux.y, cy.a) - lam(ux.x, cy.a))
               + t * (lam(ux.y, cy.b) - lam(ux.x, cy.b))) / params.dx;
    }
    var py = 0.0;
    if (uy.x != uy.y) {
        py = -((1.0 - s) * (lam(cx.a, uy.y) - lam(cx.a, uy.x))
               + s * (lam(cx.b, uy.y) - lam(cx.b, uy.x))) / params.dy;
    }
    return vec2<f32>(px, py);
}

// The last pass's push of a parcel at `pos` moving at v: at its predicted position, none where
// it would leave the column.
fn kick(pos: vec2<f32>, v: vec2<f32>) -> vec2<f32> {
    let at = predicted(pos, v);
    if (at.z == 0.0) {
        return vec2<f32>(0.0);
    }
    return push_at(at.xy);
}

// One invocation per parcel, before the first pass: the velocities parcel_move limits against.
@compute @workgroup_size(WG)
fn parcel_start(@builtin(global_invocation_id) gid: vec3<u32>,
                @builtin(num_workgroups) nwg: vec3<u32>) {
    let k = linear_index(gid, nwg);
    if (k < params.n_parcels) {
        projection_start_velocity[k] = parcel_vel[k];
    }
}

// One invocation per SCATTER_RUN consecutive parcels, between passes: each live parcel's
// velocity plus the last push, and, where the move would leave it, added to the cleared sums.
@compute @workgroup_size(WG)
fn parcel_apply(@builtin(global_invocation_id) gid: vec3<u32>,
                @builtin(num_workgroups) nwg: vec3<u32>) {
    let parcels = run_parcels(linear_index(gid, nwg));
    var state = run_start_solids();
    for (var k = parcels.x; k < parcels.y; k++) {
        if (parcel_alive[k] == 0u) {
            continue;
        }
        let pos = parcel_pos[k];
        let vel = parcel_vel[k] + kick(pos, parcel_vel[k]);
        parcel_vel[k] = vel;
        let at = predicted(pos, vel);
        if (at.z != 0.0) {
            run_add(&state, at.xy, vel, parcel_drag[k]);
        }
    }
    run_finish(&state);
}

// One invocation per SCATTER_RUN consecutive parcels: each live parcel moved by Δt (v + the
// last push) and bounced; its velocity the one before the first pass (the faces' w included),
// its sign flipped where the wall bounced it; added to the next step's sums unless it left the
// column.
@compute @workgroup_size(WG)
fn parcel_move(@builtin(global_invocation_id) gid: vec3<u32>,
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
        let moved = parcel_vel[k] + kick(pos, parcel_vel[k]);
        let b = wall_bounce(pos.x + dt * moved.x, pos.y + dt * moved.y, moved.x, moved.y);
        parcel_pos[k] = b.xy;
        if (b.y >= h) {
            parcel_vel[k] = b.zw;
            parcel_alive[k] = 0u;
            removed += 1u;
            continue;
        }
        max_speed_bits = max(max_speed_bits, stat_max_bits(sqrt(b.z * b.z + b.w * b.w)));
        let u = projection_start_velocity[k];
        let sx = select(-1.0, 1.0, b.z == moved.x);
        let sy = select(-1.0, 1.0, b.w == moved.y);
        let v = vec2<f32>(sx * u.x, sy * u.y);
        parcel_vel[k] = v;
        run_add(&state, b.xy, v, parcel_drag[k]);
    }
    run_finish(&state);
    add_move_stats(max_speed_bits, removed);
}
