// multigrid.wgsl — the V-cycle preconditioner of pass 4b (z = M r), composed after
// pressure_solve.wgsl (it shares its buffers, the CG_PARTS layout and the stop flag). Unsmoothed
// aggregation: each coarse cell is a 2 × 2 block of the level above, Galerkin operators, one
// damped-Jacobi sweep before and after, symmetric Gauss–Seidel on the coarsest level
// (src/multigrid.rs says why). Level-concatenated buffers: cg_conductance, mg_diagonal, mg_cell
// (per cell (b, ω b / D, D, 0): the rhs of the level, its one-sweep pre-smoothed value and the
// diagonal in one load; level 0 holds b = r, written by cg_start / cg_update) and
// cg_preconditioned (the solution of every level; level 0 is z). Packing matters on lavapipe,
// where every load instruction costs a per-lane loop: the fine-level kernels were 0.35 and
// 0.55 ms each with b and D loaded separately at five points. The level a dispatch works on is `mg_level.level` (one bind group
// per level); `mg_levels` holds every level's nx, ny, offset and cell count.
// Rust side: src/gpu/pressure_solve.rs. CPU twins: src/cpu/multigrid.rs, same names.

struct MgLevel {
    nx: u32,
    ny: u32,
    offset: u32,
    cells: u32,
}

struct MgIndex {
    level: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

@group(0) @binding(12) var<storage, read_write> mg_diagonal: array<f32>;
@group(0) @binding(13) var<storage, read_write> cg_preconditioned: array<f32>;
@group(0) @binding(14) var<storage, read> mg_levels: array<MgLevel>;
@group(0) @binding(15) var<uniform> mg_level: MgIndex;
@group(0) @binding(16) var<storage, read_write> mg_cell: array<vec4<f32>>;

// Concatenated index of the four neighbours of local cell (i, j) of level l, clamped into the
// level where a neighbour is missing (its conductance is zero there).
fn mg_neighbours(l: MgLevel, i: u32, j: u32) -> vec4<u32> {
    let o = l.offset;
    return vec4<u32>(o + max(i, 1u) - 1u + j * l.nx, o + min(i + 1u, l.nx - 1u) + j * l.nx,
                     o + i + (max(j, 1u) - 1u) * l.nx, o + i + min(j + 1u, l.ny - 1u) * l.nx);
}

// D x − Σ g x_nb in the order of src/cpu/multigrid.rs apply_stencil.
fn mg_stencil(d: f32, x: f32, g: vec4<f32>, nb: vec4<f32>) -> f32 {
    var s = d * x;
    s -= g.x * nb.x;
    s -= g.y * nb.y;
    s -= g.z * nb.z;
    s -= g.w * nb.w;
    return s;
}

// ω b / D at concatenated index k: one damped-Jacobi sweep from zero.
fn presmoothed(k: u32) -> f32 {
    return mg_cell[k].y;
}

// The mg_cell entry of a cell with rhs b and diagonal d (same operations as the CPU's
// presmoothed).
fn mg_cell_of(b: f32, d: f32) -> vec4<f32> {
    return vec4<f32>(b, MG_OMEGA * b / d, d, 0.0);
}

// Whether the V-cycle kernels of this iteration have nothing to do: the solve stopped, or the
// residual cg_update just produced is already below the threshold (cg_direction_update will stop
// on it without using z; the CPU does not precondition there either). All invocations sum the
// same partials in the same order, so all agree. Before the first iteration stop2 is still 0
// (cg_start_scalars sets it after the first V-cycle), so only r = 0 exactly skips it, and then
// the solve stops at once.
fn v_cycle_skipped(k: u32) -> bool {
    let s = cg[k];
    return s.done != 0u || sum_plane(PLANE_RR) <= s.stop2;
}

// Galerkin operator of level L+1 from level L = mg_level.level.
@compute @workgroup_size(CG_WG)
fn mg_coarsen(@builtin(global_invocation_id) gid: vec3<u32>) {
    let f = mg_levels[mg_level.level];
    let c = mg_levels[mg_level.level + 1u];
    let part = part_cells(gid.x, c.cells);
    for (var q = part.first; q < part.end; q += CG_WG) {
        let ci = q % c.nx;
        let cj = q / c.nx;
        var g = vec4<f32>(0.0);
        var sum_diag = 0.0;
        var inner = 0.0;
        for (var b = 0u; b < 2u; b++) {
            for (var a = 0u; a < 2u; a++) {
                let i = 2u * ci + a;
                let j = 2u * cj + b;
                if (i >= f.nx || j >= f.ny) {
                    continue;
                }
                let k = f.offset + i + j * f.nx;
                let gc = cg_conductance[k];
                sum_diag += mg_diagonal[k];
                if (a == 0u) {
                    g.x += gc.x;
                }
                // East: outside the block from the right column or the last fine column
                // (zero there); otherwise the link to the right child, inside the block.
                if (a == 1u || i + 1u == f.nx) {
                    g.y += gc.y;
                } else {
                    inner += gc.y;
                }
                if (b == 0u) {
                    g.z += gc.z;
                }
                if (b == 1u || j + 1u == f.ny) {
                    g.w += gc.w;
                } else {
                    inner += gc.w;
                }
            }
        }
        cg_conductance[c.offset + q] = g;
        mg_diagonal[c.offset + q] = sum_diag - 2.0 * inner;
    }
}

// Level L → L+1: the residual of x = ω D⁻¹ b (never stored) summed over each 2 × 2 block.
@compute @workgroup_size(CG_WG)
fn mg_restrict(@builtin(global_invocation_id) gid: vec3<u32>) {
    let k0 = gid.x;
    if (v_cycle_skipped(k0)) {
        return;
    }
    let f = mg_levels[mg_level.level];
    let c = mg_levels[mg_level.level + 1u];
    let part = part_cells(k0, c.cells);
    for (var q = part.first; q < part.end; q += CG_WG) {
        let ci = q % c.nx;
        let cj = q / c.nx;
        var s = 0.0;
        for (var b = 0u; b < 2u; b++) {
            for (var a = 0u; a < 2u; a++) {
                let i = 2u * ci + a;
                let j = 2u * cj + b;
                if (i >= f.nx || j >= f.ny) {
                    continue;
                }
                let k = f.offset + i + j * f.nx;
                let m = mg_neighbours(f, i, j);
                let nb = vec4<f32>(presmoothed(m.x), presmoothed(m.y), presmoothed(m.z),
                                   presmoothed(m.w));
                let here = mg_cell[k];
                s += here.x - mg_stencil(here.z, here.y, cg_conductance[k], nb);
            }
        }
        mg_cell[c.offset + q] = mg_cell_of(s, mg_diagonal[c.offset + q]);
    }
}

// One Gauss–Seidel update of local cell q of level l (in place).
fn mg_relax(l: MgLevel, q: u32) {
    let k = l.offset + q;
    let m = mg_neighbours(l, q % l.nx, q / l.nx);
    let g = cg_conductance[k];
    let here = mg_cell[k];
    var t = here.x;
    t += g.x * cg_preconditioned[m.x];
    t += g.y * cg_preconditioned[m.y];
    t += g.z * cg_preconditioned[m.z];
    t += g.w * cg_preconditioned[m.w];
    cg_preconditioned[k] = t / here.z;
}

// The coarsest level (mg_level.level): MG_COARSEST_SWEEPS forward + backward Gauss–Seidel sweeps
// from zero, by invocation 0 alone (a few dozen cells). On a one-level hierarchy this is all of
// M, so it also writes the r·z partials.
@compute @workgroup_size(CG_WG)
fn mg_coarsest(@builtin(global_invocation_id) gid: vec3<u32>) {
    let k0 = gid.x;
    if (v_cycle_skipped(k0)) {
        return;
    }
    let l = mg_levels[mg_level.level];
    if (mg_level.level == 0u) {
        cg_partials[PLANE_RZ * CG_PARTS + k0] = 0.0;
    }
    if (k0 != 0u) {
        return;
    }
    for (var q = 0u; q < l.cells; q++) {
        cg_preconditioned[l.offset + q] = 0.0;
    }
    for (var s = 0u; s < MG_COARSEST_SWEEPS; s++) {
        for (var q = 0u; q < l.cells; q++) {
            mg_relax(l, q);
        }
        for (var q = l.cells; q > 0u; q--) {
            mg_relax(l, q - 1u);
        }
    }
    if (mg_level.level == 0u) {
        var rz = 0.0;
        for (var q = 0u; q < l.cells; q++) {
            rz += cg_residual[q] * cg_preconditioned[q];
        }
        cg_partials[PLANE_RZ * CG_PARTS] = rz;
    }
}

// y = ω D⁻¹ b + s (the coarse solution of the parent block) at local (i, j) of level f.
fn prolonged(f: MgLevel, c: MgLevel, i: u32, j: u32) -> f32 {
    return presmoothed(f.offset + i + j * f.nx)
        + MG_COARSE_SCALE * cg_preconditioned[c.offset + i / 2u + (j / 2u) * c.nx];
}

// Level L: x = y + ω D⁻¹ (b − A y) with y the prolonged correction; on level 0 x is z and the
// r·z partials are written.
@compute @workgroup_size(CG_WG)
fn mg_prolong_smooth(@builtin(global_invocation_id) gid: vec3<u32>) {
    let k0 = gid.x;
    if (v_cycle_skipped(k0)) {
        return;
    }
    let f = mg_levels[mg_level.level];
    let c = mg_levels[mg_level.level + 1u];
    var rz = 0.0;
    let part = part_cells(k0, f.cells);
    for (var q = part.first; q < part.end; q += CG_WG) {
        let i = q % f.nx;
        let j = q / f.nx;
        let k = f.offset + q;
        let y = prolonged(f, c, i, j);
        let nb = vec4<f32>(prolonged(f, c, max(i, 1u) - 1u, j),
                           prolonged(f, c, min(i + 1u, f.nx - 1u), j),
                           prolonged(f, c, i, max(j, 1u) - 1u),
                           prolonged(f, c, i, min(j + 1u, f.ny - 1u)));
        let here = mg_cell[k];
        let b = here.x;
        let r = b - mg_stencil(here.z, y, cg_conductance[k], nb);
        let x = y + MG_OMEGA * r / here.z;
        cg_preconditioned[k] = x;
        rz += b * x;
    }
    if (mg_level.level == 0u) {
        cg_partials[PLANE_RZ * CG_PARTS + k0] = rz;
    }
}
