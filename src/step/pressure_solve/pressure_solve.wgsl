// pressure_solve.wgsl — pass 4b (SPEC §3.3): preconditioned conjugate gradients for the
// pressure, warm-started from the last pressure, entirely on the device. The preconditioner is
// Jacobi (z = r / diag, never stored) or one multigrid V-cycle (multigrid.wgsl, composed after
// this file; z in cg_preconditioned), chosen per solve by CgScalars.preconditioner.
//
// CG_PARTS invocations (CG_WG per workgroup; both `const`s are prepended by the host,
// gpu.rs) share the level-0 blocks of four cells (part_cells: one contiguous
// range per workgroup)
// and write one partial sum per dot product into `cg_partials`. Every invocation of the next
// kernel sums all CG_PARTS partials itself, in the same fixed order, so every invocation holds
// the same α, β, ‖r‖ and the same stop decision without a workgroup barrier or an extra
// single-workgroup dispatch; it keeps them in its own slot of `cg` (no two invocations write the
// same word). The host reads slot 0 every `check_interval` iterations. One iteration is three
// dispatches: cg_apply (A d, partials of d·Ad), cg_update (α; p += α d, r −= α Ad; partials of
// r·r, and of r·z for Jacobi) and cg_direction (β, the stop test, d = z + β d); with multigrid
// the V-cycle runs between the last two and writes the r·z partials.
//
// Why this shape: a dispatch and a workgroup with barriers each cost more than this arithmetic
// (common.wgsl, docs/decisions/0016), so the usual per-workgroup tree reductions plus scalar
// kernels lose; a few wide invocations per CPU thread keep every core busy with the fewest
// dispatches.
//
// CPU twin: cpu.rs `pressure_solve` (and `pressure_apply` for A·x).

// struct CgScalars (gpu.rs, generated in front of this file): one per
// invocation, all equal; `preconditioner` is PRECONDITIONER_JACOBI or PRECONDITIONER_MULTIGRID
// (generated from gpu.rs, as the planes PLANE_* of cg_partials and the
// stopping test's ROUNDOFF_FLOOR_EPS, src/cg.rs ROUNDOFF_FLOOR × f32 ε).

@group(0) @binding(1) var<storage, read> pressure_coef_x: array<f32>;
@group(0) @binding(2) var<storage, read> pressure_coef_y: array<f32>;
// The cell vectors of the CG in blocks of four consecutive cells (cells 4q … 4q + 3 in element
// q; the buffers are padded to whole blocks and the padding stays zero): the loops that run every
// iteration load and store a block as one vec4, which saves the per-cell index arithmetic and
// loop overhead (src/gpu/buffers.rs pads them). Other passes bind the same buffers as arrays
// of f32.
@group(0) @binding(3) var<storage, read> pressure_rhs: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read> pressure_diag: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read_write> pressure: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read_write> cg_residual: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read_write> cg_direction: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read_write> cg_operator: array<vec4<f32>>;
// Plane-major partial sums: PLANE_* × CG_PARTS.
@group(0) @binding(9) var<storage, read_write> cg_partials: array<f32>;
@group(0) @binding(10) var<storage, read_write> cg: array<CgScalars>;
// Per cell, the conductances to the (west, east, south, north) neighbours, K·/h² of the face,
// zero where there is no neighbour (set by cg_start): A·x then needs no branch and no face index.
// Level 0, then the multigrid levels (mg_coarsen).
@group(0) @binding(11) var<storage, read_write> cg_conductance: array<vec4<f32>>;
// Level 0 of the same conductances once more, as a texture (cell c at texel fine_texel(c);
// src/gpu/buffers.rs texture_sizes), written by cg_start through the `_out` storage view and
// read by the level-0 loops of every iteration (cg_apply, and mg_restrict / mg_prolong_smooth /
// mg_coarse_cycle on level 0): a texel fetch is vector code where a storage load loops over the
// lanes (common.wgsl). The coarse levels, mg_coarsen and the coarsest solve keep the buffer.
@group(0) @binding(17) var cg_conductance_fine: texture_2d<f32>;
@group(0) @binding(18) var cg_conductance_fine_out: texture_storage_2d<rgba32float, write>;

// The cells of invocation k: its workgroup owns one contiguous block of the n cells (CG_WG-aligned
// blocks), the lanes step through it CG_WG apart. Contiguous blocks keep two workgroups (two
// CPU threads) from writing the same cache line, where a cyclic split has every store of one
// core evict the other's line.
struct Cells {
    first: u32,
    end: u32,
}

fn part_cells(k: u32, n: u32) -> Cells {
    let groups = CG_PARTS / CG_WG;
    let block = (n + groups * CG_WG - 1u) / (groups * CG_WG) * CG_WG;
    let g = k / CG_WG;
    var r: Cells;
    r.first = g * block + k % CG_WG;
    r.end = min((g + 1u) * block, n);
    return r;
}

fn sum_plane(plane: u32) -> f32 {
    var s = 0.0;
    for (var k = 0u; k < CG_PARTS; k++) {
        s += cg_partials[plane * CG_PARTS + k];
    }
    return s;
}

// Conductances of cell c (i, j) to its four neighbours; zero at walls, inlet and outlet.
fn conductances(i: u32, j: u32) -> vec4<f32> {
    let ix2 = 1.0 / (params.dx * params.dx);
    let iy2 = 1.0 / (params.dy * params.dy);
    var g = vec4<f32>(0.0);
    if (i > 0u) { g.x = pressure_coef_x[xface(i, j)] * ix2; }
    if (i < last_column()) { g.y = pressure_coef_x[xface(i + 1u, j)] * ix2; }
    if (j > 0u) { g.z = pressure_coef_y[yface(i, j)] * iy2; }
    if (j < last_row()) { g.w = pressure_coef_y[yface(i, j + 1u)] * iy2; }
    return g;
}

// CONDUCTANCE_TEXTURE_WIDTH (generated from src/gpu/buffers.rs): texels per row of
// cg_conductance_fine, a power of two, so the division below is a shift.
// The texel of level-0 cell c in cg_conductance_fine.
fn fine_texel(c: u32) -> vec2<u32> {
    return vec2<u32>(c % CONDUCTANCE_TEXTURE_WIDTH, c / CONDUCTANCE_TEXTURE_WIDTH);
}

// The conductances of level-0 cell c (cg_conductance[c], from the texture).
fn fine_conductance(c: u32) -> vec4<f32> {
    return textureLoad(cg_conductance_fine, fine_texel(c), 0);
}

// Neighbour indices (w, e, s, n) of cell c, clamped into the grid: where a neighbour is missing
// its conductance is zero, so the clamped value is multiplied by zero.
fn neighbours(c: u32) -> vec4<u32> {
    let last = n_cells() - 1u;
    return vec4<u32>(max(c, 1u) - 1u, min(c + 1u, last), max(c, params.nx) - params.nx,
                     min(c + params.nx, last));
}

// One cell of the block arrays.
fn pressure_at(c: u32) -> f32 {
    return pressure[c >> 2u][c & 3u];
}
fn diag_at(c: u32) -> f32 {
    return pressure_diag[c >> 2u][c & 3u];
}
fn direction_at(c: u32) -> f32 {
    return cg_direction[c >> 2u][c & 3u];
}

// (A x)_c = diag x_c − Σ g_nb x_nb, in the operation order of cpu.rs pressure_apply and
// multigrid_cpu.rs apply_stencil (a missing neighbour subtracts 0·x = 0, which leaves the sum
// unchanged); also the stencil of every multigrid level (multigrid.wgsl).
fn apply_stencil(d: f32, xp: f32, g: vec4<f32>, nb: vec4<f32>) -> f32 {
    var s = d * xp;
    s -= g.x * nb.x;
    s -= g.y * nb.y;
    s -= g.z * nb.z;
    s -= g.w * nb.w;
    return s;
}

// Blocks of four cells: how many, the cells of block q, and which of them are in the grid.
fn n_blocks() -> u32 {
    return (n_cells() + 3u) / 4u;
}
fn block_cells(q: u32) -> vec4<u32> {
    return vec4<u32>(4u * q) + vec4<u32>(0u, 1u, 2u, 3u);
}
fn in_grid(c: vec4<u32>) -> vec4<bool> {
    return c < vec4<u32>(n_cells());
}

// x · y summed over the block's lanes in lane order (then added to the invocation's sum: the
// rounding differs from a per-cell running sum, which nothing depends on).
fn block_dot(x: vec4<f32>, y: vec4<f32>) -> f32 {
    var s = x.x * y.x;
    s += x.y * y.y;
    s += x.z * y.z;
    s += x.w * y.w;
    return s;
}

// The per-cell loops of the kernels below; each works on the blocks of invocation k (part_cells
// over n_blocks).

// r = b − A p, with Jacobi r in cg_residual and d = z = r/diag, multigrid r in the level-0
// mg_cell (see update_cells); also the level-0 operator of the multigrid hierarchy
// (conductances, diagonal). Returns this invocation's (r·z (Jacobi only), r·r, b·b, ‖D p‖²).
// Once per solve, so cell by cell.
fn start_cells(k: u32, jacobi: bool) -> vec4<f32> {
    let n = n_cells();
    var acc = vec4<f32>(0.0);
    let part = part_cells(k, n_blocks());
    for (var q = part.first; q < part.end; q += CG_WG) {
        for (var c = 4u * q; c < min(4u * q + 4u, n); c++) {
            let g = start_level0(c);
            let d = diag_at(c);
            let xp = pressure_at(c);
            let b = pressure_rhs[q][c & 3u];
            let m = neighbours(c);
            let nb = vec4<f32>(pressure_at(m.x), pressure_at(m.y), pressure_at(m.z),
                               pressure_at(m.w));
            acc += start_residual(c, b - apply_stencil(d, xp, g, nb), jacobi);
        }
    }
    return acc;
}

// Cell c of the preconditioner's level 0 (its conductances, in the buffer and the texture, and
// its diagonal); returns the conductances. Also the parcel operator's start
// (projection_parcels_cg.wgsl).
fn start_level0(c: u32) -> vec4<f32> {
    let g = conductances(cell_ij(c).x, cell_ij(c).y);
    cg_conductance[c] = g;
    textureStore(cg_conductance_fine_out, fine_texel(c), g);
    mg_diagonal[c] = diag_at(c);
    return g;
}

// Cell c's starting residual r: Jacobi's r and d = z, or multigrid's mg_cell; returns the cell's
// (r·z (Jacobi only), r·r, b·b, (D p)²).
fn start_residual(c: u32, r: f32, jacobi: bool) -> vec4<f32> {
    let q = c >> 2u;
    let d = diag_at(c);
    var rz = 0.0;
    if (jacobi) {
        cg_residual[q][c & 3u] = r;
        let z = r / d;
        cg_direction[q][c & 3u] = z;
        rz = r * z;
    } else {
        mg_cell[c] = mg_cell_of(r, d);
    }
    let b = pressure_rhs[q][c & 3u];
    let dp = d * pressure_at(c);
    return vec4<f32>(rz, r * r, b * b, dp * dp);
}

// The start's partial sums of invocation k.
fn write_start_partials(k: u32, acc: vec4<f32>, jacobi: bool) {
    if (jacobi) {
        cg_partials[PLANE_RZ * CG_PARTS + k] = acc.x;
    }
    cg_partials[PLANE_RR * CG_PARTS + k] = acc.y;
    cg_partials[PLANE_BB * CG_PARTS + k] = acc.z;
    cg_partials[PLANE_DP * CG_PARTS + k] = acc.w;
}

// d = z (multigrid start); zero in the padding.
fn direction_from_preconditioned(k: u32) {
    let part = part_cells(k, n_blocks());
    for (var q = part.first; q < part.end; q += CG_WG) {
        cg_direction[q] = preconditioned_block(q);
    }
}

// z (level 0 of cg_preconditioned, one f32 per cell) of block q, zero in the padding (the
// entries past n belong to level 1).
fn preconditioned_block(q: u32) -> vec4<f32> {
    let c = block_cells(q);
    let k = min(c, vec4<u32>(n_cells() - 1u));
    let z = vec4<f32>(cg_preconditioned[k.x], cg_preconditioned[k.y], cg_preconditioned[k.z],
                      cg_preconditioned[k.w]);
    return select(vec4<f32>(0.0), z, in_grid(c));
}

// Ad = A d, a block at a time; returns this invocation's part of d·Ad. The block's own four
// values give the inner west/east neighbours; the outer two and the south/north rows (not
// aligned to blocks when nx is not a multiple of four) are loaded per cell.
fn apply_cells(k: u32) -> f32 {
    let n = n_cells();
    let nq = n_blocks();
    let nx = params.nx;
    var dad = 0.0;
    let part = part_cells(k, nq);
    for (var q = part.first; q < part.end; q += CG_WG) {
        let c = block_cells(q);
        let live = in_grid(c);
        let cc = min(c, vec4<u32>(n - 1u));
        let d = cg_direction[q];
        // West of the first cell: the last of block q − 1 (at q = 0 there is none, conductance 0);
        // east of the last: the first of block q + 1 (clamped likewise).
        let west = vec4<f32>(select(cg_direction[max(q, 1u) - 1u].w, d.x, q == 0u), d.x, d.y,
                             d.z);
        let east = vec4<f32>(d.y, d.z, d.w, cg_direction[min(q + 1u, nq - 1u)].x);
        let sk = max(cc, vec4<u32>(nx)) - vec4<u32>(nx);
        let nk = min(cc + vec4<u32>(nx), vec4<u32>(n - 1u));
        let south = vec4<f32>(direction_at(sk.x), direction_at(sk.y), direction_at(sk.z),
                              direction_at(sk.w));
        let north = vec4<f32>(direction_at(nk.x), direction_at(nk.y), direction_at(nk.z),
                              direction_at(nk.w));
        let g0 = fine_conductance(cc.x);
        let g1 = fine_conductance(cc.y);
        let g2 = fine_conductance(cc.z);
        let g3 = fine_conductance(cc.w);
        // Per lane exactly apply_stencil's operations.
        var ad = pressure_diag[q] * d;
        ad -= vec4<f32>(g0.x, g1.x, g2.x, g3.x) * west;
        ad -= vec4<f32>(g0.y, g1.y, g2.y, g3.y) * east;
        ad -= vec4<f32>(g0.z, g1.z, g2.z, g3.z) * south;
        ad -= vec4<f32>(g0.w, g1.w, g2.w, g3.w) * north;
        ad = select(vec4<f32>(0.0), ad, live);
        cg_operator[q] = ad;
        dad += block_dot(d, ad);
    }
    return dad;
}

// p += α d; r −= α Ad; returns this invocation's (r·z (Jacobi only), r·r). Jacobi keeps r in
// cg_residual; multigrid keeps it in the level-0 mg_cell (b = r, ω r / D, D), which already
// holds D: one vector load and store per cell instead of separate r and D traffic.
fn update_cells(k: u32, alpha: f32, jacobi: bool) -> vec2<f32> {
    var rz = 0.0;
    var rr = 0.0;
    let n = n_cells();
    let part = part_cells(k, n_blocks());
    for (var q = part.first; q < part.end; q += CG_WG) {
        pressure[q] += alpha * cg_direction[q];
        let ad = cg_operator[q];
        if (jacobi) {
            let r = cg_residual[q] - alpha * ad;
            cg_residual[q] = r;
            // Padding: r = 0, diag = 0; keep its 0/0 out of the sum.
            let z = select(vec4<f32>(0.0), r / pressure_diag[q], in_grid(block_cells(q)));
            rz += block_dot(r, z);
            rr += block_dot(r, r);
        } else {
            let c = 4u * q;
            for (var t = 0u; t < 4u; t++) {
                if (c + t < n) {
                    let m = mg_cell[c + t];
                    let r = m.x - alpha * ad[t];
                    mg_cell[c + t] = mg_cell_of(r, m.z);
                    rr += r * r;
                }
            }
        }
    }
    return vec2<f32>(rz, rr);
}

// d = z + β d (zero in the padding).
fn direction_cells(k: u32, beta: f32, jacobi: bool) {
    let part = part_cells(k, n_blocks());
    for (var q = part.first; q < part.end; q += CG_WG) {
        var z: vec4<f32>;
        if (jacobi) {
            z = select(vec4<f32>(0.0), cg_residual[q] / pressure_diag[q], in_grid(block_cells(q)));
        } else {
            z = preconditioned_block(q);
        }
        cg_direction[q] = z + beta * cg_direction[q];
    }
}

// The starting scalars from the sums (r·z, r·r, b·b, ‖D p₀‖²) and the settings in s: the
// stopping threshold max(tol ‖b‖, ROUNDOFF_FLOOR ε32 ‖D p₀‖), squared, and whether the solve is
// already done.
fn start_scalars(settings: CgScalars, sums: vec4<f32>) -> CgScalars {
    var s = settings;
    s.rz = sums.x;
    s.rr = sums.y;
    s.bb = sums.z;
    s.dp2 = sums.w;
    s.stop2 = max(s.tolerance * s.tolerance * s.bb, ROUNDOFF_FLOOR_EPS * ROUNDOFF_FLOOR_EPS * s.dp2);
    s.iterations = 0u;
    s.beta = 0.0;
    s.dad = 0.0;
    s.alpha = 0.0;
    s.done = select(0u, 1u, s.bb == 0.0 || s.rr <= s.stop2 || s.max_iterations == 0u);
    return s;
}

// After the update: the iteration count, β = rz_new / rz, and the stop test.
fn next_scalars(settings: CgScalars, rz: f32, rr: f32) -> CgScalars {
    var s = settings;
    s.iterations += 1u;
    s.beta = rz / s.rz;
    s.rz = rz;
    s.rr = rr;
    if (rr <= s.stop2 || s.iterations >= s.max_iterations || is_nan(rr)) {
        s.done = 1u;
    }
    return s;
}

// r = b − A p (see start_cells); partials of r·z (Jacobi), r·r, b·b, ‖D p‖².
@compute @workgroup_size(CG_WG)
fn cg_start(@builtin(global_invocation_id) gid: vec3<u32>) {
    let k = gid.x;
    let jacobi = cg[k].preconditioner == PRECONDITIONER_JACOBI;
    write_start_partials(k, start_cells(k, jacobi), jacobi);
}

// Every invocation: the starting scalars (start_scalars); with multigrid also d = z.
@compute @workgroup_size(CG_WG)
fn cg_start_scalars(@builtin(global_invocation_id) gid: vec3<u32>) {
    let k = gid.x;
    let sums = vec4<f32>(sum_plane(PLANE_RZ), sum_plane(PLANE_RR), sum_plane(PLANE_BB),
                         sum_plane(PLANE_DP));
    let s = start_scalars(cg[k], sums);
    cg[k] = s;
    if (s.preconditioner == PRECONDITIONER_MULTIGRID) {
        direction_from_preconditioned(k);
    }
}

// A d and the partials of d·Ad.
@compute @workgroup_size(CG_WG)
fn cg_apply(@builtin(global_invocation_id) gid: vec3<u32>) {
    let k = gid.x;
    if (cg[k].done != 0u) {
        return;
    }
    cg_partials[PLANE_DAD * CG_PARTS + k] = apply_cells(k);
}

// α = rz / d·Ad; p += α d; r −= α Ad; partials of r·r, and of r·z for Jacobi.
@compute @workgroup_size(CG_WG)
fn cg_update(@builtin(global_invocation_id) gid: vec3<u32>) {
    let k = gid.x;
    var s = cg[k];
    if (s.done != 0u) {
        return;
    }
    let dad = sum_plane(PLANE_DAD);
    s.dad = dad;
    if (!(dad > 0.0)) {
        // Breakdown (A not positive on d, or NaN): stop without counting the iteration, as the
        // CPU does.
        s.done = 1u;
        cg[k] = s;
        return;
    }
    let alpha = s.rz / dad;
    s.alpha = alpha;
    cg[k] = s;
    let jacobi = s.preconditioner == PRECONDITIONER_JACOBI;
    let sums = update_cells(k, alpha, jacobi);
    if (jacobi) {
        cg_partials[PLANE_RZ * CG_PARTS + k] = sums.x;
    }
    cg_partials[PLANE_RR * CG_PARTS + k] = sums.y;
}

// β = rz_new / rz, the iteration count, the stop test, d = z + β d.
@compute @workgroup_size(CG_WG)
fn cg_direction_update(@builtin(global_invocation_id) gid: vec3<u32>) {
    let k = gid.x;
    if (cg[k].done != 0u) {
        return;
    }
    let s = next_scalars(cg[k], sum_plane(PLANE_RZ), sum_plane(PLANE_RR));
    cg[k] = s;
    if (s.done != 0u) {
        return;
    }
    direction_cells(k, s.beta, s.preconditioner == PRECONDITIONER_JACOBI);
}
