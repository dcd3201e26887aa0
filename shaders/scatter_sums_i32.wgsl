// scatter_sums_i32.wgsl — how scatter.wgsl stores its fixed-point sums where the adapter has no
// 64-bit atomics: ACC_PLANES planes of n_cells i32 counts, one atomicAdd per plane and target
// cell (the CPU's layout, src/step/scatter/cpu.rs). The other variant: scatter_sums_i64.wgsl.
// Composed before scatter_run.wgsl (which defines Run) by src/step/scatter/gpu.rs. Binding 20,
// above every pass file's own, so the passes that add to the sums (scatter, packing_move,
// gather_advect) can compose it.

@group(0) @binding(20) var<storage, read_write> accumulators: array<atomic<i32>>;

// Atomic slots to zero.
fn acc_slots() -> u32 {
    return ACC_PLANES * n_cells();
}

fn acc_zero(k: u32) {
    atomicStore(&accumulators[k], 0);
}

fn add_plane(plane: u32, cells: vec4<u32>, v: vec4<i32>) {
    let n = n_cells();
    for (var t = 0u; t < 4u; t++) {
        if (v[t] != 0) {
            atomicAdd(&accumulators[plane * n + cells[t]], v[t]);
        }
    }
}

// Add a run's counts to its four target cells.
fn flush(cells: vec4<u32>, r: Run) {
    add_plane(ACC_SOLIDS, cells, r.solids);
    add_plane(ACC_MOMENTUM_X, cells, r.momentum_x);
    add_plane(ACC_MOMENTUM_Y, cells, r.momentum_y);
    add_plane(ACC_DRAG, cells, r.drag);
    add_plane(ACC_DRAG_MOMENTUM_X, cells, r.drag_momentum_x);
    add_plane(ACC_DRAG_MOMENTUM_Y, cells, r.drag_momentum_y);
}

// The sum of `plane` in cell c.
fn acc_count(plane: u32, c: u32) -> i32 {
    return atomicLoad(&accumulators[plane * n_cells() + c]);
}
