// correct.wgsl — pass 5 (SPEC §3.3): u = u* − (K/εg) ∂p/∂n at every face that is not a wall or
// the inlet, and the largest gas speed. Rust side: gpu.rs. CPU twin:
// cpu.rs `correct`. Composed as common.wgsl + pressure_gradient.wgsl + this file.

@group(0) @binding(1) var<storage, read> solids_fraction: array<f32>;
@group(0) @binding(2) var<storage, read> gas_predicted_x: array<f32>;
@group(0) @binding(3) var<storage, read> gas_predicted_y: array<f32>;
@group(0) @binding(4) var<storage, read> pressure_coef_x: array<f32>;
@group(0) @binding(5) var<storage, read> pressure_coef_y: array<f32>;
@group(0) @binding(6) var<storage, read> pressure: array<f32>;
@group(0) @binding(7) var<storage, read_write> gas_velocity_x: array<f32>;
@group(0) @binding(8) var<storage, read_write> gas_velocity_y: array<f32>;
@group(0) @binding(9) var<storage, read_write> step_stats: array<atomic<u32>>;

// One invocation per face: x-faces first (n_xfaces), then y-faces.
@compute @workgroup_size(WG)
fn correct(@builtin(global_invocation_id) gid: vec3<u32>,
           @builtin(num_workgroups) nwg: vec3<u32>) {
    let k = linear_index(gid, nwg);
    let nxf = n_xfaces();
    var speed: f32;
    if (k < nxf) {
        let ij = xface_ij(k);
        let i = ij.x;
        let j = ij.y;
        var u = gas_predicted_x[k];
        if (!xface_on_side_wall(i)) {
            let eg = face_gas_fraction(solids_fraction[cell(i - 1u, j)], solids_fraction[cell(i, j)]);
            u -= pressure_coef_x[k] / eg * pressure_gradient_x(i, j);
        }
        gas_velocity_x[k] = u;
        speed = abs(u);
    } else {
        let ky = k - nxf;
        if (ky >= n_yfaces()) {
            return;
        }
        let ij = yface_ij(ky);
        let i = ij.x;
        let j = ij.y;
        var v = gas_predicted_y[ky];
        if (j > 0u) {
            var eg: f32;
            if (yface_is_outlet(j)) {
                eg = gas_fraction(solids_fraction[cell(i, j - 1u)]);
            } else {
                eg = face_gas_fraction(solids_fraction[cell(i, j - 1u)], solids_fraction[cell(i, j)]);
            }
            v -= pressure_coef_y[ky] / eg * pressure_gradient_y(i, j);
        }
        gas_velocity_y[ky] = v;
        speed = abs(v);
    }
    // Read first: a plain load leaves the shared line alone (see stress.wgsl stat_max).
    let bits = stat_max_bits(speed);
    if (bits > atomicLoad(&step_stats[STAT_MAX_GAS_SPEED])) {
        atomicMax(&step_stats[STAT_MAX_GAS_SPEED], bits);
    }
}
