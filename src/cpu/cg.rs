//! Pass 4b, Jacobi-preconditioned conjugate gradients for the pressure (CPU twin of
//! `shaders/cg.wgsl`). Dot products accumulate in f64 here; the GPU reduces pairwise in f32.

use super::gas::pressure_apply;
use crate::grid::Grid;
use crate::state::{CgReport, Fields};

/// Scratch vectors kept between steps so the time loop allocates nothing.
#[derive(Default, Clone)]
pub struct CgWork {
    r: Vec<f32>,
    z: Vec<f32>,
    d: Vec<f32>,
    ad: Vec<f32>,
}

fn dot(a: &[f32], b: &[f32]) -> f64 {
    a.iter().zip(b).map(|(&x, &y)| x as f64 * y as f64).sum()
}

/// Round-off floor factor: the residual of an f32 operator applied to p cannot be resolved below
/// about ε32 ‖|A||p|‖ ≈ 2 ε32 ‖D p‖ (D the diagonal); iterating past a few times that refines
/// noise, not the solution. The stopping test is ‖r‖ ≤ max(tol ‖b‖, FLOOR · ε32 ‖D p₀‖).
pub const ROUNDOFF_FLOOR: f32 = 8.0;

/// The residual norm at which a solve stops (shared by both backends).
pub fn stopping_residual(tol: f32, b_norm: f64, diag_p_norm: f64) -> f64 {
    (tol as f64 * b_norm).max(ROUNDOFF_FLOOR as f64 * f32::EPSILON as f64 * diag_p_norm)
}

/// The CG scalars both backends carry (the GPU's `CgScalars`, in f64 here).
#[derive(Clone, Copy, Debug, Default)]
struct Scalars {
    rz: f64,
    rr: f64,
    stop: f64,
}

/// `cg_start`: r = b − A p, d = z = r/diag; returns r·z, r·r.
fn cg_start(g: &Grid, f: &Fields, w: &mut CgWork) -> (f64, f64) {
    pressure_apply(g, f, &f.pressure, &mut w.ad);
    for c in 0..g.n_cells() {
        w.r[c] = f.pressure_rhs[c] - w.ad[c];
        w.z[c] = w.r[c] / f.pressure_diag[c];
        w.d[c] = w.z[c];
    }
    (dot(&w.r, &w.z), dot(&w.r, &w.r))
}

/// `cg_apply`: Ad; returns d·Ad.
fn cg_apply(g: &Grid, f: &Fields, w: &mut CgWork) -> f64 {
    pressure_apply(g, f, &w.d, &mut w.ad);
    dot(&w.d, &w.ad)
}

/// `cg_update`: p += α d, r −= α Ad, z = r/diag; returns r·z, r·r.
fn cg_update(f: &mut Fields, w: &mut CgWork, alpha: f32) -> (f64, f64) {
    for c in 0..w.r.len() {
        f.pressure[c] += alpha * w.d[c];
        w.r[c] -= alpha * w.ad[c];
        w.z[c] = w.r[c] / f.pressure_diag[c];
    }
    (dot(&w.r, &w.z), dot(&w.r, &w.r))
}

/// `cg_direction_update`: d = z + β d.
fn cg_direction_update(w: &mut CgWork, beta: f32) {
    for c in 0..w.d.len() {
        w.d[c] = w.z[c] + beta * w.d[c];
    }
}

/// Solve A p = b in place on `f.pressure` (warm start), stopping at the first iteration whose
/// residual is below [`stopping_residual`] (tested every iteration, as the GPU does on the
/// device; `_check_interval` only sets how often the GPU host reads the result back). The
/// reported relative residual is ‖r‖/‖b‖. The steps are named after the WGSL entry points of
/// `shaders/pressure_solve.wgsl`.
pub fn pressure_solve(
    g: &Grid,
    f: &mut Fields,
    w: &mut CgWork,
    tol: f32,
    max_iter: u32,
    _check_interval: u32,
) -> CgReport {
    let n = g.n_cells();
    for v in [&mut w.r, &mut w.z, &mut w.d, &mut w.ad] {
        v.resize(n, 0.0);
    }
    let b_norm = dot(&f.pressure_rhs, &f.pressure_rhs).sqrt();
    if b_norm == 0.0 {
        f.pressure.fill(0.0);
        return CgReport {
            iterations: 0,
            relative_residual: 0.0,
            converged: true,
        };
    }
    // cg_start_scalars: the stopping threshold from ‖b‖ and ‖D p₀‖.
    let diag_p: f64 = (0..n)
        .map(|c| (f.pressure_diag[c] as f64 * f.pressure[c] as f64).powi(2))
        .sum::<f64>()
        .sqrt();
    let (rz, rr) = cg_start(g, f, w);
    let mut s = Scalars {
        rz,
        rr,
        stop: stopping_residual(tol, b_norm, diag_p),
    };
    let mut it = 0u32;
    while it < max_iter && s.rr.sqrt() > s.stop {
        let dad = cg_apply(g, f, w);
        // Breakdown (A not positive on d) or NaN: stop, as the device does.
        if dad.is_nan() || dad <= 0.0 {
            break;
        }
        let (rz_new, rr) = cg_update(f, w, (s.rz / dad) as f32);
        it += 1;
        let beta = (rz_new / s.rz) as f32;
        s.rz = rz_new;
        s.rr = rr;
        if s.rr.sqrt() <= s.stop {
            break;
        }
        cg_direction_update(w, beta);
    }
    let r_norm = s.rr.sqrt();
    CgReport {
        iterations: it,
        relative_residual: (r_norm / b_norm) as f32,
        converged: r_norm <= s.stop,
    }
}
