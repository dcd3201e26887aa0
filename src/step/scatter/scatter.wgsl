// scatter.wgsl — pass 1 (SPEC §3.3): parcels → fixed-point cell sums → εp, v̄p, β, drag velocity.
// Rust side: gpu.rs (bindings, dispatch). CPU twins: cpu.rs `scatter`
// (= scatter_clear + scatter here) and `scatter_decode`. Prepended with common.wgsl.
//
// Determinism: every parcel's counts are integers (same integer CIC weights, same f32 products
// in the same order, both correctly rounded, same round-half-to-even as the CPU); an invocation
// sums the counts of consecutive parcels with the same four target cells privately and adds
// them with atomic integer adds (i32 per plane, or i64 per pair of planes: scatter_sums_*.wgsl).
// Integer addition is associative, so the sums depend neither on the
// grouping nor on the order in which invocations run: they equal the CPU's sums bit for bit.
// The grouping only saves atomics: with the parcels sorted by cell (sort.wgsl) a run of ~20
// parcels costs 24 atomics (12 with the i64 pairs) instead of that many per parcel.

// read_write: packing_move.wgsl, composed after this file, moves the parcels it scatters.
@group(0) @binding(1) var<storage, read_write> parcel_pos: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read_write> parcel_vel: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read> parcel_drag: array<f32>;
@group(0) @binding(4) var<storage, read_write> parcel_alive: array<u32>;
// Binding 20, `accumulators`, and how counts are added to it and read back (acc_slots, acc_zero,
// flush, acc_count) come from scatter_sums_i32.wgsl or scatter_sums_i64.wgsl, and the runs
// (run_add) from scatter_run.wgsl, composed before this file by gpu.rs.
@group(0) @binding(6) var<storage, read_write> solids_fraction: array<f32>;
@group(0) @binding(7) var<storage, read_write> solids_fraction_prev: array<f32>;
@group(0) @binding(8) var<storage, read_write> solids_velocity: array<vec2<f32>>;
@group(0) @binding(9) var<storage, read_write> drag_coefficient: array<f32>;
@group(0) @binding(10) var<storage, read_write> drag_velocity: array<vec2<f32>>;
@group(0) @binding(11) var<storage, read_write> step_stats: array<atomic<u32>>;
// Row bounds of the stress pass (stress.wgsl); scatter_decode folds the occupied rows into
// ROWS_OCCUPIED, which the host zeroes before each scatter.
@group(0) @binding(12) var<storage, read_write> stress_rows: array<atomic<u32>>;

// Zero all sums. One invocation per atomic slot.
@compute @workgroup_size(WG)
fn scatter_clear(@builtin(global_invocation_id) gid: vec3<u32>,
                 @builtin(num_workgroups) nwg: vec3<u32>) {
    let k = linear_index(gid, nwg);
    if (k >= acc_slots()) {
        return;
    }
    acc_zero(k);
}

// One invocation per SCATTER_RUN consecutive parcels; dead parcels add nothing. Each parcel's
// counts are rounded exactly as on the CPU; consecutive parcels with the same four target cells
// are summed privately and added to the accumulators once (integer sums: the same totals in any
// grouping), so a sorted parcel array needs 24 (i64 pairs: 12) atomics per run instead of per
// parcel.
@compute @workgroup_size(WG)
fn scatter(@builtin(global_invocation_id) gid: vec3<u32>,
           @builtin(num_workgroups) nwg: vec3<u32>) {
    let parcels = run_parcels(linear_index(gid, nwg));
    var state = run_start();
    for (var k = parcels.x; k < parcels.y; k++) {
        if (parcel_alive[k] == 0u) {
            continue;
        }
        run_add(&state, parcel_pos[k], parcel_vel[k], parcel_drag[k]);
    }
    run_finish(&state);
}

fn acc(plane: u32, c: u32) -> f32 {
    return i32_to_f32_exact(acc_count(plane, c));
}

// One invocation per cell: decode the sums (same formulas as the CPU scatter_decode), keep last
// step's εp, and fold εp into the step's max-εp statistic.
@compute @workgroup_size(WG)
fn scatter_decode(@builtin(global_invocation_id) gid: vec3<u32>,
                  @builtin(num_workgroups) nwg: vec3<u32>) {
    let c = linear_index(gid, nwg);
    if (c >= n_cells()) {
        return;
    }
    let eps = acc(ACC_SOLIDS, c) * params.solids_decode;
    solids_fraction_prev[c] = solids_fraction[c];
    solids_fraction[c] = eps;
    // The CPU folds with f32::max starting from 0: negative values never win.
    // Read first: a plain load leaves the shared line alone (see stress.wgsl stat_max).
    let bits = stat_max_bits(eps);
    if (bits > atomicLoad(&step_stats[STAT_MAX_SOLIDS_FRACTION])) {
        atomicMax(&step_stats[STAT_MAX_SOLIDS_FRACTION], bits);
    }
    let gas_bits = stat_max_bits(1.0 - eps);
    if (gas_bits > atomicLoad(&step_stats[STAT_MAX_GAS_FRACTION])) {
        atomicMax(&step_stats[STAT_MAX_GAS_FRACTION], gas_bits);
    }
    var vs = vec2<f32>(0.0, 0.0);
    if (eps > 1e-9) {
        let m = params.momentum_decode / eps;
        vs = vec2<f32>(acc(ACC_MOMENTUM_X, c) * m, acc(ACC_MOMENTUM_Y, c) * m);
    }
    solids_velocity[c] = vs;
    let beta = acc(ACC_DRAG, c) * params.drag_decode;
    drag_coefficient[c] = beta;
    // src/step/stress/cpu.rs occupied_rows: rows up to the highest cell with εp or β nonzero.
    if (eps != 0.0 || beta != 0.0) {
        let rows = cell_ij(c).y + 1u;
        if (rows > atomicLoad(&stress_rows[ROWS_OCCUPIED])) {
            atomicMax(&stress_rows[ROWS_OCCUPIED], rows);
        }
    }
    if (beta > 0.0) {
        let m = params.drag_momentum_decode / beta;
        drag_velocity[c] = vec2<f32>(acc(ACC_DRAG_MOMENTUM_X, c) * m, acc(ACC_DRAG_MOMENTUM_Y, c) * m);
    } else {
        drag_velocity[c] = vs;
    }
}
