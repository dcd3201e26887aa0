// common.wgsl — composed after the generated prelude (src/gpu/interface.rs: the `Params`,
// `CgScalars` and `MgLevel` structs and the constants shared with Rust) and before every pass
// file (src/gpu/mod.rs `compose`).
//
// Holds the helpers every kernel uses: the `params` binding, exact conversions, the fixed-point
// CIC kernel and the grid operators. Kernels index through the grid operators, never through a
// raw `i + j * nx` (SPEC §1: 3D must be addable here).
//
// The kernels are shaped for lavapipe, the CPU Vulkan driver they are measured on: there a storage
// load at a per-lane address is a loop over the SIMD lanes, a texel fetch is vector code, an
// atomic under a branch loops over the lanes, and a dispatch waits for all of its threads. So the
// passes load less and dispatch less (docs/decisions/0018, numbers in docs/benchmarks.md).

// Every pass binds the parameters at group 0, binding 0.
@group(0) @binding(0) var<uniform> params: Params;
// The same parameters as storage, read by every branch and loop bound that depends on
// parameters alone. lavapipe compiles a kernel again at each dispatch with the uniforms such a
// branch reads inlined, and keeps every copy (0.3-0.7 MB a dispatch); a storage value is not
// inlined (docs/decisions/0025, tests/gpu_memory.rs). Arithmetic reads the uniform: faster there.
@group(0) @binding(28) var<storage, read> storage_params: Params;

// Limits of i32 (WGSL has no such constants).
const I32_MIN: i32 = -2147483647 - 1;
const I32_MAX: i32 = 2147483647;

// ---- grid index helpers (src/grid/mod.rs) ----

fn n_cells() -> u32 {
    return params.nx * params.ny;
}
fn n_xfaces() -> u32 {
    return (params.nx + 1u) * params.ny;
}
fn n_yfaces() -> u32 {
    return params.nx * (params.ny + 1u);
}
// Cell (i, j).
fn cell(i: u32, j: u32) -> u32 {
    return i + j * params.nx;
}
// x-face (i, j): the west face of cell (i, j); nx + 1 per row.
fn xface(i: u32, j: u32) -> u32 {
    return i + j * (params.nx + 1u);
}
// y-face (i, j): the south face of cell (i, j); nx per row, ny + 1 rows.
fn yface(i: u32, j: u32) -> u32 {
    return i + j * params.nx;
}
// (i, j) of cell c, of x-face k and of y-face k: the inverses of cell, xface and yface.
fn cell_ij(c: u32) -> vec2<u32> {
    return vec2<u32>(c % params.nx, c / params.nx);
}
fn xface_ij(k: u32) -> vec2<u32> {
    return vec2<u32>(k % (params.nx + 1u), k / (params.nx + 1u));
}
fn yface_ij(k: u32) -> vec2<u32> {
    return vec2<u32>(k % params.nx, k / params.nx);
}
// x-face column i lies on a side wall; y-face row j is the outlet (j = 0 is the distributor).
fn xface_on_side_wall(i: u32) -> bool {
    return i == 0u || i == params.nx;
}
fn yface_is_outlet(j: u32) -> bool {
    return j == params.ny;
}
// The last column and row of cells.
fn last_column() -> u32 {
    return params.nx - 1u;
}
fn last_row() -> u32 {
    return params.ny - 1u;
}

// Flat invocation index of a 1D problem dispatched as a 2D grid of workgroups (the host splits
// dispatches above max_compute_workgroups_per_dimension into rows; see gpu::workgroups_1d).
fn linear_index(gid: vec3<u32>, nwg: vec3<u32>) -> u32 {
    return gid.x + gid.y * (nwg.x * WG);
}

// Workgroups (x, y, z) for n invocations of a device-written indirect dispatch, as the host's
// workgroups_1d with the per-dimension limit every WebGPU device has (at least one group).
fn workgroups_for(n: u32) -> vec3<u32> {
    let groups = max((n + WG - 1u) / WG, 1u);
    var x = groups;
    var y = 1u;
    if (groups > MAX_WORKGROUPS_PER_DIMENSION) {
        y = (groups + MAX_WORKGROUPS_PER_DIMENSION - 1u) / MAX_WORKGROUPS_PER_DIMENSION;
        x = (groups + y - 1u) / y;
    }
    return vec3<u32>(x, y, 1u);
}

// ---- exact conversions (bit-identical to the CPU backend) ----

// NaN and infinity tests on the bits: WGSL lets a compiler assume floats are finite, so a
// comparison such as x != x may be folded away; an integer test on the exponent may not.
fn is_nan(x: f32) -> bool {
    let b = bitcast<u32>(x);
    return (b & 0x7f800000u) == 0x7f800000u && (b & 0x007fffffu) != 0u;
}
fn is_finite(x: f32) -> bool {
    return (bitcast<u32>(x) & 0x7f800000u) != 0x7f800000u;
}

// Fold x into a max statistic of u32 atomics holding f32 bits (bit order = float order for
// x ≥ 0, start value 0 = +0.0) as the CPU's f32::max fold from 0 does: a NaN never wins,
// negative values never win, +inf does.
fn stat_max_bits(x: f32) -> u32 {
    if (is_nan(x) || x < 0.0) {
        return 0u;
    }
    return bitcast<u32>(x);
}

// Rust's `x as i32`: saturating at both ends, NaN → 0. WGSL's i32(f32) clamps to
// [-2^31, 2^31 - 128] (the largest f32 below 2^31) and leaves NaN undefined, so handle both here.
fn f32_to_i32_sat(x: f32) -> i32 {
    if (is_nan(x)) {
        return 0;
    }
    if (x >= 2147483648.0) {
        return I32_MAX;
    }
    if (x <= -2147483648.0) {
        return I32_MIN;
    }
    return i32(x);
}

// Rust's `v as f32` (round to nearest, ties to even) for any i32. WGSL leaves the rounding of an
// inexact int → float conversion to the implementation; split v = hi·2^16 + lo with both parts
// exact in f32, then hi·2^16 is exact and the one addition rounds the exact v to nearest even.
fn i32_to_f32_exact(v: i32) -> f32 {
    let hi = v >> 16u;
    let lo = v & 0xffff;
    return f32(hi) * 65536.0 + f32(lo);
}

// src/step/scatter/cpu.rs to_count: round half to even (WGSL round), then a saturating cast.
fn to_count(x: f32) -> i32 {
    return f32_to_i32_sat(round(x));
}

// Rust's i32::saturating_sub for b >= 0.
fn sat_sub_nonneg(a: i32, b: i32) -> i32 {
    if (a < I32_MIN + b) {
        return I32_MIN;
    }
    return a - b;
}

// Rust's i32::saturating_add(1).
fn sat_inc(a: i32) -> i32 {
    if (a == I32_MAX) {
        return I32_MAX;
    }
    return a + 1;
}

// ---- the parcel–grid kernel ----

struct Cic {
    // Node indices (clamped to [0, n-1]) and their integer weights (sum CIC_ONE).
    a: u32,
    b: u32,
    wa: i32,
    wb: i32,
}

// WGSL twin of src/grid/interpolation.rs cic_weights: one multiply (correctly rounded), floor, saturating cast,
// then integer arithmetic only, so the weights are bit-identical to the CPU's.
fn cic_weights(pos: f32, inv_h_fixed: f32, offset: i32, n: u32) -> Cic {
    let q = sat_sub_nonneg(f32_to_i32_sat(floor(pos * inv_h_fixed)), offset);
    let k0 = q >> CIC_BITS; // arithmetic shift on i32, as Rust's >>
    let w1 = q & (CIC_ONE - 1);
    let last = i32(n) - 1;
    var r: Cic;
    r.a = u32(clamp(k0, 0, last));
    r.b = u32(clamp(sat_inc(k0), 0, last));
    r.wa = CIC_ONE - w1;
    r.wb = w1;
    return r;
}

// A weight as a fraction in [0, 1] (src/grid/interpolation.rs weight_fraction).
fn weight_fraction(w: i32) -> f32 {
    return f32(w) * (1.0 / f32(CIC_ONE));
}

// ---- gas fraction (src/cpu/gas_fraction.rs) ----

// εg at a cell, floored so a momentarily overpacked cell keeps a finite pressure coefficient.
fn gas_fraction(eps_p: f32) -> f32 {
    return max(1.0 - eps_p, 0.05);
}

// εg on the face between two cells with solids fractions a and b.
fn face_gas_fraction(eps_a: f32, eps_b: f32) -> f32 {
    return 0.5 * (gas_fraction(eps_a) + gas_fraction(eps_b));
}

// Superficial inflow through the bottom face spanning [x_left, x_right] (m/s); src/params.rs
// Params::inflow_at: the ramped background everywhere plus, on the jet's share of the face
// (so a narrow jet keeps its flow rate), the jet's ramped excess over the background.
fn inflow_at(x_left: f32, x_right: f32) -> f32 {
    let overlap = max(min(x_right, params.jet_right) - max(x_left, params.jet_left), 0.0);
    var f = 0.0;
    if (storage_params.jet_velocity > 0.0) {
        f = overlap / (x_right - x_left);
    }
    return params.inlet_velocity * params.background_ramp
        + (params.jet_velocity - params.inlet_velocity) * params.jet_ramp * f;
}

// Bilinear weights of a point on one lattice: node indices and weight fractions per axis.
struct Lattice {
    i0: u32,
    i1: u32,
    j0: u32,
    j1: u32,
    fx0: f32,
    fx1: f32,
    fy0: f32,
    fy1: f32,
}

// The bilinear weights of a point from its per-axis CIC weights.
fn lattice(cx: Cic, cy: Cic) -> Lattice {
    var l: Lattice;
    l.i0 = cx.a;
    l.i1 = cx.b;
    l.j0 = cy.a;
    l.j1 = cy.b;
    l.fx0 = weight_fraction(cx.wa);
    l.fx1 = weight_fraction(cx.wb);
    l.fy0 = weight_fraction(cy.wa);
    l.fy1 = weight_fraction(cy.wb);
    return l;
}

// src/grid/interpolation.rs interpolate, with the four node values already loaded.
fn bilinear(l: Lattice, a00: f32, a10: f32, a01: f32, a11: f32) -> f32 {
    return l.fy0 * (l.fx0 * a00 + l.fx1 * a10) + l.fy1 * (l.fx0 * a01 + l.fx1 * a11);
}

// Side walls and distributor: a parcel that crossed one is mirrored back and bounces (normal
// restitution, tangential retention); returns (x, y, vx, vy). The outlet is the caller's.
fn wall_bounce(x: f32, y: f32, vx: f32, vy: f32) -> vec4<f32> {
    let w = params.dx * f32(params.nx);
    let h = params.dy * f32(params.ny);
    var px = x;
    var py = y;
    var nvx = vx;
    var nvy = vy;
    if (px < 0.0) {
        px = min(-px, w);
        nvx *= -params.wall_restitution;
        nvy *= params.wall_tangential;
    } else if (px > w) {
        px = max(2.0 * w - px, 0.0);
        nvx *= -params.wall_restitution;
        nvy *= params.wall_tangential;
    }
    if (py < 0.0) {
        py = min(-py, h);
        nvy *= -params.wall_restitution;
        nvx *= params.wall_tangential;
    }
    return vec4<f32>(px, py, nvx, nvy);
}
