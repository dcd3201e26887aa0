// pressure_assemble.wgsl — pass 4a (SPEC §3.3): right-hand side b = −(∇·(εg u*) + ∂εg/∂t) and
// the diagonal of the pressure matrix, (A p)_P = Σ_faces K_f (p_P − p_nb)/h², the outlet face
// (p = 0 half a cell above the top centres) contributing 2 K p_P / dy². Then the CG's start:
// p extrapolated in time, p + (Δt/Δt_prev)(p − p_prev), with pressure_previous keeping p.
// Rust side: gpu.rs. CPU twin: cpu.rs `pressure_assemble`.

@group(0) @binding(1) var<storage, read> solids_fraction: array<f32>;
@group(0) @binding(2) var<storage, read> solids_fraction_prev: array<f32>;
@group(0) @binding(3) var<storage, read> gas_predicted_x: array<f32>;
@group(0) @binding(4) var<storage, read> gas_predicted_y: array<f32>;
@group(0) @binding(5) var<storage, read> pressure_coef_x: array<f32>;
@group(0) @binding(6) var<storage, read> pressure_coef_y: array<f32>;
@group(0) @binding(7) var<storage, read_write> pressure_rhs: array<f32>;
@group(0) @binding(8) var<storage, read_write> pressure_diag: array<f32>;
@group(0) @binding(9) var<storage, read_write> pressure: array<f32>;
@group(0) @binding(10) var<storage, read_write> pressure_previous: array<f32>;

// Gas flux εg u* through x-face (ii, j); walls carry none.
fn flux_x(ii: u32, j: u32) -> f32 {
    if (xface_on_side_wall(ii)) {
        return 0.0;
    }
    let eg = face_gas_fraction(solids_fraction[cell(ii - 1u, j)], solids_fraction[cell(ii, j)]);
    return eg * gas_predicted_x[xface(ii, j)];
}

// Gas flux εg v* through y-face (i, jj): the inlet and outlet use the adjacent cell's εg.
fn flux_y(i: u32, jj: u32) -> f32 {
    var eg: f32;
    if (jj == 0u) {
        eg = gas_fraction(solids_fraction[cell(i, 0u)]);
    } else if (yface_is_outlet(jj)) {
        eg = gas_fraction(solids_fraction[cell(i, last_row())]);
    } else {
        eg = face_gas_fraction(solids_fraction[cell(i, jj - 1u)], solids_fraction[cell(i, jj)]);
    }
    return eg * gas_predicted_y[yface(i, jj)];
}

// One invocation per cell.
@compute @workgroup_size(WG)
fn pressure_assemble(@builtin(global_invocation_id) gid: vec3<u32>,
                     @builtin(num_workgroups) nwg: vec3<u32>) {
    let c = linear_index(gid, nwg);
    if (c >= n_cells()) {
        return;
    }
    let ij = cell_ij(c);
    let i = ij.x;
    let j = ij.y;
    let div = (flux_x(i + 1u, j) - flux_x(i, j)) / params.dx
        + (flux_y(i, j + 1u) - flux_y(i, j)) / params.dy;
    // ∂εg/∂t = −∂εp/∂t, lagged one step.
    let d_eg_dt = -(solids_fraction[c] - solids_fraction_prev[c]) / params.dt_prev;
    pressure_rhs[c] = -(div + d_eg_dt);
    let kx = pressure_coef_x[xface(i, j)] + pressure_coef_x[xface(i + 1u, j)];
    var top = 1.0;
    if (j == last_row()) {
        top = 2.0;
    }
    let ky = pressure_coef_y[yface(i, j)] + top * pressure_coef_y[yface(i, j + 1u)];
    pressure_diag[c] = kx / (params.dx * params.dx) + ky / (params.dy * params.dy);
    // cpu.rs extrapolation_ratio, extrapolated_pressure.
    var ratio = 0.0;
    if (storage_params.dt_prev > 0.0) {
        ratio = params.dt / params.dt_prev;
    }
    let now = pressure[c];
    pressure[c] = now + ratio * (now - pressure_previous[c]);
    pressure_previous[c] = now;
}
