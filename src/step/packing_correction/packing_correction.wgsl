// packing_correction.wgsl — pass 1b/1c (SPEC §3.3): the implicit packing correction, after the
// scatter. packing_assemble builds εp* + Σ_f (Δt D_f/h²)(εp*_P − εp*_nb) = εp with
// D = Δt τ′(εp)/ρp (solved by the pressure's CG on the packing_* buffers,
// gpu.rs); packing_velocity turns the solution into the face velocity
// u_c = −D ∇εp* / εp*_f (carried onto the distributor where it supports); packing_move
// (packing_move.wgsl) moves every parcel by it and scatters it again. CPU twins:
// cpu.rs (the passes) and src/packing.rs (the rules and their constants).

@group(0) @binding(1) var<storage, read_write> solids_fraction: array<f32>;
@group(0) @binding(2) var<storage, read> solids_fraction_prev: array<f32>;
@group(0) @binding(3) var<storage, read_write> packing_stiffness: array<f32>;
@group(0) @binding(4) var<storage, read_write> packing_coef_x: array<f32>;
@group(0) @binding(5) var<storage, read_write> packing_coef_y: array<f32>;
@group(0) @binding(6) var<storage, read_write> packing_diag: array<f32>;
@group(0) @binding(7) var<storage, read_write> packing_rhs: array<f32>;
@group(0) @binding(8) var<storage, read_write> packing_fraction: array<f32>;
@group(0) @binding(9) var<storage, read_write> packing_velocity_x: array<f32>;
@group(0) @binding(10) var<storage, read_write> packing_velocity_y: array<f32>;
// u_c per face again, as the textures packing_move.wgsl fetches (it says why); the buffers are
// what the CPU twin and the downloads compare.
@group(0) @binding(11) var packing_face_x_out: texture_storage_2d<rgba32float, write>;
@group(0) @binding(12) var packing_face_y_out: texture_storage_2d<rgba32float, write>;

// τ′/ρp of a cell (m²/s²), zero where it exerts no stress (packing_stiffness_over_density).
fn packing_stiffness_over_density(eps: f32) -> f32 {
    if (eps <= params.stress_min_solids_fraction) {
        return 0.0;
    }
    return packing_stress_stiffness(eps) / params.particle_density;
}

// Δt D_f = Δt²/ρp times the secant of the packing stress between the two cells, the tangent at
// the mean where they differ by less than SECANT_MIN_DIFFERENCE (src/packing.rs).
fn packing_face_coefficient(eps_a: f32, eps_b: f32) -> f32 {
    if (max(eps_a, eps_b) <= params.stress_min_solids_fraction) {
        return 0.0;
    }
    let d = eps_b - eps_a;
    var slope: f32;
    if (abs(d) > SECANT_MIN_DIFFERENCE) {
        slope = (implicit_packing_stress(eps_b) - implicit_packing_stress(eps_a)) / d;
    } else {
        slope = packing_stress_stiffness(0.5 * (eps_a + eps_b));
    }
    return params.dt * params.dt * max(slope, 0.0) / params.particle_density;
}

// The free surface of a packed layer: dense past εmax, empty below FREE_SURFACE_EMPTY of it, the
// cell beyond the dense one at least LAYER_FRACTION of it (packed_layer_free_surface).
fn packed_layer_free_surface(dense: f32, empty: f32, beyond: f32) -> bool {
    return dense > params.packing_limit && empty < FREE_SURFACE_EMPTY * dense
        && beyond >= LAYER_FRACTION * dense;
}

// packing_face_coefficient_between: a_beyond / b_beyond are the cells across a and b from the
// face (the dense value itself at a wall); zero on the free surface of a packed layer.
fn packing_face_coefficient_between(a_beyond: f32, eps_a: f32, eps_b: f32, b_beyond: f32) -> f32 {
    var free: bool;
    if (eps_a > eps_b) {
        free = packed_layer_free_surface(eps_a, eps_b, a_beyond);
    } else {
        free = packed_layer_free_surface(eps_b, eps_a, b_beyond);
    }
    if (free) {
        return 0.0;
    }
    return packing_face_coefficient(eps_a, eps_b);
}

fn stiffness_at(i: u32, j: u32) -> f32 {
    return packing_stiffness_over_density(solids_fraction[cell(i, j)]);
}

// The coefficients of x-face (i, j) and y-face (i, j), zero on walls, distributor and outlet.
fn coef_x_at(i: u32, j: u32) -> f32 {
    if (xface_on_side_wall(i)) {
        return 0.0;
    }
    let a = solids_fraction[cell(i - 1u, j)];
    let b = solids_fraction[cell(i, j)];
    var a_beyond = a;
    if (i >= 2u) {
        a_beyond = solids_fraction[cell(i - 2u, j)];
    }
    var b_beyond = b;
    if (i + 1u < params.nx) {
        b_beyond = solids_fraction[cell(i + 1u, j)];
    }
    return packing_face_coefficient_between(a_beyond, a, b, b_beyond);
}

fn coef_y_at(i: u32, j: u32) -> f32 {
    if (j == 0u || yface_is_outlet(j)) {
        return 0.0;
    }
    let a = solids_fraction[cell(i, j - 1u)];
    let b = solids_fraction[cell(i, j)];
    var a_beyond = a;
    if (j >= 2u) {
        a_beyond = solids_fraction[cell(i, j - 2u)];
    }
    var b_beyond = b;
    if (j + 1u < params.ny) {
        b_beyond = solids_fraction[cell(i, j + 1u)];
    }
    return packing_face_coefficient_between(a_beyond, a, b, b_beyond);
}

// One invocation per cell: τ′/ρp, its west and south face coefficients (the east and north ones
// of the last column and row too), its diagonal (from the four coefficients, recomputed here so
// no invocation reads another's writes), right-hand side and warm start.
@compute @workgroup_size(WG)
fn packing_assemble(@builtin(global_invocation_id) gid: vec3<u32>,
                    @builtin(num_workgroups) nwg: vec3<u32>) {
    let c = linear_index(gid, nwg);
    if (c >= n_cells()) {
        return;
    }
    let ij = cell_ij(c);
    let i = ij.x;
    let j = ij.y;
    let west = coef_x_at(i, j);
    let east = coef_x_at(i + 1u, j);
    let south = coef_y_at(i, j);
    let north = coef_y_at(i, j + 1u);
    packing_stiffness[c] = stiffness_at(i, j);
    packing_coef_x[xface(i, j)] = west;
    packing_coef_y[yface(i, j)] = south;
    if (i == last_column()) {
        packing_coef_x[xface(i + 1u, j)] = east;
    }
    if (j == last_row()) {
        packing_coef_y[yface(i, j + 1u)] = north;
    }
    let kx = west + east;
    let ky = south + north;
    packing_diag[c] = 1.0 + kx * (1.0 / (params.dx * params.dx)) + ky * (1.0 / (params.dy * params.dy));
    packing_rhs[c] = solids_fraction[c];
    packing_fraction[c] = solids_fraction[c];
}

// u_c at one face from cell a to cell b (m/s; src/packing.rs packing_face_velocity).
fn packing_face_velocity(coef: f32, eps_a: f32, eps_b: f32, h: f32) -> f32 {
    let eps_face = 0.5 * (eps_a + eps_b);
    if (coef == 0.0 || eps_face <= params.stress_min_solids_fraction) {
        return 0.0;
    }
    return -coef * ((eps_b - eps_a) / h) / (params.dt * eps_face);
}

// What parcels see on a distributor face: the first interior face's u_c where it points away
// from it (away = +1), zero where it points into it (packing_wall_velocity).
fn packing_wall_velocity(u_interior: f32, away: f32) -> f32 {
    if (u_interior * away > 0.0) {
        return u_interior;
    }
    return 0.0;
}

// u_c of interior x-face (i, j) (0 < i < nx) and interior y-face (i, j) (0 < j < ny).
fn interior_velocity_x(i: u32, j: u32) -> f32 {
    let a = cell(i - 1u, j);
    let b = cell(i, j);
    return packing_face_velocity(packing_coef_x[xface(i, j)], packing_fraction[a], packing_fraction[b],
                                 params.dx);
}

fn interior_velocity_y(i: u32, j: u32) -> f32 {
    let a = cell(i, j - 1u);
    let b = cell(i, j);
    return packing_face_velocity(packing_coef_y[yface(i, j)], packing_fraction[a], packing_fraction[b],
                                 params.dy);
}

// One invocation per face: x-faces first (n_xfaces), then y-faces; a distributor face recomputes
// the face above it (no invocation reads another's writes), side walls and the outlet get zero. The first n_cells invocations also put εp_prev back into εp, so the scatter after
// the move keeps εp_prev at the last step's final εp (∂εg/∂t spans the whole step).
@compute @workgroup_size(WG)
fn packing_velocity(@builtin(global_invocation_id) gid: vec3<u32>,
                    @builtin(num_workgroups) nwg: vec3<u32>) {
    let k = linear_index(gid, nwg);
    if (k < n_cells()) {
        solids_fraction[k] = solids_fraction_prev[k];
    }
    let nxf = n_xfaces();
    if (k < nxf) {
        let ij = xface_ij(k);
        var u = 0.0;
        if (!xface_on_side_wall(ij.x)) {
            u = interior_velocity_x(ij.x, ij.y);
        }
        packing_velocity_x[k] = u;
        textureStore(packing_face_x_out, ij, vec4<f32>(u, 0.0, 0.0, 0.0));
        return;
    }
    let ky = k - nxf;
    if (ky >= n_yfaces()) {
        return;
    }
    let ij = yface_ij(ky);
    var u = 0.0;
    if (ij.y != 0u && !yface_is_outlet(ij.y)) {
        u = interior_velocity_y(ij.x, ij.y);
    } else if (ij.y == 0u && storage_params.ny > 1u) {
        u = packing_wall_velocity(interior_velocity_y(ij.x, 1u), 1.0);
    }
    packing_velocity_y[ky] = u;
    textureStore(packing_face_y_out, ij, vec4<f32>(u, 0.0, 0.0, 0.0));
}
