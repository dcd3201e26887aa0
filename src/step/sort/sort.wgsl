// sort.wgsl — `sort_parcels`: counting sort of the parcels by the cell of their CIC base node
// (dead parcels last), so that parcels that deposit into the same cells sit next to each other
// and the run-length scatter (scatter.wgsl) flushes its sums rarely.
// Rust side: gpu.rs. CPU twin: cpu.rs `sort_parcels` (stable; here the order
// within one cell follows atomic order, which changes no result).
//
// sort_clear (one per bin) → sort_count (one per parcel: key, histogram) → sort_scan (one
// workgroup: exclusive prefix sum of the histogram, in place) → sort_scatter (one per parcel:
// slot = atomicAdd(start of its bin), copy into the *_sorted buffers) → sort_copy_back (one per
// parcel: the sorted arrays back over the parcel arrays).

@group(0) @binding(1) var<storage, read_write> parcel_pos: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read_write> parcel_vel: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read_write> parcel_drag: array<f32>;
@group(0) @binding(4) var<storage, read_write> parcel_alive: array<u32>;
@group(0) @binding(5) var<storage, read_write> parcel_key: array<u32>;
// n_cells + 1 bins (the last for dead parcels).
@group(0) @binding(6) var<storage, read_write> sort_counts: array<atomic<u32>>;
@group(0) @binding(7) var<storage, read_write> parcel_pos_sorted: array<vec2<f32>>;
@group(0) @binding(8) var<storage, read_write> parcel_vel_sorted: array<vec2<f32>>;
@group(0) @binding(9) var<storage, read_write> parcel_drag_sorted: array<f32>;
@group(0) @binding(10) var<storage, read_write> parcel_alive_sorted: array<u32>;

@compute @workgroup_size(WG)
fn sort_clear(@builtin(global_invocation_id) gid: vec3<u32>,
              @builtin(num_workgroups) nwg: vec3<u32>) {
    let b = linear_index(gid, nwg);
    if (b <= n_cells()) {
        atomicStore(&sort_counts[b], 0u);
    }
}

// cpu.rs parcel_sort_key.
@compute @workgroup_size(WG)
fn sort_count(@builtin(global_invocation_id) gid: vec3<u32>,
              @builtin(num_workgroups) nwg: vec3<u32>) {
    let k = linear_index(gid, nwg);
    if (k >= params.n_parcels) {
        return;
    }
    var key = n_cells();
    if (parcel_alive[k] != 0u) {
        let pos = parcel_pos[k];
        let cx = cic_weights(pos.x, params.inv_dx_fixed, CENTRE_OFFSET, params.nx);
        let cy = cic_weights(pos.y, params.inv_dy_fixed, CENTRE_OFFSET, params.ny);
        key = cell(cx.a, cy.a);
    }
    parcel_key[k] = key;
    atomicAdd(&sort_counts[key], 1u);
}

var<workgroup> chunk_total: array<u32, WG>;

// One workgroup: exclusive prefix sum of the n_cells + 1 bin counts, in place. Each invocation
// owns a contiguous chunk of bins; invocation 0 scans the WG chunk totals.
@compute @workgroup_size(WG)
fn sort_scan(@builtin(local_invocation_index) lid: u32) {
    let bins = n_cells() + 1u;
    let chunk = (bins + WG - 1u) / WG;
    let start = min(lid * chunk, bins);
    let end = min(start + chunk, bins);
    var s = 0u;
    for (var b = start; b < end; b++) {
        s += atomicLoad(&sort_counts[b]);
    }
    chunk_total[lid] = s;
    workgroupBarrier();
    if (lid == 0u) {
        var run = 0u;
        for (var k = 0u; k < WG; k++) {
            let v = chunk_total[k];
            chunk_total[k] = run;
            run += v;
        }
    }
    workgroupBarrier();
    var offset = chunk_total[lid];
    for (var b = start; b < end; b++) {
        let v = atomicLoad(&sort_counts[b]);
        atomicStore(&sort_counts[b], offset);
        offset += v;
    }
}

@compute @workgroup_size(WG)
fn sort_scatter(@builtin(global_invocation_id) gid: vec3<u32>,
                @builtin(num_workgroups) nwg: vec3<u32>) {
    let k = linear_index(gid, nwg);
    if (k >= params.n_parcels) {
        return;
    }
    let slot = atomicAdd(&sort_counts[parcel_key[k]], 1u);
    parcel_pos_sorted[slot] = parcel_pos[k];
    parcel_vel_sorted[slot] = parcel_vel[k];
    parcel_drag_sorted[slot] = parcel_drag[k];
    parcel_alive_sorted[slot] = parcel_alive[k];
}

@compute @workgroup_size(WG)
fn sort_copy_back(@builtin(global_invocation_id) gid: vec3<u32>,
                  @builtin(num_workgroups) nwg: vec3<u32>) {
    let k = linear_index(gid, nwg);
    if (k >= params.n_parcels) {
        return;
    }
    parcel_pos[k] = parcel_pos_sorted[k];
    parcel_vel[k] = parcel_vel_sorted[k];
    parcel_drag[k] = parcel_drag_sorted[k];
    parcel_alive[k] = parcel_alive_sorted[k];
}
