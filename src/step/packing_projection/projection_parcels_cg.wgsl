// projection_parcels_cg.wgsl — the CG of pass 6b on the parcel operator: the start and the
// operator of pressure_solve.wgsl's CG with K's nine-point rows and columns on D and the
// identity off D, preconditioned by one V-cycle of the five-point system the host renames in
// (pressure_coef_* → projection_coef_*, pressure_diag → projection_diag; parcel_faces in
// projection_parcels.wgsl). cg_start_scalars, cg_update, cg_direction_update and the V-cycle are
// the pressure's (pressure → projection_lambda, pressure_rhs → projection_rhs). CPU twin: parcels_cpu.rs `solve`. Composed after
// pressure_solve.wgsl and multigrid.wgsl by gpu.rs.

struct Stencil {
    k: array<f32, 9>,
}

@group(0) @binding(21) var<storage, read> projection_stencil: array<Stencil>;
@group(0) @binding(22) var<storage, read> projection_on_d: array<u32>;

// x at cell c: the direction (apply) or the solution (start); zero off D.
fn stencil_x(c: u32, direction: bool) -> f32 {
    if (projection_on_d[c] == 0u) {
        return 0.0;
    }
    if (direction) {
        return direction_at(c);
    }
    return pressure_at(c);
}

// (K x)_c over the columns on D, in stencil order, neighbours outside the grid clamped in
// (their entries are zero): parcels_cpu.rs masked_row.
fn stencil_row(c: u32, direction: bool) -> f32 {
    let ij = cell_ij(c);
    let im = max(ij.x, 1u) - 1u;
    let ip = min(ij.x + 1u, params.nx - 1u);
    let jm = max(ij.y, 1u) - 1u;
    let jp = min(ij.y + 1u, params.ny - 1u);
    let k = projection_stencil[c].k;
    var s = 0.0;
    s += k[0] * stencil_x(cell(im, jm), direction);
    s += k[1] * stencil_x(cell(ij.x, jm), direction);
    s += k[2] * stencil_x(cell(ip, jm), direction);
    s += k[3] * stencil_x(cell(im, ij.y), direction);
    s += k[4] * stencil_x(c, direction);
    s += k[5] * stencil_x(cell(ip, ij.y), direction);
    s += k[6] * stencil_x(cell(im, jp), direction);
    s += k[7] * stencil_x(cell(ij.x, jp), direction);
    s += k[8] * stencil_x(cell(ip, jp), direction);
    return s;
}

// The operator's row c: K on D's rows and columns, the identity off D
// (parcels_cpu.rs d_apply).
fn operator_row(c: u32, direction: bool) -> f32 {
    if (projection_on_d[c] != 0u) {
        return stencil_row(c, direction);
    }
    if (direction) {
        return direction_at(c);
    }
    return pressure_at(c);
}

// start_cells (pressure_solve.wgsl) with this operator: r = b − A λ, the preconditioner's
// level-0 system (conductances from the projection_coef_* the host renames in, diagonal), and
// Jacobi's d = z or multigrid's mg_cell; partials of r·z (Jacobi), r·r, b·b and ‖D λ‖².
@compute @workgroup_size(CG_WG)
fn parcel_cg_start(@builtin(global_invocation_id) gid: vec3<u32>) {
    let k = gid.x;
    let jacobi = cg[k].preconditioner == PRECONDITIONER_JACOBI;
    let n = n_cells();
    var acc = vec4<f32>(0.0);
    let part = part_cells(k, n_blocks());
    for (var q = part.first; q < part.end; q += CG_WG) {
        for (var c = 4u * q; c < min(4u * q + 4u, n); c++) {
            _ = start_level0(c);
            acc += start_residual(c, pressure_rhs[q][c & 3u] - operator_row(c, false), jacobi);
        }
    }
    write_start_partials(k, acc, jacobi);
}

// A d and the partials of d·Ad.
@compute @workgroup_size(CG_WG)
fn parcel_cg_apply(@builtin(global_invocation_id) gid: vec3<u32>) {
    let k = gid.x;
    if (cg[k].done != 0u) {
        return;
    }
    let n = n_cells();
    var dad = 0.0;
    let part = part_cells(k, n_blocks());
    for (var q = part.first; q < part.end; q += CG_WG) {
        for (var c = 4u * q; c < min(4u * q + 4u, n); c++) {
            let ad = operator_row(c, true);
            cg_operator[q][c & 3u] = ad;
            dad += direction_at(c) * ad;
        }
    }
    cg_partials[PLANE_DAD * CG_PARTS + k] = dad;
}
