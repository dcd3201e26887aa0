// pressure_solve_one_workgroup.wgsl — pass 4b (SPEC §3.3) as one dispatch of one workgroup:
// the whole PCG (start, the coarse operators, every iteration and its V-cycle) in one loop, with
// barriers between the steps instead of dispatches. Composed after pressure_solve.wgsl and
// multigrid.wgsl, whose per-cell loops it runs: its CG_PARTS invocations own exactly the cells
// that invocations 0 … CG_PARTS − 1 of the wide kernels own (part_cells), and it adds their
// partial sums in the same order, so both layouts compute the same values bit for bit (tested:
// tests/gpu_passes.rs); only the speed differs.
//
// Why: lavapipe runs a workgroup on one CPU thread and ends a dispatch only when every thread of
// its pool has finished. The wide CG is ~14 dispatches per iteration (~110 per solve), each a
// synchronisation of all cores: that was most of its time, and it grew several-fold whenever
// this VM's cores were contended (pressure_solve 11 ms on a quiet machine, 63 ms on a loaded
// one, against the CPU backend's 4–9 ms). In one workgroup a barrier is a coroutine switch
// inside one thread, and the host waits once per solve.
//
// Settings (tolerance, iteration cap, preconditioner) come from slot 0 of `cg`; the final
// scalars go back to slot 0 (the host reads 52 bytes per solve). Rust side:
// src/gpu/pressure_solve.rs. CPU twin: src/cpu/cg.rs `pressure_solve`.

var<workgroup> wg_partial: array<vec4<f32>, CG_PARTS>;
var<workgroup> wg_total: vec4<f32>;
var<workgroup> wg_settings: CgScalars;

// The sum of v over the workgroup, the same value in every invocation: invocation 0 adds the
// partials in index order, as sum_plane does for the wide kernels.
fn workgroup_sum(k: u32, v: vec4<f32>) -> vec4<f32> {
    wg_partial[k] = v;
    workgroupBarrier();
    if (k == 0u) {
        var s = vec4<f32>(0.0);
        for (var i = 0u; i < CG_PARTS; i++) {
            s += wg_partial[i];
        }
        wg_total = s;
    }
    return workgroupUniformLoad(&wg_total);
}

// z = M r (one V-cycle); returns r·z. Every step reads what its neighbours' invocations wrote
// in the step before, hence a storage barrier after each.
fn v_cycle(k: u32, levels: u32) -> f32 {
    let last = levels - 1u;
    for (var lv = 0u; lv < last; lv++) {
        restrict_level(k, lv);
        storageBarrier();
    }
    var rz = 0.0;
    if (k == 0u) {
        rz = coarsest_level(last);
    }
    storageBarrier();
    for (var lv = last; lv > 0u; lv--) {
        let part = prolong_smooth_level(k, lv - 1u);
        if (lv == 1u) {
            rz = part;
        }
        storageBarrier();
    }
    return workgroup_sum(k, vec4<f32>(rz, 0.0, 0.0, 0.0)).x;
}

// The same steps and stop tests as the wide kernels (cg_start … cg_direction_update); every
// decision is taken on workgroup-uniform values, so all invocations leave the loop together.
@compute @workgroup_size(CG_PARTS)
fn pressure_solve(@builtin(local_invocation_index) k: u32) {
    if (k == 0u) {
        wg_settings = cg[0];
    }
    let settings = workgroupUniformLoad(&wg_settings);
    let jacobi = settings.preconditioner == PRECONDITIONER_JACOBI;
    let levels = arrayLength(&mg_levels);
    let start = start_cells(k, jacobi);
    storageBarrier();
    var s = start_scalars(settings, workgroup_sum(k, start));
    if (!jacobi && s.done == 0u) {
        for (var lv = 0u; lv + 1u < levels; lv++) {
            coarsen_level(k, lv);
            storageBarrier();
        }
        s.rz = v_cycle(k, levels);
        direction_from_preconditioned(k);
        storageBarrier();
    }
    loop {
        if (s.done != 0u) {
            break;
        }
        s.dad = workgroup_sum(k, vec4<f32>(apply_cells(k), 0.0, 0.0, 0.0)).x;
        if (!(s.dad > 0.0)) {
            // Breakdown (A not positive on d, or NaN): stop without counting the iteration.
            s.done = 1u;
            break;
        }
        s.alpha = s.rz / s.dad;
        let sums = workgroup_sum(k, vec4<f32>(update_cells(k, s.alpha, jacobi), 0.0, 0.0));
        storageBarrier();
        var rz = sums.x;
        // Below the threshold the next test stops without using z (as the CPU does).
        if (!jacobi && !(sums.y <= s.stop2)) {
            rz = v_cycle(k, levels);
        }
        s = next_scalars(s, rz, sums.y);
        if (s.done != 0u) {
            break;
        }
        direction_cells(k, s.beta, jacobi);
        storageBarrier();
    }
    if (k == 0u) {
        cg[0] = s;
    }
}
