// projection_parcels_cg.wgsl — the CG of pass 6b on the parcel operator: the start and the
// operator of pressure_solve.wgsl's Jacobi CG with K's nine-point rows on D and the identity off
// D (where the right-hand side and λ are zero, so r, z and d stay zero there). cg_start_scalars,
// cg_update and cg_direction_update are the pressure's, on the buffers the host renames
// (pressure → projection_lambda, pressure_rhs → projection_rhs, pressure_diag →
// projection_diag). CPU twin: src/cpu/projection_parcels.rs `solve`. Composed after
// pressure_solve.wgsl and multigrid.wgsl by src/gpu/packing_projection.rs.

struct Stencil {
    k: array<f32, 9>,
}

@group(0) @binding(21) var<storage, read> projection_stencil: array<Stencil>;
@group(0) @binding(22) var<storage, read> projection_on_d: array<u32>;

// x at cell c: the direction (apply) or the solution (start).
fn stencil_x(c: u32, direction: bool) -> f32 {
    if (direction) {
        return direction_at(c);
    }
    return pressure_at(c);
}

// (K x)_c in stencil order, neighbours outside the grid clamped in (their entries are zero):
// src/cpu/projection_parcels.rs stencil_row.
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

// r = b − K λ on D (0 off D), z = r / diag, d = z; partials of r·z, r·r, b·b and ‖D λ‖².
@compute @workgroup_size(CG_WG)
fn parcel_cg_start(@builtin(global_invocation_id) gid: vec3<u32>) {
    let k = gid.x;
    let n = n_cells();
    var acc = vec4<f32>(0.0);
    let part = part_cells(k, n_blocks());
    for (var q = part.first; q < part.end; q += CG_WG) {
        for (var c = 4u * q; c < min(4u * q + 4u, n); c++) {
            let d = diag_at(c);
            let b = pressure_rhs[q][c & 3u];
            var r = 0.0;
            if (projection_on_d[c] != 0u) {
                r = b - stencil_row(c, false);
            }
            cg_residual[q][c & 3u] = r;
            let z = r / d;
            cg_direction[q][c & 3u] = z;
            let dp = d * pressure_at(c);
            acc += vec4<f32>(r * z, r * r, b * b, dp * dp);
        }
    }
    cg_partials[PLANE_RZ * CG_PARTS + k] = acc.x;
    cg_partials[PLANE_RR * CG_PARTS + k] = acc.y;
    cg_partials[PLANE_BB * CG_PARTS + k] = acc.z;
    cg_partials[PLANE_DP * CG_PARTS + k] = acc.w;
}

// K d on D (0 off D) and the partials of d·Kd.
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
            var ad = 0.0;
            if (projection_on_d[c] != 0u) {
                ad = stencil_row(c, true);
            }
            cg_operator[q][c & 3u] = ad;
            dad += direction_at(c) * ad;
        }
    }
    cg_partials[PLANE_DAD * CG_PARTS + k] = dad;
}
