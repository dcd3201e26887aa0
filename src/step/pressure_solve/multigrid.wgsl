// multigrid.wgsl — the V-cycle preconditioner of pass 4b (z = M r), composed after
// pressure_solve.wgsl (it shares its buffers, the CG_PARTS layout and the stop flag). Unsmoothed
// aggregation: each coarse cell is a 2 × 2 block of the level above, Galerkin operators, one
// damped-Jacobi sweep before and after, symmetric Gauss–Seidel on the coarsest level
// (src/multigrid.rs says why). Level-concatenated buffers: cg_conductance, mg_diagonal, mg_cell
// (per cell (b, ω b / D, D, 0): the rhs of the level, its one-sweep pre-smoothed value and the
// diagonal in one load; level 0 holds b = r, written by cg_start / cg_update) and
// cg_preconditioned (the solution of every level; level 0 is z). Packed so that a cell is one
// load (loads are the cost: common.wgsl). The level a
// dispatch works on is `mg_level.level` (one bind group per level); `mg_levels` holds every
// level's nx, ny, offset and cell count.
// Rust side: gpu.rs. CPU twins: multigrid_cpu.rs, same names.

// struct MgLevel (src/multigrid.rs) is generated in front of this file.

struct MgIndex {
    level: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

@group(0) @binding(12) var<storage, read_write> mg_diagonal: array<f32>;
@group(0) @binding(13) var<storage, read_write> cg_preconditioned: array<f32>;
@group(0) @binding(14) var<storage, read> mg_levels: array<MgLevel>;
@group(0) @binding(15) var<storage, read> mg_level: MgIndex;
@group(0) @binding(16) var<storage, read_write> mg_cell: array<vec4<f32>>;

// Concatenated index of the four neighbours of local cell (i, j) of level l, clamped into the
// level where a neighbour is missing (its conductance is zero there).
fn mg_neighbours(l: MgLevel, i: u32, j: u32) -> vec4<u32> {
    let o = l.offset;
    return vec4<u32>(o + max(i, 1u) - 1u + j * l.nx, o + min(i + 1u, l.nx - 1u) + j * l.nx,
                     o + i + (max(j, 1u) - 1u) * l.nx, o + i + min(j + 1u, l.ny - 1u) * l.nx);
}

// The conductances at concatenated index k of level f: level 0 (offset 0) from the texture
// copy (pressure_solve.wgsl cg_conductance_fine), the coarse levels from the buffer.
fn level_conductance(f: MgLevel, k: u32) -> vec4<f32> {
    if (f.offset == 0u) {
        return fine_conductance(k);
    }
    return cg_conductance[k];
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

// The per-level loops of the entry points below; each works on the coarse cells of invocation
// k0 (part_cells).

// Galerkin operator of level lv + 1 from level lv.
fn coarsen_level(k0: u32, lv: u32) {
    let f = mg_levels[lv];
    let c = mg_levels[lv + 1u];
    let part = part_cells(k0, c.cells);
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

// The 2 × 2 block of level f under coarse cell (ci, cj): local (i, j) of the lower-left child,
// the other column and row clamped into the level where the block is cut by an odd edge (those
// children do not exist: `has_east` / `has_north` say so and their terms are skipped).
struct Block {
    i0: u32,
    j0: u32,
    i1: u32,
    j1: u32,
    has_east: bool,
    has_north: bool,
}

fn block(f: MgLevel, ci: u32, cj: u32) -> Block {
    var b: Block;
    b.i0 = 2u * ci;
    b.j0 = 2u * cj;
    b.has_east = b.i0 + 1u < f.nx;
    b.has_north = b.j0 + 1u < f.ny;
    b.i1 = min(b.i0 + 1u, f.nx - 1u);
    b.j1 = min(b.j0 + 1u, f.ny - 1u);
    return b;
}

// Concatenated index of local (i, j) of level l.
fn at(l: MgLevel, i: u32, j: u32) -> u32 {
    return l.offset + i + j * l.nx;
}

// The residual b − A x of the block's children, x = ω D⁻¹ b, in the order (0,0), (1,0), (0,1),
// (1,1) (multigrid_cpu.rs mg_restrict, same operations). A child's neighbour inside the
// block is read from the block's own loads; only the eight outside neighbours are loaded
// (loads are the cost: common.wgsl). A neighbour clamped into the level (no neighbour)
// has zero conductance, so the value it reads is multiplied by zero.
fn block_residual(f: MgLevel, bl: Block) -> f32 {
    let m00 = mg_cell[at(f, bl.i0, bl.j0)];
    let m10 = mg_cell[at(f, bl.i1, bl.j0)];
    let m01 = mg_cell[at(f, bl.i0, bl.j1)];
    let m11 = mg_cell[at(f, bl.i1, bl.j1)];
    let west = max(bl.i0, 1u) - 1u;
    let east = min(bl.i1 + 1u, f.nx - 1u);
    let south = max(bl.j0, 1u) - 1u;
    let north = min(bl.j1 + 1u, f.ny - 1u);
    var s = 0.0;
    s += m00.x - apply_stencil(m00.z, m00.y, level_conductance(f, at(f, bl.i0, bl.j0)),
                            vec4<f32>(presmoothed(at(f, west, bl.j0)), m10.y,
                                      presmoothed(at(f, bl.i0, south)), m01.y));
    if (bl.has_east) {
        s += m10.x - apply_stencil(m10.z, m10.y, level_conductance(f, at(f, bl.i1, bl.j0)),
                                vec4<f32>(m00.y, presmoothed(at(f, east, bl.j0)),
                                          presmoothed(at(f, bl.i1, south)), m11.y));
    }
    if (bl.has_north) {
        s += m01.x - apply_stencil(m01.z, m01.y, level_conductance(f, at(f, bl.i0, bl.j1)),
                                vec4<f32>(presmoothed(at(f, west, bl.j1)), m11.y, m00.y,
                                          presmoothed(at(f, bl.i0, north))));
        if (bl.has_east) {
            s += m11.x - apply_stencil(m11.z, m11.y, level_conductance(f, at(f, bl.i1, bl.j1)),
                                    vec4<f32>(m01.y, presmoothed(at(f, east, bl.j1)), m10.y,
                                              presmoothed(at(f, bl.i1, north))));
        }
    }
    return s;
}

// Level lv → lv + 1: the residual of x = ω D⁻¹ b (never stored) summed over each 2 × 2 block.
fn restrict_level(k0: u32, lv: u32) {
    let f = mg_levels[lv];
    let c = mg_levels[lv + 1u];
    let part = part_cells(k0, c.cells);
    for (var q = part.first; q < part.end; q += CG_WG) {
        let s = block_residual(f, block(f, q % c.nx, q / c.nx));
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

// The coarsest level lv: MG_COARSEST_SWEEPS forward + backward Gauss–Seidel sweeps from zero, by
// the caller alone (invocation 0: a few dozen cells). Returns r·z when lv is level 0 (a
// one-level hierarchy, where this is all of M), else 0.
fn coarsest_level(lv: u32) -> f32 {
    let l = mg_levels[lv];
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
    var rz = 0.0;
    if (lv == 0u) {
        for (var q = 0u; q < l.cells; q++) {
            rz += mg_cell[q].x * cg_preconditioned[q];
        }
    }
    return rz;
}

// One child of a block: x = y + ω D⁻¹ (b − A y) from its mg_cell m, its y and its neighbours'
// y; stored as the level's solution. Returns b·x.
fn smooth_child(f: MgLevel, k: u32, m: vec4<f32>, y: f32, nb: vec4<f32>) -> f32 {
    let r = m.x - apply_stencil(m.z, y, level_conductance(f, k), nb);
    let x = y + MG_OMEGA * r / m.z;
    cg_preconditioned[k] = x;
    return m.x * x;
}

// Level lv, one 2 × 2 block per coarse cell of level lv + 1: y = ω D⁻¹ b + s x_c (x_c the
// coarse solution of the cell's parent), then x = y + ω D⁻¹ (b − A y) (multigrid_cpu.rs
// mg_prolong_smooth, same operations per cell). Neighbours inside the block use the block's own
// y; outside ones load their ω D⁻¹ b and their parent's x_c (the coarse neighbour's). On level 0
// x is z; returns this invocation's part of b·x (r·z on level 0).
fn prolong_smooth_level(k0: u32, lv: u32) -> f32 {
    let f = mg_levels[lv];
    let c = mg_levels[lv + 1u];
    var rz = 0.0;
    let part = part_cells(k0, c.cells);
    for (var q = part.first; q < part.end; q += CG_WG) {
        let ci = q % c.nx;
        let cj = q / c.nx;
        let bl = block(f, ci, cj);
        let xc = MG_COARSE_SCALE * cg_preconditioned[c.offset + q];
        let xw = MG_COARSE_SCALE * cg_preconditioned[at(c, max(ci, 1u) - 1u, cj)];
        let xe = MG_COARSE_SCALE * cg_preconditioned[at(c, min(ci + 1u, c.nx - 1u), cj)];
        let xs = MG_COARSE_SCALE * cg_preconditioned[at(c, ci, max(cj, 1u) - 1u)];
        let xn = MG_COARSE_SCALE * cg_preconditioned[at(c, ci, min(cj + 1u, c.ny - 1u))];
        let west = max(bl.i0, 1u) - 1u;
        let east = min(bl.i1 + 1u, f.nx - 1u);
        let south = max(bl.j0, 1u) - 1u;
        let north = min(bl.j1 + 1u, f.ny - 1u);
        // An outside neighbour's parent is the coarse neighbour on that side, except where the
        // index was clamped (no neighbour: zero conductance, any finite value will do).
        let k00 = at(f, bl.i0, bl.j0);
        let k10 = at(f, bl.i1, bl.j0);
        let k01 = at(f, bl.i0, bl.j1);
        let k11 = at(f, bl.i1, bl.j1);
        let m00 = mg_cell[k00];
        let m10 = mg_cell[k10];
        let m01 = mg_cell[k01];
        let m11 = mg_cell[k11];
        let y00 = m00.y + xc;
        let y10 = m10.y + xc;
        let y01 = m01.y + xc;
        let y11 = m11.y + xc;
        rz += smooth_child(f, k00, m00, y00,
                           vec4<f32>(presmoothed(at(f, west, bl.j0)) + xw, y10,
                                     presmoothed(at(f, bl.i0, south)) + xs, y01));
        if (bl.has_east) {
            rz += smooth_child(f, k10, m10, y10,
                               vec4<f32>(y00, presmoothed(at(f, east, bl.j0)) + xe,
                                         presmoothed(at(f, bl.i1, south)) + xs, y11));
        }
        if (bl.has_north) {
            rz += smooth_child(f, k01, m01, y01,
                               vec4<f32>(presmoothed(at(f, west, bl.j1)) + xw, y11, y00,
                                         presmoothed(at(f, bl.i0, north)) + xn));
            if (bl.has_east) {
                rz += smooth_child(f, k11, m11, y11,
                                   vec4<f32>(y01, presmoothed(at(f, east, bl.j1)) + xe, y10,
                                             presmoothed(at(f, bl.i1, north)) + xn));
            }
        }
    }
    return rz;
}

// The per-level entry points of the wide CG (level mg_level.level, one bind group per level).

@compute @workgroup_size(CG_WG)
fn mg_coarsen(@builtin(global_invocation_id) gid: vec3<u32>) {
    coarsen_level(gid.x, mg_level.level);
}

@compute @workgroup_size(CG_WG)
fn mg_restrict(@builtin(global_invocation_id) gid: vec3<u32>) {
    if (v_cycle_skipped(gid.x)) {
        return;
    }
    restrict_level(gid.x, mg_level.level);
}

// On level 0 the r·z partials are written.
@compute @workgroup_size(CG_WG)
fn mg_prolong_smooth(@builtin(global_invocation_id) gid: vec3<u32>) {
    let k0 = gid.x;
    if (v_cycle_skipped(k0)) {
        return;
    }
    let rz = prolong_smooth_level(k0, mg_level.level);
    if (mg_level.level == 0u) {
        cg_partials[PLANE_RZ * CG_PARTS + k0] = rz;
    }
}

var<workgroup> coarse_cycle_skipped: u32;

// The V-cycle from level mg_level.level down to the coarsest and back, in one workgroup: the
// restrictions, the coarsest solve, the prolongations and smoothings, with a storage barrier
// between levels instead of a dispatch. For the small levels (at most COARSE_CYCLE_MAX_CELLS
// cells, src/multigrid.rs): a dispatch waits for all of its threads, which costs more than these
// levels' work (common.wgsl). Each of the CG_WG
// invocations does the work of CG_PARTS / CG_WG invocations of the per-level kernels (the same
// cells in the same order), so the result is the same as theirs.
@compute @workgroup_size(CG_WG)
fn mg_coarse_cycle(@builtin(local_invocation_index) k: u32) {
    if (k == 0u) {
        coarse_cycle_skipped = select(0u, 1u, v_cycle_skipped(0u));
    }
    if (workgroupUniformLoad(&coarse_cycle_skipped) != 0u) {
        return;
    }
    let first = mg_level.level;
    let last = arrayLength(&mg_levels) - 1u;
    let shares = CG_PARTS / CG_WG;
    for (var lv = first; lv < last; lv++) {
        for (var v = 0u; v < shares; v++) {
            restrict_level(k + v * CG_WG, lv);
        }
        storageBarrier();
    }
    if (k == 0u) {
        let rz = coarsest_level(last);
        if (last == 0u) {
            // A one-level hierarchy: this is all of M; its r·z is the only partial.
            for (var v = 0u; v < CG_PARTS; v++) {
                cg_partials[PLANE_RZ * CG_PARTS + v] = 0.0;
            }
            cg_partials[PLANE_RZ * CG_PARTS] = rz;
        }
    }
    storageBarrier();
    for (var lv = last; lv > first; lv--) {
        for (var v = 0u; v < shares; v++) {
            let part = prolong_smooth_level(k + v * CG_WG, lv - 1u);
            if (lv == 1u) {
                cg_partials[PLANE_RZ * CG_PARTS + k + v * CG_WG] = part;
            }
        }
        storageBarrier();
    }
}
