// gas_predictor.wgsl — pass 3 (SPEC §3.3): predicted face velocities u*, v* with drag implicit in
// ug and no pressure gradient, and the pressure-equation coefficients K = εg² Δt_eff.
// Rust side: gpu.rs. CPU twin: cpu.rs `gas_predictor`.

@group(0) @binding(1) var<storage, read> solids_fraction: array<f32>;
@group(0) @binding(2) var<storage, read> drag_coefficient: array<f32>;
@group(0) @binding(3) var<storage, read> drag_velocity: array<vec2<f32>>;
@group(0) @binding(4) var<storage, read> gas_velocity_x: array<f32>;
@group(0) @binding(5) var<storage, read> gas_velocity_y: array<f32>;
@group(0) @binding(6) var<storage, read_write> gas_predicted_x: array<f32>;
@group(0) @binding(7) var<storage, read_write> gas_predicted_y: array<f32>;
@group(0) @binding(8) var<storage, read_write> pressure_coef_x: array<f32>;
@group(0) @binding(9) var<storage, read_write> pressure_coef_y: array<f32>;

// First-order upwind convective derivative a dq/dx along a direction with advecting velocity a.
fn upwind(a: f32, q_minus: f32, q: f32, q_plus: f32, h: f32) -> f32 {
    if (a > 0.0) {
        return a * (q - q_minus) / h;
    }
    return a * (q_plus - q) / h;
}

// The van Leer limited increment psi(r) d_down, r = d_up / d_down, without forming r.
fn van_leer_slope(d_up: f32, d_down: f32) -> f32 {
    let denominator = abs(d_up) + abs(d_down);
    if (denominator > 0.0) {
        return (d_up * abs(d_down) + abs(d_up) * d_down) / denominator;
    }
    return 0.0;
}

// Second-order TVD (MUSCL, van Leer) convective derivative; a missing second neighbour is
// passed as the first one (first order at that half-node).
fn van_leer(a: f32, q_minus2: f32, q_minus: f32, q: f32, q_plus: f32, q_plus2: f32,
            h: f32) -> f32 {
    if (a > 0.0) {
        let q_face_plus = q + 0.5 * van_leer_slope(q - q_minus, q_plus - q);
        let q_face_minus = q_minus + 0.5 * van_leer_slope(q_minus - q_minus2, q - q_minus);
        return a * (q_face_plus - q_face_minus) / h;
    }
    let q_face_plus = q_plus - 0.5 * van_leer_slope(q_plus2 - q_plus, q_plus - q);
    let q_face_minus = q - 0.5 * van_leer_slope(q_plus - q, q - q_minus);
    return a * (q_face_plus - q_face_minus) / h;
}

// The convective derivative of the case's scheme (params.gas_convection).
fn convective_derivative(scheme: u32, a: f32, q_minus2: f32, q_minus: f32, q: f32,
                         q_plus: f32, q_plus2: f32, h: f32) -> f32 {
    if (scheme == CONVECTION_VAN_LEER) {
        return van_leer(a, q_minus2, q_minus, q, q_plus, q_plus2, h);
    }
    return upwind(a, q_minus, q, q_plus, h);
}

// u at x-face (i, j) with ghosts: no-slip at the distributor, zero gradient at the outlet.
fn u_at(i: u32, j: i32) -> f32 {
    if (j < 0) {
        return -gas_velocity_x[xface(i, 0u)];
    }
    if (u32(j) > last_row()) {
        return gas_velocity_x[xface(i, last_row())];
    }
    return gas_velocity_x[xface(i, u32(j))];
}

// v at y-face (i, j) with no-slip ghosts at the side walls.
fn v_at(i: i32, j: u32) -> f32 {
    if (i < 0) {
        return -gas_velocity_y[yface(0u, j)];
    }
    if (u32(i) > last_column()) {
        return -gas_velocity_y[yface(last_column(), j)];
    }
    return gas_velocity_y[yface(u32(i), j)];
}

// v at y-face (i, j) as lateral convection sees it: zero gradient beyond the side walls (no gas
// comes through a wall; the CPU twin `v_convected_at` says why).
fn v_convected_at(i: i32, j: u32) -> f32 {
    return gas_velocity_y[yface(u32(clamp(i, 0, i32(last_column()))), j)];
}

// Drag coefficient and drag-weighted parcel velocity (component `comp`) averaged on a face.
fn face_drag(a: u32, b: u32, comp: u32) -> vec2<f32> {
    let beta = 0.5 * (drag_coefficient[a] + drag_coefficient[b]);
    let beta_v = 0.5 * (drag_coefficient[a] * drag_velocity[a][comp]
        + drag_coefficient[b] * drag_velocity[b][comp]);
    return vec2<f32>(beta, beta_v);
}

// One invocation per face: x-faces first (n_xfaces), then y-faces.
@compute @workgroup_size(WG)
fn gas_predictor(@builtin(global_invocation_id) gid: vec3<u32>,
                 @builtin(num_workgroups) nwg: vec3<u32>) {
    let k = linear_index(gid, nwg);
    let nxf = n_xfaces();
    let rho = params.gas_density;
    let mu = params.gas_viscosity;
    let dt = params.dt;
    let dx = params.dx;
    let dy = params.dy;
    if (k < nxf) {
        let ij = xface_ij(k);
        let i = ij.x;
        let j = ij.y;
        if (xface_on_side_wall(i)) {
            gas_predicted_x[k] = 0.0;
            pressure_coef_x[k] = 0.0;
            return;
        }
        let a = cell(i - 1u, j);
        let b = cell(i, j);
        let eg = face_gas_fraction(solids_fraction[a], solids_fraction[b]);
        let drag = face_drag(a, b, 0u);
        let uc = gas_velocity_x[k];
        let vc = 0.25 * (gas_velocity_y[yface(i - 1u, j)] + gas_velocity_y[yface(i, j)]
            + gas_velocity_y[yface(i - 1u, j + 1u)] + gas_velocity_y[yface(i, j + 1u)]);
        let uw = gas_velocity_x[xface(i - 1u, j)];
        let ue = gas_velocity_x[xface(i + 1u, j)];
        let us = u_at(i, i32(j) - 1);
        let un = u_at(i, i32(j) + 1);
        // Second neighbours (van Leer): none beyond a side wall (the first stands in); in y,
        // u_at's ghosts (CPU twin's comment).
        var uww = uw;
        if (i >= 2u) {
            uww = gas_velocity_x[xface(i - 2u, j)];
        }
        var uee = ue;
        if (i + 2u <= params.nx) {
            uee = gas_velocity_x[xface(i + 2u, j)];
        }
        let uss = u_at(i, i32(j) - 2);
        let unn = u_at(i, i32(j) + 2);
        let scheme = storage_params.gas_convection;
        let conv = convective_derivative(scheme, uc, uww, uw, uc, ue, uee, dx)
            + convective_derivative(scheme, vc, uss, us, uc, un, unn, dy);
        let lap = (ue - 2.0 * uc + uw) / (dx * dx) + (un - 2.0 * uc + us) / (dy * dy);
        let inertia = eg * rho / dt;
        let dt_eff = 1.0 / (inertia + drag.x);
        gas_predicted_x[k] = (inertia * uc - eg * rho * conv + eg * mu * lap + drag.y) * dt_eff;
        pressure_coef_x[k] = eg * eg * dt_eff;
        return;
    }
    let ky = k - nxf;
    if (ky >= n_yfaces()) {
        return;
    }
    let ij = yface_ij(ky);
    let i = ij.x;
    let j = ij.y;
    if (j == 0u) {
        // Inlet (or closed bottom): the superficial flux εg v is prescribed.
        let x0 = f32(i) * dx;
        let eg = gas_fraction(solids_fraction[cell(i, 0u)]);
        gas_predicted_y[ky] = inflow_at(x0, x0 + dx) / eg;
        pressure_coef_y[ky] = 0.0;
        return;
    }
    let top = yface_is_outlet(j);
    let a = cell(i, j - 1u);
    var b = a;
    if (!top) {
        b = cell(i, j);
    }
    let eg = face_gas_fraction(solids_fraction[a], solids_fraction[b]);
    let drag = face_drag(a, b, 1u);
    let vc = gas_velocity_y[ky];
    var uc: f32;
    if (top) {
        uc = 0.5 * (gas_velocity_x[xface(i, j - 1u)] + gas_velocity_x[xface(i + 1u, j - 1u)]);
    } else {
        uc = 0.25 * (gas_velocity_x[xface(i, j - 1u)] + gas_velocity_x[xface(i + 1u, j - 1u)]
            + gas_velocity_x[xface(i, j)] + gas_velocity_x[xface(i + 1u, j)]);
    }
    let vs = gas_velocity_y[yface(i, j - 1u)];
    var vn = vc;
    if (!top) {
        vn = gas_velocity_y[yface(i, j + 1u)];
    }
    let vw = v_at(i32(i) - 1, j);
    let ve = v_at(i32(i) + 1, j);
    // Second neighbours in y (van Leer): none below the inlet face (the first stands in); zero
    // gradient above the outlet (CPU twin's comment). Lateral convection: v_convected_at.
    var vss = vs;
    if (j >= 2u) {
        vss = gas_velocity_y[yface(i, j - 2u)];
    }
    var vnn = vn;
    if (j + 2u <= params.ny) {
        vnn = gas_velocity_y[yface(i, j + 2u)];
    }
    let scheme = storage_params.gas_convection;
    let conv = convective_derivative(scheme, uc, v_convected_at(i32(i) - 2, j),
        v_convected_at(i32(i) - 1, j), vc, v_convected_at(i32(i) + 1, j),
        v_convected_at(i32(i) + 2, j), dx)
        + convective_derivative(scheme, vc, vss, vs, vc, vn, vnn, dy);
    let lap = (ve - 2.0 * vc + vw) / (dx * dx) + (vn - 2.0 * vc + vs) / (dy * dy);
    let inertia = eg * rho / dt;
    let dt_eff = 1.0 / (inertia + drag.x);
    gas_predicted_y[ky] = (inertia * vc - eg * rho * conv + eg * mu * lap
        + eg * rho * params.gravity_y + drag.y) * dt_eff;
    pressure_coef_y[ky] = eg * eg * dt_eff;
}
