// scatter_run.wgsl — how a pass adds parcels to the scatter's fixed-point sums (pass 1, SPEC
// §3.3): each parcel's counts rounded exactly as on the CPU (src/step/scatter/cpu.rs), consecutive
// parcels with the same four target cells summed privately and added to the accumulators once.
// Integer sums: the same totals in any grouping and order. Composed after scatter_sums_*.wgsl by
// src/step/scatter/gpu.rs for `scatter` (scatter.wgsl), `packing_move` (packing_move.wgsl) and
// `gather_advect` (gather_advect.wgsl), which add the parcels they have just moved.

// f32 of the product of two CIC weights. The CPU converts the i32 product (up to 2^30, more
// than 24 significant bits) with `as f32`, which rounds to nearest even. WGSL leaves the rounding
// of an int → float conversion to the implementation, but f32 multiplication is correctly
// rounded, and each weight (≤ 2^15) is exact in f32: f32(a) * f32(b) is the correctly rounded
// product, i.e. the CPU's value, on every conforming backend.
fn weight_product(a: i32, b: i32) -> f32 {
    return f32(a) * f32(b);
}

// Running sums of consecutive parcels that deposit into the same four cells; component t is
// target t: (a, a), (b, a), (a, b), (b, b) in (x, y).
struct Run {
    solids: vec4<i32>,
    momentum_x: vec4<i32>,
    momentum_y: vec4<i32>,
    drag: vec4<i32>,
    drag_momentum_x: vec4<i32>,
    drag_momentum_y: vec4<i32>,
}

fn counts(unit: f32, w: vec4<f32>, q: f32) -> vec4<i32> {
    // Same operation order as src/step/scatter/cpu.rs: (unit · wf) · q, one count per target.
    return vec4<i32>(to_count(unit * w.x * q), to_count(unit * w.y * q),
                     to_count(unit * w.z * q), to_count(unit * w.w * q));
}

fn counts2(unit: f32, w: vec4<f32>, q: f32, r: f32) -> vec4<i32> {
    return vec4<i32>(to_count(unit * w.x * q * r), to_count(unit * w.y * q * r),
                     to_count(unit * w.z * q * r), to_count(unit * w.w * q * r));
}

// The parcels [x, y) of invocation t: SCATTER_RUN consecutive ones (none past the last parcel).
fn run_parcels(t: u32) -> vec2<u32> {
    let first = t * SCATTER_RUN;
    return vec2<u32>(first, min(first + SCATTER_RUN, params.n_parcels));
}

// An open run: its four target cells and sums, whether it holds a parcel yet, and whether it
// sums the solids plane alone.
struct RunState {
    cells: vec4<u32>,
    run: Run,
    open: bool,
    solids_only: bool,
}

fn run_start_sums(solids_only: bool) -> RunState {
    return RunState(vec4<u32>(0u), Run(vec4<i32>(0), vec4<i32>(0), vec4<i32>(0), vec4<i32>(0),
                                       vec4<i32>(0), vec4<i32>(0)), false, solids_only);
}

// A run that sums every plane: the sums a scatter would give.
fn run_start() -> RunState {
    return run_start_sums(false);
}

// A run that sums only the solids plane (the other planes' counts stay zero, and a flush skips
// zeros): a trial move whose sums give εp* alone, at a sixth of the atomics (i32 sums) or a
// third (i64 pairs). Its solids counts are those of `run_start`.
fn run_start_solids() -> RunState {
    return run_start_sums(true);
}

// Add a live parcel at `pos` with velocity v and drag β/εp; a parcel whose targets differ from
// the open run's first flushes that run.
fn run_add(state: ptr<function, RunState>, pos: vec2<f32>, v: vec2<f32>, drag: f32) {
    let cx = cic_weights(pos.x, params.inv_dx_fixed, CENTRE_OFFSET, params.nx);
    let cy = cic_weights(pos.y, params.inv_dy_fixed, CENTRE_OFFSET, params.ny);
    let here = vec4<u32>(cell(cx.a, cy.a), cell(cx.b, cy.a), cell(cx.a, cy.b), cell(cx.b, cy.b));
    if ((*state).open && any(here != (*state).cells)) {
        flush((*state).cells, (*state).run);
        (*state).open = false;
    }
    if (!(*state).open) {
        *state = run_start_sums((*state).solids_only);
        (*state).cells = here;
        (*state).open = true;
    }
    // The parcel's counts, in src/step/scatter/cpu.rs's operation order.
    let w = vec4<f32>(weight_product(cx.wa, cy.wa), weight_product(cx.wb, cy.wa),
                      weight_product(cx.wa, cy.wb), weight_product(cx.wb, cy.wb));
    (*state).run.solids += vec4<i32>(to_count(params.solids_unit * w.x),
                                     to_count(params.solids_unit * w.y),
                                     to_count(params.solids_unit * w.z),
                                     to_count(params.solids_unit * w.w));
    if ((*state).solids_only) {
        return;
    }
    (*state).run.momentum_x += counts(params.momentum_unit, w, v.x);
    (*state).run.momentum_y += counts(params.momentum_unit, w, v.y);
    (*state).run.drag += counts(params.drag_unit, w, drag);
    (*state).run.drag_momentum_x += counts2(params.drag_momentum_unit, w, drag, v.x);
    (*state).run.drag_momentum_y += counts2(params.drag_momentum_unit, w, drag, v.y);
}

// Flush the open run, if any.
fn run_finish(state: ptr<function, RunState>) {
    if ((*state).open) {
        flush((*state).cells, (*state).run);
    }
}
