// statistics.wgsl — one sample of the time averages (SPEC §6, paper eq. 13–15), recorded by the
// host every `statistics.interval` after `statistics.start`; nothing is read back until an
// output. Rust side: gpu.rs. CPU twins: cpu.rs, same names.

@group(0) @binding(1) var<storage, read> solids_fraction: array<f32>;
@group(0) @binding(2) var<storage, read> solids_velocity: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read> pressure: array<f32>;
@group(0) @binding(4) var<storage, read_write> solids_fraction_sum: array<f32>;
@group(0) @binding(5) var<storage, read_write> bubble_count: array<f32>;
@group(0) @binding(6) var<storage, read_write> emulsion_count: array<f32>;
@group(0) @binding(7) var<storage, read_write> emulsion_solids_velocity_y_sum: array<f32>;
@group(0) @binding(8) var<storage, read_write> pressure_sum: array<f32>;
// struct Statistics (src/state.rs): the host writes `threshold` before the sample.
@group(0) @binding(9) var<storage, read_write> statistics: Statistics;

// The bubble indicator C: 1 in the emulsion, 0 inside a bubble.
fn emulsion_indicator(eps: f32, threshold: f32) -> f32 {
    return select(0.0, 1.0, eps >= threshold);
}

// One invocation per cell: add the cell's fields to its sums.
@compute @workgroup_size(WG)
fn statistics_sample(@builtin(global_invocation_id) gid: vec3<u32>,
                     @builtin(num_workgroups) nwg: vec3<u32>) {
    let c = linear_index(gid, nwg);
    if (c >= n_cells()) {
        return;
    }
    let eps = solids_fraction[c];
    let emulsion = emulsion_indicator(eps, statistics.threshold);
    solids_fraction_sum[c] += eps;
    // Every void cell, the freeboard's too; the written bubble probability is the host's count
    // of the detected bubbles' cells (src/postprocess/averages.rs with_bubble_cells).
    bubble_count[c] += 1.0 - emulsion;
    emulsion_count[c] += emulsion;
    emulsion_solids_velocity_y_sum[c] += emulsion * solids_velocity[c].y;
    pressure_sum[c] += pressure[c];
}

// One invocation: this sample's pressure drop into the running mean and variance (Welford), in
// the CPU's order; runs after statistics_sample (which reads the threshold it counts).
@compute @workgroup_size(1)
fn statistics_pressure_drop() {
    var sum = 0.0;
    for (var i = 0u; i < storage_params.nx; i++) {
        let p0 = pressure[cell(i, 0u)];
        var p1 = p0;
        if (storage_params.ny > 1u) {
            p1 = pressure[cell(i, 1u)];
        }
        sum += p0 + 0.5 * (p0 - p1);
    }
    let dp = sum / f32(params.nx);
    statistics.samples += 1u;
    let delta = dp - statistics.pressure_drop_mean;
    statistics.pressure_drop_mean += delta / f32(statistics.samples);
    statistics.pressure_drop_m2 += delta * (dp - statistics.pressure_drop_mean);
    statistics.threshold_sum += statistics.threshold;
}
