// scatter_sums_i64.wgsl — how scatter.wgsl stores its fixed-point sums where the adapter has
// 64-bit atomics: the ACC_PLANES planes in pairs (planes 2P and 2P + 1), one i64 per pair and
// cell holding s₂P₊₁ · 2³² + s₂P, so a run costs half the atomics of scatter_sums_i32.wgsl.
// Adding such i64s is exact: the low 32 bits are Σ s₂P mod 2³², the high ones Σ s₂P₊₁ less the
// borrow of a negative low sum; since every plane's sum fits in an i32 (the fixed-point scales
// are chosen so), acc_count recovers both exactly. The host converts with
// src/step/scatter/gpu.rs pack_accumulators / unpack_accumulators (same algebra, unit-tested).
// Composed before scatter_run.wgsl (which defines Run) by src/step/scatter/gpu.rs. Binding 20,
// above every pass file's own, so the passes that add to the sums (scatter, packing_move,
// gather_advect) can compose it.

@group(0) @binding(20) var<storage, read_write> accumulators: array<atomic<i64>>;

// Atomic slots to zero.
fn acc_slots() -> u32 {
    return (ACC_PLANES / 2u) * n_cells();
}

fn acc_zero(k: u32) {
    atomicStore(&accumulators[k], 0li);
}

// Planes 2·pair (lo) and 2·pair + 1 (hi) of the four targets in one atomic each.
fn add_pair(pair: u32, cells: vec4<u32>, lo: vec4<i32>, hi: vec4<i32>) {
    let n = n_cells();
    for (var t = 0u; t < 4u; t++) {
        if (lo[t] != 0 || hi[t] != 0) {
            atomicAdd(&accumulators[pair * n + cells[t]], (i64(hi[t]) << 32u) + i64(lo[t]));
        }
    }
}

// Add a run's counts to its four target cells (pairs in plane order: ACC_SOLIDS with
// ACC_MOMENTUM_X, ACC_MOMENTUM_Y with ACC_DRAG, ACC_DRAG_MOMENTUM_X with ACC_DRAG_MOMENTUM_Y).
fn flush(cells: vec4<u32>, r: Run) {
    add_pair(0u, cells, r.solids, r.momentum_x);
    add_pair(1u, cells, r.momentum_y, r.drag);
    add_pair(2u, cells, r.drag_momentum_x, r.drag_momentum_y);
}

// The sum of `plane` in cell c.
fn acc_count(plane: u32, c: u32) -> i32 {
    let v = atomicLoad(&accumulators[(plane / 2u) * n_cells() + c]);
    let lo = (v << 32u) >> 32u;
    if (plane % 2u == 0u) {
        return i32(lo);
    }
    return i32((v - lo) >> 32u);
}
