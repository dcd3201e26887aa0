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

/// Solve A p = b in place on `f.pressure` (warm start), stopping at the first iteration whose
/// residual is below [`stopping_residual`] (tested every iteration, as the GPU does on the
/// device; `_check_interval` only sets how often the GPU host reads the result back). The
/// reported relative residual is ‖r‖/‖b‖.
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
    let diag_p: f64 = (0..n)
        .map(|c| (f.pressure_diag[c] as f64 * f.pressure[c] as f64).powi(2))
        .sum::<f64>()
        .sqrt();
    let stop = stopping_residual(tol, b_norm, diag_p);
    pressure_apply(g, f, &f.pressure, &mut w.ad);
    for c in 0..n {
        w.r[c] = f.pressure_rhs[c] - w.ad[c];
        w.z[c] = w.r[c] / f.pressure_diag[c];
        w.d[c] = w.z[c];
    }
    let mut rz = dot(&w.r, &w.z);
    let mut r_norm = dot(&w.r, &w.r).sqrt();
    let mut it = 0u32;
    while it < max_iter && r_norm > stop {
        pressure_apply(g, f, &w.d, &mut w.ad);
        let dad = dot(&w.d, &w.ad);
        if dad <= 0.0 {
            break;
        }
        let alpha = (rz / dad) as f32;
        for c in 0..n {
            f.pressure[c] += alpha * w.d[c];
            w.r[c] -= alpha * w.ad[c];
            w.z[c] = w.r[c] / f.pressure_diag[c];
        }
        it += 1;
        r_norm = dot(&w.r, &w.r).sqrt();
        let rz_new = dot(&w.r, &w.z);
        let beta = (rz_new / rz) as f32;
        rz = rz_new;
        for c in 0..n {
            w.d[c] = w.z[c] + beta * w.d[c];
        }
    }
    CgReport {
        iterations: it,
        relative_residual: (r_norm / b_norm) as f32,
        converged: r_norm <= stop,
    }
}
