// scatter.wgsl — pass 1 (SPEC §3.3): parcels → fixed-point cell sums → εp, v̄p, β, drag velocity.
// Rust side: src/gpu/scatter.rs (bindings, dispatch). CPU twins: src/cpu/scatter.rs `scatter`
// (= scatter_clear + scatter here) and `scatter_decode`. Prepended with common.wgsl.
//
// Determinism: every parcel adds integer counts with atomicAdd on i32; integer addition is
// associative, so the sums do not depend on the order in which invocations run, and they equal
// the CPU's sums bit for bit (same integer CIC weights, same f32 products in the same order,
// both correctly rounded, same round-half-to-even).

@group(0) @binding(1) var<storage, read> parcel_pos: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read> parcel_vel: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read> parcel_drag: array<f32>;
@group(0) @binding(4) var<storage, read> parcel_alive: array<u32>;
// ACC_PLANES planes of n_cells i32 counts.
@group(0) @binding(5) var<storage, read_write> accumulators: array<atomic<i32>>;
@group(0) @binding(6) var<storage, read_write> solids_fraction: array<f32>;
@group(0) @binding(7) var<storage, read_write> solids_fraction_prev: array<f32>;
@group(0) @binding(8) var<storage, read_write> solids_velocity: array<vec2<f32>>;
@group(0) @binding(9) var<storage, read_write> drag_coefficient: array<f32>;
@group(0) @binding(10) var<storage, read_write> drag_velocity: array<vec2<f32>>;
@group(0) @binding(11) var<storage, read_write> step_stats: array<atomic<u32>>;

// Zero all ACC_PLANES × n_cells counts. One invocation per count.
@compute @workgroup_size(WG)
fn scatter_clear(@builtin(global_invocation_id) gid: vec3<u32>,
                 @builtin(num_workgroups) nwg: vec3<u32>) {
    let k = linear_index(gid, nwg);
    if (k >= ACC_PLANES * n_cells()) {
        return;
    }
    atomicStore(&accumulators[k], 0);
}

// Counts of one parcel into one cell; `wf` = f32 of the integer weight product wx·wy.
// Each product is written exactly as in src/cpu/scatter.rs (left to right), so each count is
// the same correctly rounded f32 value, rounded half to even.
fn deposit(c: u32, wf: f32, v: vec2<f32>, drag: f32) {
    let n = n_cells();
    atomicAdd(&accumulators[ACC_SOLIDS * n + c], to_count(params.solids_unit * wf));
    atomicAdd(&accumulators[ACC_MOMENTUM_X * n + c], to_count(params.momentum_unit * wf * v.x));
    atomicAdd(&accumulators[ACC_MOMENTUM_Y * n + c], to_count(params.momentum_unit * wf * v.y));
    atomicAdd(&accumulators[ACC_DRAG * n + c], to_count(params.drag_unit * wf * drag));
    atomicAdd(&accumulators[ACC_DRAG_MOMENTUM_X * n + c],
              to_count(params.drag_momentum_unit * wf * drag * v.x));
    atomicAdd(&accumulators[ACC_DRAG_MOMENTUM_Y * n + c],
              to_count(params.drag_momentum_unit * wf * drag * v.y));
}

// f32 of the product of two CIC weights. The CPU converts the i32 product (up to 2^30, more
// than 24 significant bits) with `as f32`, which rounds to nearest even. WGSL leaves the rounding
// of an int → float conversion to the implementation, but f32 multiplication is correctly
// rounded, and each weight (≤ 2^15) is exact in f32: f32(a) * f32(b) is the correctly rounded
// product, i.e. the CPU's value, on every conforming backend.
fn weight_product(a: i32, b: i32) -> f32 {
    return f32(a) * f32(b);
}

// One invocation per parcel; dead parcels add nothing.
@compute @workgroup_size(WG)
fn scatter(@builtin(global_invocation_id) gid: vec3<u32>,
           @builtin(num_workgroups) nwg: vec3<u32>) {
    let k = linear_index(gid, nwg);
    if (k >= params.n_parcels) {
        return;
    }
    if (parcel_alive[k] == 0u) {
        return;
    }
    let pos = parcel_pos[k];
    let v = parcel_vel[k];
    let drag = parcel_drag[k];
    let cx = cic_weights(pos.x, params.inv_dx_fixed, CENTRE_OFFSET, params.nx);
    let cy = cic_weights(pos.y, params.inv_dy_fixed, CENTRE_OFFSET, params.ny);
    deposit(cell(cx.a, cy.a), weight_product(cx.wa, cy.wa), v, drag);
    deposit(cell(cx.b, cy.a), weight_product(cx.wb, cy.wa), v, drag);
    deposit(cell(cx.a, cy.b), weight_product(cx.wa, cy.wb), v, drag);
    deposit(cell(cx.b, cy.b), weight_product(cx.wb, cy.wb), v, drag);
}

fn acc(plane: u32, c: u32) -> f32 {
    return f32(atomicLoad(&accumulators[plane * n_cells() + c]));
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
    atomicMax(&step_stats[STAT_MAX_SOLIDS_FRACTION], bitcast<u32>(max(eps, 0.0)));
    var vs = vec2<f32>(0.0, 0.0);
    if (eps > 1e-9) {
        let m = params.momentum_decode / eps;
        vs = vec2<f32>(acc(ACC_MOMENTUM_X, c) * m, acc(ACC_MOMENTUM_Y, c) * m);
    }
    solids_velocity[c] = vs;
    let beta = acc(ACC_DRAG, c) * params.drag_decode;
    drag_coefficient[c] = beta;
    if (beta > 0.0) {
        let m = params.drag_momentum_decode / beta;
        drag_velocity[c] = vec2<f32>(acc(ACC_DRAG_MOMENTUM_X, c) * m, acc(ACC_DRAG_MOMENTUM_Y, c) * m);
    } else {
        drag_velocity[c] = vs;
    }
}
