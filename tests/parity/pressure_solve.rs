//! Pass 5, the pressure CG: manufactured solutions with both preconditioners, solved on each
//! backend, the step system, the multigrid hierarchy.

use super::*;
use common::backends::{make_backend, BackendKind};

/// y = A x on the CPU in f64 (the exact operator of the f32 coefficients).
fn apply_f64(params: &Params, f: &Fields, x: &[f64]) -> Vec<f64> {
    let g = params.grid();
    let (ix2, iy2) = (
        1.0 / (g.dx as f64 * g.dx as f64),
        1.0 / (g.dy as f64 * g.dy as f64),
    );
    let mut y = vec![0.0; g.n_cells()];
    for j in 0..g.ny {
        for i in 0..g.nx {
            let c = g.cell(i, j);
            let mut s = f.pressure_diag[c] as f64 * x[c];
            if i > 0 {
                s -= f.pressure_coef_x[g.xface(i, j)] as f64 * ix2 * x[g.cell(i - 1, j)];
            }
            if i + 1 < g.nx {
                s -= f.pressure_coef_x[g.xface(i + 1, j)] as f64 * ix2 * x[g.cell(i + 1, j)];
            }
            if j > 0 {
                s -= f.pressure_coef_y[g.yface(i, j)] as f64 * iy2 * x[g.cell(i, j - 1)];
            }
            if j + 1 < g.ny {
                s -= f.pressure_coef_y[g.yface(i, j + 1)] as f64 * iy2 * x[g.cell(i, j + 1)];
            }
            y[c] = s;
        }
    }
    y
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Manufactured solution: the pressure matrix of the mid-run state (variable coefficients, a
/// Dirichlet outlet row, walls), p* = a field with a few cells per half-wave plus a linear
/// part, b = A p* in f64. (A very smooth p* has ‖A p*‖ ≪ ‖D p*‖ and its f32 residual floor, printed
/// below, would sit above the tolerance.) Returns the state with b as the right-hand side and
/// p = 0, and p*.
fn manufactured_system() -> (Params, Parcels, Fields, Vec<f64>) {
    let (_, params, parcels, mut fields) = mid_run_state(150);
    let g = params.grid();
    let mut exact = vec![0.0f64; g.n_cells()];
    for j in 0..g.ny {
        for i in 0..g.nx {
            let (x, y) = g.cell_centre(i, j);
            let (x, y) = (x as f64 / g.width() as f64, y as f64 / g.height() as f64);
            let pi = std::f64::consts::PI;
            exact[g.cell(i, j)] =
                1000.0 * (7.0 * pi * x).sin() * (5.0 * pi * y).cos() + 200.0 * (1.0 - y);
        }
    }
    let b = apply_f64(&params, &fields, &exact);
    fields.pressure_rhs = b.iter().map(|&v| v as f32).collect();
    fields.pressure.iter_mut().for_each(|p| *p = 0.0);
    (params, parcels, fields, exact)
}

/// The (preconditioner, check interval) pairs the manufactured system is solved with.
const MANUFACTURED_SOLVES: [(Preconditioner, u32); 6] = [
    (Preconditioner::Jacobi, 1),
    (Preconditioner::Jacobi, 8),
    (Preconditioner::Jacobi, 64),
    (Preconditioner::Multigrid, 1),
    (Preconditioner::Multigrid, 4),
    (Preconditioner::Multigrid, 64),
];

/// The manufactured system solved on `kind` from p = 0 with each of [`MANUFACTURED_SOLVES`]:
/// ‖b − A p‖ ≤ tol ‖b‖ (checked here in f64, independently of what the backend reports), p
/// close to p*, and multigrid in far fewer iterations than Jacobi (the reason it exists).
/// Returns the iteration count of each solve, `None` where the GPU is skipped.
fn cg_solves_the_manufactured_system(kind: BackendKind, name: &str) -> Option<Vec<u32>> {
    let (params, parcels, fields, exact) = manufactured_system();
    let mut be = make_backend(kind, &params, name)?;
    be.set_params(&params).unwrap();
    let b: Vec<f64> = fields.pressure_rhs.iter().map(|&v| v as f64).collect();
    // An f32 pressure cannot carry a residual below the rounding of p itself: |δp| ≤ ε/2 |p*|
    // per cell gives ‖A δp‖ up to ~ε ‖D p*‖ (D the diagonal), relative to ‖b‖:
    let dp: Vec<f64> = exact
        .iter()
        .zip(&fields.pressure_diag)
        .map(|(p, d)| p * *d as f64)
        .collect();
    let floor = f32::EPSILON as f64 * norm(&dp) / norm(&b);
    println!("f32 residual floor of this system: {floor:.3e}");
    let tol = 1e-6f32;
    let mut iterations = Vec::new();
    for (pc, k) in MANUFACTURED_SOLVES {
        be.upload(&parcels, &fields).unwrap();
        let rep = be
            .pressure_solve(crate::common::cg(tol, 2000, k), pc)
            .unwrap();
        iterations.push(rep.iterations);
        let (_, f) = download(be.as_mut());
        let p: Vec<f64> = f.pressure.iter().map(|&v| v as f64).collect();
        let ap = apply_f64(&params, &fields, &p);
        let r: Vec<f64> = b.iter().zip(&ap).map(|(b, a)| b - a).collect();
        let rel = norm(&r) / norm(&b);
        let err: Vec<f64> = p.iter().zip(&exact).map(|(a, b)| a - b).collect();
        let rel_err = norm(&err) / norm(&exact);
        println!(
            "{kind:?} {pc:?}, check interval {k}: {} iterations, reported {:.3e}, true residual {rel:.3e}, error {rel_err:.3e}",
            rep.iterations, rep.relative_residual
        );
        assert!(rep.converged, "{kind:?} CG did not converge: {rep:?}");
        // The recursively updated residual the solver tests drifts from the true one by about
        // the f32 floor above; the true residual must be within tol plus twice that floor.
        let bound = tol as f64 + 2.0 * floor;
        assert!(
            rel <= bound,
            "{kind:?}: true residual {rel:e} above tol + 2 × floor = {bound:e}"
        );
        // The error is at most κ times the residual; with a smooth p* it is far smaller.
        assert!(rel_err < 1e-3, "{kind:?}: solution error {rel_err:e}");
    }
    let count = |p: Preconditioner| {
        let k = MANUFACTURED_SOLVES.iter().position(|s| s.0 == p).unwrap();
        iterations[k]
    };
    let (jacobi, multigrid) = (
        count(Preconditioner::Jacobi),
        count(Preconditioner::Multigrid),
    );
    // Measured 127 vs 10 on lavapipe; a V-cycle costs about three Jacobi iterations, so below a
    // fifth of the count it pays for itself with room.
    assert!(
        5 * multigrid <= jacobi,
        "{kind:?}: multigrid {multigrid} iterations vs Jacobi {jacobi}"
    );
    Some(iterations)
}

#[test]
fn cpu_cg_solves_a_manufactured_system() {
    cg_solves_the_manufactured_system(BackendKind::Cpu, "cpu_cg");
}

/// The device CG on the manufactured system, and at a check interval of 1 (where both stop at
/// the same iteration) in the CPU's number of iterations.
#[test]
fn device_cg_solves_a_manufactured_system() {
    let Some(gpu) = cg_solves_the_manufactured_system(BackendKind::Gpu, "device_cg") else {
        return;
    };
    let cpu = cg_solves_the_manufactured_system(BackendKind::Cpu, "device_cg").unwrap();
    for (k, (pc, interval)) in MANUFACTURED_SOLVES.iter().enumerate() {
        if *interval == 1 {
            println!("{pc:?}: gpu {} vs cpu {} iterations", gpu[k], cpu[k]);
            // Same algorithm, f32 vs f64 dot products: iteration counts agree to a few percent.
            let (a, c) = (gpu[k] as f64, cpu[k] as f64);
            assert!(
                (a - c).abs() <= 0.1 * c + 2.0,
                "{pc:?}: gpu {a} vs cpu {c} iterations"
            );
        }
    }
}

/// Face coefficients spread over two decades (walls and inlet closed, outlet on top, whose
/// half cell doubles the top face) and the diagonal they give.
fn random_operator(g: &fluidbed::grid::Grid, f: &mut Fields, rng: &mut common::rng::Rng) {
    let mut coef = || 1e-5 * 10f32.powf(2.0 * rng.next_f64() as f32 - 1.0);
    for j in 0..g.ny {
        for i in 1..g.nx {
            f.pressure_coef_x[g.xface(i, j)] = coef();
        }
    }
    for j in 1..=g.ny {
        for i in 0..g.nx {
            f.pressure_coef_y[g.yface(i, j)] = coef();
        }
    }
    for j in 0..g.ny {
        for i in 0..g.nx {
            let kx = f.pressure_coef_x[g.xface(i, j)] + f.pressure_coef_x[g.xface(i + 1, j)];
            let top = if j + 1 == g.ny { 2.0 } else { 1.0 };
            let ky = f.pressure_coef_y[g.yface(i, j)] + top * f.pressure_coef_y[g.yface(i, j + 1)];
            f.pressure_diag[g.cell(i, j)] = kx / (g.dx * g.dx) + ky / (g.dy * g.dy);
        }
    }
}

/// A pressure system like the bed's on the CPU unit test's 45 × 70 grid, over the bubbling
/// bed's domain (11 × 10 mm cells; the unit test's 5 mm ones would leave the case's probes
/// outside): face coefficients spread over two decades, walls and inlet closed, outlet on top;
/// b = A p* for a random kPa-sized p* (a rough p* keeps ‖D p*‖ near ‖b‖, so an f32 p can
/// resolve the tolerance). Returns the parameters, parcels, the state with p = 0, and p*.
fn random_bed_system() -> (Params, Parcels, Fields, Vec<f64>) {
    let case = common::reduced_bubbling_bed(&["domain.nx=45", "domain.ny=70", "bed.parcels=500"]);
    let params = Params::from_case(&case, &case_grid(&case));
    let g = params.grid();
    let mut f = Fields::new(&g);
    let mut rng = common::rng::Rng::new(3);
    random_operator(&g, &mut f, &mut rng);
    let exact: Vec<f64> = (0..g.n_cells())
        .map(|_| 1e3 * (rng.next_f64() - 0.5))
        .collect();
    f.pressure_rhs = apply_f64(&params, &f, &exact)
        .iter()
        .map(|&v| v as f32)
        .collect();
    (params, seed_parcels(&case), f, exact)
}

/// Both preconditioners reach the tolerance on [`random_bed_system`] (true residual,
/// recomputed in f64), multigrid in a fraction of Jacobi's iterations: the device twin of the
/// CPU unit test `multigrid_and_jacobi_pcg_converge_multigrid_much_faster`
/// (src/step/pressure_solve/cpu.rs), written once for both backends.
fn pcg_converges_multigrid_much_faster(kind: BackendKind, name: &str) {
    let (params, parcels, fields, exact) = random_bed_system();
    let Some(mut be) = make_backend(kind, &params, name) else {
        return;
    };
    be.set_params(&params).unwrap();
    let b: Vec<f64> = fields.pressure_rhs.iter().map(|&v| v as f64).collect();
    let mut iterations = Vec::new();
    for pc in [Preconditioner::Jacobi, Preconditioner::Multigrid] {
        be.upload(&parcels, &fields).unwrap();
        let rep = be
            .pressure_solve(crate::common::cg(1e-6, 5000, 1), pc)
            .unwrap();
        let (_, f) = download(be.as_mut());
        let p: Vec<f64> = f.pressure.iter().map(|&v| v as f64).collect();
        let ap = apply_f64(&params, &fields, &p);
        let r: Vec<f64> = b.iter().zip(&ap).map(|(b, a)| b - a).collect();
        assert!(rep.converged, "{kind:?} {pc:?}: {rep:?}");
        // An f32 p cannot carry a residual below its own rounding, ~ε ‖D p‖, and the recursive
        // residual CG tests drifts from the true one by about that: tol + 2 × that floor.
        let dp: Vec<f64> = p
            .iter()
            .zip(&fields.pressure_diag)
            .map(|(p, d)| p * *d as f64)
            .collect();
        let bound = 1e-6 + 2.0 * f32::EPSILON as f64 * norm(&dp) / norm(&b);
        let rel = norm(&r) / norm(&b);
        println!("{kind:?} {pc:?}: {rep:?}, true residual {rel:.3e}, bound {bound:.3e}");
        assert!(
            rel <= bound,
            "{kind:?} {pc:?}: true relative residual {rel:e} > {bound:e}"
        );
        let err = p
            .iter()
            .zip(&exact)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0f64, f64::max);
        // κ times the residual: well below a pascal on a ±500 Pa field.
        assert!(err < 1.0, "{kind:?} {pc:?}: max |p − p*| = {err} Pa");
        iterations.push(rep.iterations);
    }
    println!(
        "{kind:?}: jacobi {} vs multigrid {} iterations",
        iterations[0], iterations[1]
    );
    assert!(
        5 * iterations[1] <= iterations[0],
        "{kind:?}: {iterations:?}"
    );
}

#[test]
fn cpu_pcg_converges_multigrid_much_faster() {
    pcg_converges_multigrid_much_faster(BackendKind::Cpu, "cpu_pcg");
}

#[test]
fn device_pcg_converges_multigrid_much_faster() {
    pcg_converges_multigrid_much_faster(BackendKind::Gpu, "device_pcg");
}

#[test]
fn pressure_solve_matches_cpu_on_the_step_system() {
    let (_, params, parcels, fields) = mid_run_state(150);
    let Some((mut cpu, mut gpu)) = both("pressure_solve", &params, &parcels, &fields) else {
        return;
    };
    // Re-solve the last step's system from a perturbed start.
    let mut start = fields.clone();
    start
        .pressure
        .iter_mut()
        .enumerate()
        .for_each(|(k, p)| *p *= 1.0 + 0.01 * ((k % 7) as f32 - 3.0));
    for pc in [Preconditioner::Jacobi, Preconditioner::Multigrid] {
        cpu.upload(&parcels, &start).unwrap();
        gpu.upload(&parcels, &start).unwrap();
        let rc = cpu
            .pressure_solve(crate::common::cg(1e-6, 1000, 8), pc)
            .unwrap();
        let rg = gpu
            .pressure_solve(crate::common::cg(1e-6, 1000, 8), pc)
            .unwrap();
        println!("{pc:?}\ncpu {rc:?}\ngpu {rg:?}");
        assert!(rc.converged && rg.converged);
        // Same algorithm, f32 vs f64 dot products (and f32 rounding inside the V-cycle).
        let (a, c) = (rg.iterations as f64, rc.iterations as f64);
        assert!(
            (a - c).abs() <= 0.1 * c + 2.0,
            "{pc:?}: gpu {a} vs cpu {c} iterations"
        );
        let (_, fc) = download(&mut cpu);
        let (_, fg) = download(&mut gpu);
        // Both satisfy ‖r‖ ≤ 1e-6 ‖b‖; the pressure (≈ 4 kPa hydrostatic) then agrees to ~κ·1e-6
        // of its scale in the smooth part; 1e-4 of max |p| bounds it with room.
        assert_close("pressure", &fc.pressure, &fg.pressure, 1e-4);
    }
}

/// The multigrid preconditioner on hierarchies of one level (the grid is its own coarsest
/// level, solved by Gauss–Seidel alone), two levels and five (odd edges on every level), and on
/// a 9 × 13 grid whose 117 cells leave a partly filled last block of four (the CG works on
/// blocks of four cells and must ignore the padding): a random system with a manufactured
/// solution solves on both backends in the same number of iterations to the same pressure, with
/// either preconditioner (on the CPU alone, to p*, where no adapter exists).
#[test]
fn multigrid_solves_on_one_two_and_five_level_grids() {
    for (nx, ny) in [(4usize, 8usize), (10, 12), (9, 13), (64, 70)] {
        let (sx, sy) = (format!("domain.nx={nx}"), format!("domain.ny={ny}"));
        let case = common::reduced_bubbling_bed(&[&sx, &sy, "bed.parcels=500"]);
        let params = Params::from_case(&case, &case_grid(&case));
        let g = params.grid();
        let levels = fluidbed::multigrid::levels(nx as u32, ny as u32);
        let mut f = Fields::new(&g);
        let mut rng = common::rng::Rng::new(nx as u64);
        random_operator(&g, &mut f, &mut rng);
        let exact: Vec<f64> = (0..g.n_cells())
            .map(|c| {
                let (i, j) = g.cell_ij(c);
                1000.0 * (i as f64 * 0.7).sin() * (j as f64 * 0.3).cos() + 50.0
            })
            .collect();
        f.pressure_rhs = apply_f64(&params, &f, &exact)
            .iter()
            .map(|&v| v as f32)
            .collect();
        let parcels = seed_parcels(&case);
        // Without an adapter the CPU half still runs (and must meet p*); the GPU half is skipped.
        let cpu = make_backend(BackendKind::Cpu, &params, "multigrid_levels");
        let gpu = make_backend(BackendKind::Gpu, &params, "multigrid_levels");
        let mut backends: Vec<Box<dyn Backend>> = cpu.into_iter().chain(gpu).collect();
        for pc in [Preconditioner::Multigrid, Preconditioner::Jacobi] {
            let mut solved = Vec::new();
            for be in backends.iter_mut() {
                be.upload(&parcels, &f).unwrap();
                be.set_params(&params).unwrap();
                let rep = be
                    .pressure_solve(crate::common::cg(1e-6, 500, 4), pc)
                    .unwrap();
                let name = be.name();
                println!(
                    "{nx} x {ny} ({} levels), {pc:?}, {name}: {rep:?}",
                    levels.len()
                );
                assert!(rep.converged, "{name} {nx} x {ny}");
                let (_, fs) = download(be.as_mut());
                // ‖r‖ ≤ 1e-6 ‖b‖; the error is at most κ times that, far below a pascal of the
                // ~1 kPa solution on these small grids.
                let err = fs
                    .pressure
                    .iter()
                    .zip(&exact)
                    .map(|(a, b)| (*a as f64 - b).abs())
                    .fold(0.0f64, f64::max);
                assert!(err < 1.0, "{name} {nx} x {ny}: max |p − p*| = {err} Pa");
                solved.push((rep, fs));
            }
            let [(rc, fc), (rg, fg)] = &solved[..] else {
                continue;
            };
            // Same algorithm; f32 vs f64 dot products may move the stop by an iteration or two.
            assert!(
                (rg.iterations as f64 - rc.iterations as f64).abs()
                    <= 0.1 * rc.iterations as f64 + 2.0,
                "{nx} x {ny}: gpu {} vs cpu {} iterations",
                rg.iterations,
                rc.iterations
            );
            // Both reach ‖r‖ ≤ 1e-6 ‖b‖: the same pressure to 1e-3 of the ~1 kPa solution.
            assert_close("pressure", &fc.pressure, &fg.pressure, 1e-3);
        }
    }
}
