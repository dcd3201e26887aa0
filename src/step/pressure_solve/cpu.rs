//! Pass 4b, `pressure_solve`: preconditioned conjugate gradients for the pressure (CPU twin of
//! `pressure_solve.wgsl`; the multigrid preconditioner is `crate::cpu::multigrid`). Dot
//! products accumulate in f64 here; the GPU sums f32 partials in a fixed order.

use crate::cg::stopping_residual;
use crate::cpu::multigrid;
use crate::grid::Grid;
use crate::multigrid::MgLevel;
use crate::numerics::Preconditioner;
use crate::state::{CgReport, Fields};

/// A five-point SPD system in the pressure equation's form: (A x)_P = diag_P x_P − Σ_faces
/// coef_f/h² x_nb (coefficients zero on boundary faces). The pressure and the packing
/// correction (`crate::cpu::packing_correction`) both solve one with this CG.
#[derive(Clone, Copy)]
pub struct System<'a> {
    pub coef_x: &'a [f32],
    pub coef_y: &'a [f32],
    pub diag: &'a [f32],
    pub rhs: &'a [f32],
}

impl<'a> System<'a> {
    /// The pressure equation's system.
    pub fn pressure(f: &'a Fields) -> System<'a> {
        System {
            coef_x: &f.pressure_coef_x,
            coef_y: &f.pressure_coef_y,
            diag: &f.pressure_diag,
            rhs: &f.pressure_rhs,
        }
    }
}

/// y = A x for the pressure matrix (the CG operator; `apply_stencil` in pressure_solve.wgsl).
pub fn pressure_apply(g: &Grid, f: &Fields, x: &[f32], y: &mut [f32]) {
    system_apply(g, &System::pressure(f), x, y)
}

/// y = A x for any [`System`].
pub fn system_apply(g: &Grid, a: &System, x: &[f32], y: &mut [f32]) {
    let (ix2, iy2) = (1.0 / (g.dx * g.dx), 1.0 / (g.dy * g.dy));
    for j in 0..g.ny {
        for i in 0..g.nx {
            let c = g.cell(i, j);
            let xp = x[c];
            let mut s = a.diag[c] * xp;
            if i > 0 {
                s -= a.coef_x[g.xface(i, j)] * ix2 * x[g.cell(i - 1, j)];
            }
            if i < g.last_column() {
                s -= a.coef_x[g.xface(i + 1, j)] * ix2 * x[g.cell(i + 1, j)];
            }
            if j > 0 {
                s -= a.coef_y[g.yface(i, j)] * iy2 * x[g.cell(i, j - 1)];
            }
            if j < g.last_row() {
                s -= a.coef_y[g.yface(i, j + 1)] * iy2 * x[g.cell(i, j + 1)];
            }
            y[c] = s;
        }
    }
}

/// Scratch vectors kept between steps so the time loop allocates nothing. `r`, `z`,
/// `conductance` and `diagonal` hold every multigrid level (level 0 first).
#[derive(Default, Clone)]
pub struct CgWork {
    r: Vec<f32>,
    z: Vec<f32>,
    d: Vec<f32>,
    ad: Vec<f32>,
    levels: Vec<MgLevel>,
    conductance: Vec<[f32; 4]>,
    diagonal: Vec<f32>,
}

/// Level-0 conductances (west, east, south, north: K/h² of the face, zero where there is no
/// neighbour), as the GPU's `conductances` computes them, and the diagonal; then the Galerkin
/// operators of the coarse levels. Jacobi needs the diagonal only.
fn mg_setup(g: &Grid, f: &System, w: &mut CgWork, preconditioner: Preconditioner) {
    if preconditioner == Preconditioner::Jacobi {
        w.diagonal[..g.n_cells()].copy_from_slice(f.diag);
        return;
    }
    let (ix2, iy2) = (1.0 / (g.dx * g.dx), 1.0 / (g.dy * g.dy));
    for j in 0..g.ny {
        for i in 0..g.nx {
            let mut k = [0.0f32; 4];
            if i > 0 {
                k[0] = f.coef_x[g.xface(i, j)] * ix2;
            }
            if i < g.last_column() {
                k[1] = f.coef_x[g.xface(i + 1, j)] * ix2;
            }
            if j > 0 {
                k[2] = f.coef_y[g.yface(i, j)] * iy2;
            }
            if j < g.last_row() {
                k[3] = f.coef_y[g.yface(i, j + 1)] * iy2;
            }
            let c = g.cell(i, j);
            w.conductance[c] = k;
            w.diagonal[c] = f.diag[c];
        }
    }
    for l in 1..w.levels.len() {
        let (fine, coarse) = (w.levels[l - 1], w.levels[l]);
        multigrid::mg_coarsen(&fine, &coarse, &mut w.conductance, &mut w.diagonal);
    }
}

/// z = M r for the chosen preconditioner.
fn precondition(w: &mut CgWork, preconditioner: Preconditioner, n: usize) {
    match preconditioner {
        Preconditioner::Jacobi => {
            for c in 0..n {
                w.z[c] = w.r[c] / w.diagonal[c];
            }
        }
        Preconditioner::Multigrid => {
            multigrid::v_cycle(&w.levels, &w.conductance, &w.diagonal, &mut w.r, &mut w.z)
        }
    }
}

fn dot(a: &[f32], b: &[f32]) -> f64 {
    a.iter().zip(b).map(|(&x, &y)| x as f64 * y as f64).sum()
}

/// The CG scalars both backends carry (the GPU's `CgScalars`, in f64 here).
#[derive(Clone, Copy, Debug, Default)]
struct Scalars {
    rz: f64,
    rr: f64,
    stop: f64,
}

/// `cg_start` (+ the V-cycle and `cg_start_scalars`): r = b − A p, d = z = M r; returns r·z,
/// r·r.
fn cg_start(
    g: &Grid,
    a: &System,
    apply: &dyn Fn(&[f32], &mut [f32]),
    x: &[f32],
    w: &mut CgWork,
    preconditioner: Preconditioner,
) -> (f64, f64) {
    let n = g.n_cells();
    apply(x, &mut w.ad);
    for c in 0..n {
        w.r[c] = a.rhs[c] - w.ad[c];
    }
    precondition(w, preconditioner, n);
    w.d.copy_from_slice(&w.z[..n]);
    (dot(&w.r[..n], &w.z[..n]), dot(&w.r[..n], &w.r[..n]))
}

/// `cg_apply`: Ad; returns d·Ad.
fn cg_apply(apply: &dyn Fn(&[f32], &mut [f32]), w: &mut CgWork) -> f64 {
    apply(&w.d, &mut w.ad);
    dot(&w.d, &w.ad)
}

/// `cg_update`: p += α d, r −= α Ad; returns r·r.
fn cg_update(x: &mut [f32], w: &mut CgWork, alpha: f32) -> f64 {
    let n = w.d.len();
    for (c, xc) in x.iter_mut().enumerate().take(n) {
        *xc += alpha * w.d[c];
        w.r[c] -= alpha * w.ad[c];
    }
    dot(&w.r[..n], &w.r[..n])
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
/// `pressure_solve.wgsl`.
pub fn pressure_solve(
    g: &Grid,
    f: &mut Fields,
    w: &mut CgWork,
    tol: f32,
    max_iter: u32,
    check_interval: u32,
    preconditioner: Preconditioner,
) -> CgReport {
    let a = System {
        coef_x: &f.pressure_coef_x,
        coef_y: &f.pressure_coef_y,
        diag: &f.pressure_diag,
        rhs: &f.pressure_rhs,
    };
    system_solve(
        g,
        &a,
        &mut f.pressure,
        w,
        tol,
        max_iter,
        check_interval,
        preconditioner,
    )
}

/// Solve A x = b in place on `x` (warm start): the CG of [`pressure_solve`] for any [`System`].
#[allow(clippy::too_many_arguments)]
pub fn system_solve(
    g: &Grid,
    a: &System,
    x: &mut [f32],
    w: &mut CgWork,
    tol: f32,
    max_iter: u32,
    _check_interval: u32,
    preconditioner: Preconditioner,
) -> CgReport {
    let apply = |x: &[f32], y: &mut [f32]| system_apply(g, a, x, y);
    operator_solve(g, a, &apply, x, w, (tol, max_iter), preconditioner)
}

/// The same CG on another operator `apply` (y = A x), `a` giving the right-hand side and the
/// preconditioner's system (its diagonal for Jacobi, its five-point operator for the multigrid
/// V-cycle): the projection's parcel operator, preconditioned by a five-point approximation.
pub fn operator_solve(
    g: &Grid,
    a: &System,
    apply: &dyn Fn(&[f32], &mut [f32]),
    x: &mut [f32],
    w: &mut CgWork,
    (tol, max_iter): (f32, u32),
    preconditioner: Preconditioner,
) -> CgReport {
    let n = g.n_cells();
    if w.levels.first().map(|l| (l.nx as usize, l.ny as usize)) != Some((g.nx, g.ny)) {
        w.levels = crate::multigrid::levels(g.nx as u32, g.ny as u32);
    }
    let total = crate::multigrid::total_cells(&w.levels);
    for v in [&mut w.r, &mut w.z, &mut w.diagonal] {
        v.resize(total, 0.0);
    }
    w.conductance.resize(total, [0.0; 4]);
    for v in [&mut w.d, &mut w.ad] {
        v.resize(n, 0.0);
    }
    let b_norm = dot(a.rhs, a.rhs).sqrt();
    if b_norm == 0.0 {
        x.fill(0.0);
        return CgReport {
            iterations: 0,
            relative_residual: 0.0,
            converged: true,
        };
    }
    // cg_start_scalars: the stopping threshold from ‖b‖ and ‖D p₀‖.
    let diag_p: f64 = (0..n)
        .map(|c| (a.diag[c] as f64 * x[c] as f64).powi(2))
        .sum::<f64>()
        .sqrt();
    mg_setup(g, a, w, preconditioner);
    let (rz, rr) = cg_start(g, a, apply, x, w, preconditioner);
    let mut s = Scalars {
        rz,
        rr,
        stop: stopping_residual(tol, b_norm, diag_p),
    };
    let mut it = 0u32;
    while it < max_iter && s.rr.sqrt() > s.stop {
        let dad = cg_apply(apply, w);
        // Breakdown (A not positive on d) or NaN: stop, as the device does.
        if dad.is_nan() || dad <= 0.0 {
            break;
        }
        s.rr = cg_update(x, w, (s.rz / dad) as f32);
        it += 1;
        if s.rr.sqrt() <= s.stop {
            break;
        }
        precondition(w, preconditioner, n);
        let rz_new = dot(&w.r[..n], &w.z[..n]);
        let beta = (rz_new / s.rz) as f32;
        s.rz = rz_new;
        cg_direction_update(w, beta);
    }
    let r_norm = s.rr.sqrt();
    CgReport {
        iterations: it,
        relative_residual: (r_norm / b_norm) as f32,
        converged: r_norm <= s.stop,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::init::SplitMix64;

    /// A pressure system like the bed's: face coefficients spread over two decades, walls and
    /// inlet closed, outlet on top; b = A p* for a random p* (kPa-sized), so that an f32 p can
    /// resolve the tolerance (a rough b has a smooth solution whose rounding alone leaves a
    /// residual above 1e-6).
    fn random_system(g: &Grid, seed: u64) -> Fields {
        let mut f = Fields::new(g);
        let mut rng = SplitMix64(seed);
        let coef = |rng: &mut SplitMix64| 1e-5 * 10f32.powf(2.0 * rng.next_f64() as f32 - 1.0);
        for j in 0..g.ny {
            for i in 1..g.nx {
                f.pressure_coef_x[g.xface(i, j)] = coef(&mut rng);
            }
        }
        for j in 1..=g.ny {
            for i in 0..g.nx {
                f.pressure_coef_y[g.yface(i, j)] = coef(&mut rng);
            }
        }
        for j in 0..g.ny {
            for i in 0..g.nx {
                let c = g.cell(i, j);
                let kx = f.pressure_coef_x[g.xface(i, j)] + f.pressure_coef_x[g.xface(i + 1, j)];
                let top = if j == g.last_row() { 2.0 } else { 1.0 };
                let ky =
                    f.pressure_coef_y[g.yface(i, j)] + top * f.pressure_coef_y[g.yface(i, j + 1)];
                f.pressure_diag[c] = kx / (g.dx * g.dx) + ky / (g.dy * g.dy);
                f.pressure[c] = 1e3 * (rng.next_f64() as f32 - 0.5);
            }
        }
        let mut b = vec![0.0; g.n_cells()];
        pressure_apply(g, &f, &f.pressure, &mut b);
        f.pressure_rhs = b;
        f.pressure.fill(0.0);
        f
    }

    /// Both preconditioners reach the tolerance (true residual, recomputed in f64 against the
    /// f32 operator); multigrid in a fraction of Jacobi's iterations.
    #[test]
    fn multigrid_and_jacobi_pcg_converge_multigrid_much_faster() {
        let g = Grid::new(45, 70, 0.25, 0.35, 0.005);
        let f0 = random_system(&g, 3);
        let mut iterations = Vec::new();
        for pc in [Preconditioner::Jacobi, Preconditioner::Multigrid] {
            let mut f = f0.clone();
            let mut w = CgWork::default();
            let rep = pressure_solve(&g, &mut f, &mut w, 1e-6, 5000, 1, pc);
            let mut ap = vec![0.0; g.n_cells()];
            pressure_apply(&g, &f, &f.pressure, &mut ap);
            let r: f64 = (0..g.n_cells())
                .map(|c| (f.pressure_rhs[c] as f64 - ap[c] as f64).powi(2))
                .sum::<f64>()
                .sqrt();
            let b = dot(&f.pressure_rhs, &f.pressure_rhs).sqrt();
            assert!(rep.converged, "{pc:?}: {rep:?}");
            // An f32 p cannot carry a residual below its own rounding, ~ε ‖D p‖ (a rough random
            // b gives a smooth p with ‖D p‖ ≫ ‖b‖), and the recursive residual CG tests drifts
            // from the true one by about that: the bound is tol + 2 × that floor.
            let dp: f64 = (0..g.n_cells())
                .map(|c| (f.pressure_diag[c] as f64 * f.pressure[c] as f64).powi(2))
                .sum::<f64>()
                .sqrt();
            let bound = 1e-6 + 2.0 * f32::EPSILON as f64 * dp / b;
            println!(
                "{pc:?}: {rep:?}, true residual {:.3e}, bound {bound:.3e}",
                r / b
            );
            assert!(
                r / b <= bound,
                "{pc:?}: true relative residual {} > {bound}",
                r / b
            );
            iterations.push(rep.iterations);
        }
        println!(
            "jacobi {} vs multigrid {} iterations",
            iterations[0], iterations[1]
        );
        assert!(5 * iterations[1] <= iterations[0], "{iterations:?}");
    }
}
