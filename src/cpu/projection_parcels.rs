//! The projection's parcel operator (`numerics.packing_projection_operator = "parcels"`, CPU
//! only for now; docs/decisions/0022): the operator of pass 6b assembled from the parcels
//! themselves, so that one solve removes the excess as the CIC scatter will see it.
//!
//! A parcel moved by δ changes the scatter's εp_c by q ∇W_c(x_p)·δ to first order (W_c the
//! bilinear CIC hat of cell c, q one parcel's εp). Moving every parcel by −Δt ∇Λ(x_p), Λ = Σ λ_c
//! W_c, therefore changes εp by −Δt Kλ with
//!
//!   K_cd = Σ_p q ∇W_c(x_p)·∇W_d(x_p),
//!
//! a symmetric positive semi-definite nine-point matrix (a Gram matrix: the finite-element
//! ∇·(εp ∇) with the parcels as quadrature points). The face operator of
//! `cpu::packing_projection` interpolates its push linearly and ignores the CIC spread, so one of
//! its solves removes about half of a compression a cell wide; this one removes all of it, to
//! second order in the displacement.
//!
//! Three rules complete it:
//! - **Active set.** λ = 0 off D leaves a cell beside D free to take the push; one the linear
//!   prediction fills past εmax joins D, held at εmax, and the solve runs again.
//! - **Walls support.** In the half cell along a wall the wall cell's hat is folded, so a move
//!   there changes no εp and K cannot see it; a parcel there gets the push of the interval beside
//!   it, as the packed cells above carry theirs. Without it, parcels on the distributor fell
//!   freely and bounced.
//! - **The velocity keeps only what stops the approach** (`kept_velocity`; Snider 2001,
//!   OpenFOAM's `applyLimiting`): the parcels move by the whole push, but a velocity component
//!   keeps only the part that cancels its motion against the push. The push's noise, from the
//!   parcels' positions in K, then moves parcels without making them move on; kept whole, it
//!   left a bed at rest jittering (docs/decisions/0022).

use super::gather_advect::advect;
use crate::grid::{cic_weights, weight_fraction, Grid, CENTRE_OFFSET, CIC_ONE};
use crate::params::Params;
use crate::physics::packing::projection_excess_floor;
use crate::state::{CgReport, Fields, Parcels, StepStats};

/// Rounds of the active set in one solve (a cell the push fills past εmax joins D).
const ACTIVE_SET_ROUNDS: usize = 6;

/// The parcel operator's scratch: K, each parcel's push, the velocities before the first pass,
/// and the first pass's λ (the next step's first solve starts from it).
#[derive(Default)]
pub struct ParcelWork {
    /// K's nine stencil entries per cell, offset (di, dj) at (di + 1) + 3 (dj + 1).
    stencil: Vec<[f32; 9]>,
    /// Each parcel's push −∇Λ at its predicted position (m/s).
    kick: Vec<[f32; 2]>,
    start_velocity: Vec<[f32; 2]>,
    first_potential: Vec<f32>,
    /// Per-cell scratch of a pass, kept so that the time loop allocates nothing.
    system: System,
    cg: CgVectors,
}

/// K λ = rhs restricted to D: which cells are in D, the right-hand side (1/s), K's diagonal
/// with its regularization, a later pass's λ, and the all-cells mask and Kλ of the active set.
#[derive(Default)]
struct System {
    on_d: Vec<bool>,
    rhs: Vec<f32>,
    diag: Vec<f32>,
    pass_potential: Vec<f32>,
    all: Vec<bool>,
    change: Vec<f32>,
}

/// The CG's vectors: K d, the residual, the preconditioned residual and the direction.
#[derive(Default)]
struct CgVectors {
    ap: Vec<f32>,
    r: Vec<f32>,
    z: Vec<f32>,
    d: Vec<f32>,
}

/// One parcel's εp in the cell that holds all of it.
fn parcel_solids_fraction(p: &Params) -> f32 {
    p.solids_unit * (CIC_ONE as f32) * (CIC_ONE as f32) * p.solids_decode
}

/// The four cells whose hats cover (x, y) and each hat's gradient there (1/m); a hat folded at
/// a wall has no gradient across it.
pub fn hat_gradients(p: &Params, g: &Grid, x: f32, y: f32) -> ([usize; 4], [[f32; 2]; 4]) {
    let (a, b, _, wb) = cic_weights(x, p.inv_dx_fixed, CENTRE_OFFSET, g.nx);
    let (c, d, _, wd) = cic_weights(y, p.inv_dy_fixed, CENTRE_OFFSET, g.ny);
    let s = weight_fraction(wb);
    let t = weight_fraction(wd);
    let gx = if a != b { 1.0 / g.dx } else { 0.0 };
    let gy = if c != d { 1.0 / g.dy } else { 0.0 };
    (
        [g.cell(a, c), g.cell(b, c), g.cell(a, d), g.cell(b, d)],
        [
            [-gx * (1.0 - t), -gy * (1.0 - s)],
            [gx * (1.0 - t), -gy * s],
            [-gx * t, gy * (1.0 - s)],
            [gx * t, gy * s],
        ],
    )
}

/// The stencil offset of cell `b` seen from cell `a` (both in one 2 × 2 block).
fn offset(g: &Grid, a: usize, b: usize) -> usize {
    let (ia, ja) = g.cell_ij(a);
    let (ib, jb) = g.cell_ij(b);
    (ib + 1 - ia) + 3 * (jb + 1 - ja)
}

/// K over the parcels at `pos` (the live ones, `alive`).
fn assemble(p: &Params, g: &Grid, pos: &[[f32; 2]], alive: &[u32], w: &mut ParcelWork) {
    w.stencil.clear();
    w.stencil.resize(g.n_cells(), [0.0; 9]);
    let q = parcel_solids_fraction(p);
    for (k, &[x, y]) in pos.iter().enumerate() {
        if alive[k] == 0 {
            continue;
        }
        let (cells, grads) = hat_gradients(p, g, x, y);
        for m in 0..4 {
            for l in 0..4 {
                let v = grads[m][0] * grads[l][0] + grads[m][1] * grads[l][1];
                if v != 0.0 {
                    w.stencil[cells[m]][offset(g, cells[m], cells[l])] += q * v;
                }
            }
        }
    }
}

/// (Kλ)_c for the cells `rows` marks (0 elsewhere), λ read only where `cols` marks.
fn apply(
    g: &Grid,
    stencil: &[[f32; 9]],
    rows: &[bool],
    cols: &[bool],
    lam: &[f32],
    out: &mut [f32],
) {
    for c in 0..g.n_cells() {
        out[c] = 0.0;
        if !rows[c] {
            continue;
        }
        let (i, j) = g.cell_ij(c);
        let mut sum = 0.0f64;
        for (o, &k) in stencil[c].iter().enumerate() {
            let (ii, jj) = (i + o % 3, j + o / 3);
            if k == 0.0 || ii < 1 || jj < 1 || ii > g.nx || jj > g.ny {
                continue;
            }
            let nb = g.cell(ii - 1, jj - 1);
            if cols[nb] {
                sum += k as f64 * lam[nb] as f64;
            }
        }
        out[c] = sum as f32;
    }
}

/// Jacobi-preconditioned CG of K λ = rhs on D (λ = 0 off D), from the λ given. Iterations.
fn solve_on(
    g: &Grid,
    stencil: &[[f32; 9]],
    sys: &System,
    lam: &mut [f32],
    v: &mut CgVectors,
    (tolerance, max_iterations): (f32, u32),
    report: &mut CgReport,
) -> u32 {
    let n = g.n_cells();
    let (on_d, rhs, diag) = (&sys.on_d, &sys.rhs, &sys.diag);
    let dot = |a: &[f32], b: &[f32]| (0..n).map(|c| a[c] as f64 * b[c] as f64).sum::<f64>();
    let precondition = |r: &[f32], z: &mut [f32]| {
        for c in 0..n {
            z[c] = if on_d[c] { r[c] / diag[c] } else { 0.0 };
        }
    };
    let bnorm = dot(rhs, rhs).sqrt();
    let CgVectors { ap, r, z, d } = v;
    for x in [&mut *ap, &mut *r, &mut *z, &mut *d] {
        x.resize(n, 0.0);
    }
    apply(g, stencil, on_d, on_d, lam, ap);
    for c in 0..n {
        r[c] = rhs[c] - ap[c];
    }
    precondition(r, z);
    d.copy_from_slice(z);
    let mut rz = dot(r, z);
    let mut it = 0;
    loop {
        let rn = dot(r, r).sqrt();
        report.relative_residual = (rn / bnorm) as f32;
        report.converged = rn <= tolerance as f64 * bnorm;
        if report.converged || it >= max_iterations {
            return it;
        }
        apply(g, stencil, on_d, on_d, d, ap);
        let dap = dot(d, ap);
        if dap <= 0.0 {
            return it;
        }
        let alpha = rz / dap;
        for c in 0..n {
            lam[c] += (alpha * d[c] as f64) as f32;
            r[c] -= (alpha * ap[c] as f64) as f32;
        }
        precondition(r, z);
        let rz_new = dot(r, z);
        let beta = rz_new / rz;
        rz = rz_new;
        for c in 0..n {
            d[c] = z[c] + (beta * d[c] as f64) as f32;
        }
        it += 1;
    }
}

/// −∇Λ at (x, y) (m/s); in a wall's half cell, across the wall, the push of the interval beside
/// it (see the module).
fn push_at(p: &Params, g: &Grid, lam: &[f32], x: f32, y: f32) -> [f32; 2] {
    let (a, b, _, wb) = cic_weights(x, p.inv_dx_fixed, CENTRE_OFFSET, g.nx);
    let (c, d, _, wd) = cic_weights(y, p.inv_dy_fixed, CENTRE_OFFSET, g.ny);
    let s = weight_fraction(wb);
    let t = weight_fraction(wd);
    let unfold = |a: usize, b: usize, n: usize| match (a != b, n < 2, a == 0) {
        (true, _, _) | (_, true, _) => (a, b),
        (false, false, true) => (0, 1),
        (false, false, false) => (n - 2, n - 1),
    };
    let (xa, xb) = unfold(a, b, g.nx);
    let (yc, yd) = unfold(c, d, g.ny);
    let l = |i: usize, j: usize| lam[g.cell(i, j)];
    let px = if xa != xb {
        -((1.0 - t) * (l(xb, c) - l(xa, c)) + t * (l(xb, d) - l(xa, d))) / g.dx
    } else {
        0.0
    };
    let py = if yc != yd {
        -((1.0 - s) * (l(a, yd) - l(a, yc)) + s * (l(b, yd) - l(b, yc))) / g.dy
    } else {
        0.0
    };
    [px, py]
}

/// One solve: K from the parcels at their predicted positions `pos`, K λ = the excess in
/// `projection_rhs` on D (`dense`), the active set, then each parcel's push. φ
/// (`projection_potential`) holds the sum over the step's passes; the first pass starts from the
/// last step's first λ, a later one from zero (its excess is what the earlier ones left).
#[allow(clippy::too_many_arguments)]
pub fn parcel_pass(
    p: &Params,
    f: &mut Fields,
    pos: &[[f32; 2]],
    alive: &[u32],
    dense: impl Fn(&Fields, usize) -> bool,
    w: &mut ParcelWork,
    tolerance: f32,
    max_iterations: u32,
    first: bool,
) -> CgReport {
    let g = p.grid();
    let n = g.n_cells();
    assemble(p, &g, pos, alive, w);
    let reg = 1e-6 * parcel_solids_fraction(p) / (g.dx * g.dy);
    let mut lam = std::mem::take(if first {
        &mut w.first_potential
    } else {
        &mut w.system.pass_potential
    });
    if !first {
        lam.clear();
    }
    lam.resize(n, 0.0);
    let ParcelWork {
        stencil,
        kick,
        system: sys,
        cg,
        ..
    } = w;
    sys.on_d.clear();
    sys.on_d
        .extend((0..n).map(|c| dense(f, c) && stencil[c][4] > reg));
    sys.rhs.clear();
    sys.rhs.extend((0..n).map(|c| {
        if sys.on_d[c] {
            f.projection_rhs[c]
        } else {
            0.0
        }
    }));
    sys.diag.clear();
    sys.diag.extend(stencil.iter().map(|k| k[4] + reg));
    sys.all.clear();
    sys.all.resize(n, true);
    sys.change.resize(n, 0.0);
    let floor = projection_excess_floor(p.solids_decode);
    let mut report = CgReport {
        converged: true,
        ..Default::default()
    };
    for _ in 0..ACTIVE_SET_ROUNDS {
        for (l, &inside) in lam.iter_mut().zip(&sys.on_d) {
            if !inside {
                *l = 0.0;
            }
        }
        if sys.rhs.iter().all(|&r| r == 0.0) {
            lam.fill(0.0);
            break;
        }
        let limits = (tolerance, max_iterations);
        let it = solve_on(&g, stencil, sys, &mut lam, cg, limits, &mut report);
        report.iterations += it.max(1);
        apply(&g, stencil, &sys.all, &sys.all, &lam, &mut sys.change);
        let mut joined = false;
        for (c, k) in stencil.iter().enumerate() {
            let after = f.projection_predicted_fraction[c] - p.dt * sys.change[c];
            if !sys.on_d[c] && k[4] > reg && after > p.packing_limit + floor {
                sys.on_d[c] = true;
                sys.rhs[c] = (f.projection_predicted_fraction[c] - p.packing_limit - floor) / p.dt;
                joined = true;
            }
        }
        if !joined {
            break;
        }
    }
    kick.clear();
    kick.resize(pos.len(), [0.0; 2]);
    for (k, &[x, y]) in pos.iter().enumerate() {
        if alive[k] != 0 {
            kick[k] = push_at(p, &g, &lam, x, y);
        }
    }
    if first {
        f.projection_potential.copy_from_slice(&lam);
        w.first_potential = lam;
    } else {
        for (a, b) in f.projection_potential.iter_mut().zip(&lam) {
            *a += b;
        }
        w.system.pass_potential = lam;
    }
    report
}

/// At Δt = 0 (the start-up's gather) nothing is pushed: no kick, and the next first pass starts
/// from λ = 0.
pub fn parcel_rest(parcels: usize, w: &mut ParcelWork) {
    w.kick.clear();
    w.kick.resize(parcels, [0.0; 2]);
    w.first_potential.fill(0.0);
}

/// Before the first pass: the velocities the limit in `parcel_move` compares with.
pub fn parcel_start(parcels: &Parcels, w: &mut ParcelWork) {
    w.start_velocity.clear();
    w.start_velocity.extend_from_slice(&parcels.vel);
}

/// A later pass: the last pass's push added to the velocities (for the prediction only; the
/// move sets what they keep).
pub fn parcel_apply(parcels: &mut Parcels, w: &ParcelWork) {
    for k in 0..parcels.len() {
        if parcels.alive[k] != 0 {
            parcels.vel[k][0] += w.kick[k][0];
            parcels.vel[k][1] += w.kick[k][1];
        }
    }
}

/// The part of a push component `push` that a velocity component `v` keeps: it may stop the
/// parcel's motion against the push, never reverse it nor add to a motion along it (m/s).
pub fn kept_velocity(v: f32, push: f32) -> f32 {
    if push > 0.0 {
        push.min((-v).max(0.0))
    } else {
        push.max((-v).min(0.0))
    }
}

/// The move: every parcel by Δt (v + the last push), bounced as `gather_advect` bounces it; each
/// velocity component keeps of the step's whole push only `kept_velocity` (its sign flipped
/// where the wall bounced it).
pub fn parcel_move(p: &Params, parcels: &mut Parcels, w: &ParcelWork, stats: &mut StepStats) {
    let h = p.grid().height();
    for k in 0..parcels.len() {
        if parcels.alive[k] == 0 {
            continue;
        }
        let [vx, vy] = parcels.vel[k];
        let [wx, wy] = w.kick[k];
        let moved = [vx + wx, vy + wy];
        advect(p, h, parcels, k, moved, stats);
        if parcels.alive[k] == 0 {
            continue;
        }
        let [ux, uy] = w.start_velocity[k];
        let bounced = parcels.vel[k];
        let sign = |after: f32, before: f32| if after == before { 1.0 } else { -1.0 };
        parcels.vel[k] = [
            sign(bounced[0], moved[0]) * (ux + kept_velocity(ux, moved[0] - ux)),
            sign(bounced[1], moved[1]) * (uy + kept_velocity(uy, moved[1] - uy)),
        ];
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::ACC_PLANES;

    /// εp of a scatter of parcels at `pos` on `p`'s grid.
    fn scattered(p: &Params, pos: &[[f32; 2]]) -> Vec<f64> {
        let n = (p.nx * p.ny) as usize;
        let parcels = Parcels {
            pos: pos.to_vec(),
            vel: vec![[0.0; 2]; pos.len()],
            drag: vec![0.0; pos.len()],
            alive: vec![1; pos.len()],
        };
        let mut acc = vec![0; ACC_PLANES * n];
        crate::cpu::scatter::scatter(p, &parcels, &mut acc);
        acc[..n]
            .iter()
            .map(|&c| c as f64 * p.solids_decode as f64)
            .collect()
    }

    #[test]
    fn moving_by_the_push_changes_the_scatter_by_k_lambda() {
        // 6 × 5 cells of 1 cm, 400 parcels scattered over it (a fixed LCG), λ a smooth field.
        let (nx, ny, h) = (6usize, 5usize, 0.01f32);
        let fixed = CIC_ONE as f32;
        let mut p = Params {
            nx: nx as u32,
            ny: ny as u32,
            dx: h,
            dy: h,
            lz: 0.01,
            inv_dx_fixed: fixed / h,
            inv_dy_fixed: fixed / h,
            solids_unit: 1e4 / (fixed * fixed),
            solids_decode: 1e-6,
            ..bytemuck::Zeroable::zeroed()
        };
        p.dt = 1.0;
        let g = p.grid();
        let mut seed = 12345u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 40) as f32 / (1u64 << 24) as f32
        };
        let pos: Vec<[f32; 2]> = (0..400)
            .map(|_| [next() * nx as f32 * h, next() * ny as f32 * h])
            .collect();
        let alive = vec![1; pos.len()];
        let lam: Vec<f32> = (0..g.n_cells())
            .map(|c| {
                let (i, j) = g.cell_ij(c);
                1e-6 * (1.0 + (i as f32 * 0.7).sin() + (j as f32 * 0.5).cos())
            })
            .collect();
        let mut w = ParcelWork::default();
        assemble(&p, &g, &pos, &alive, &mut w);
        let all = vec![true; g.n_cells()];
        let mut k_lam = vec![0.0; g.n_cells()];
        apply(&g, &w.stencil, &all, &all, &lam, &mut k_lam);
        // The move −∇Λ·1 s is about 1e-4 m, 1 % of a cell: a parcel crosses a centre line,
        // where the hat's gradient jumps, with probability ~2 %, and the cross term is
        // second order (1e-4 of the change), so the scatter follows −Kλ to a few per cent of
        // its largest change. The parcels in a wall's half cell are moved by the wall's push
        // there, which the scatter cannot see (the folded hat): K does not count them either.
        let moved: Vec<[f32; 2]> = pos
            .iter()
            .map(|&[x, y]| {
                let (cells, grads) = hat_gradients(&p, &g, x, y);
                let mut d = [0.0f32; 2];
                for m in 0..4 {
                    d[0] -= lam[cells[m]] * grads[m][0];
                    d[1] -= lam[cells[m]] * grads[m][1];
                }
                [x + d[0], y + d[1]]
            })
            .collect();
        let (before, after) = (scattered(&p, &pos), scattered(&p, &moved));
        let largest = k_lam.iter().fold(0.0f32, |a, &b| a.max(b.abs())) as f64;
        assert!(largest > 1e-3, "the test moves too little: {largest}");
        for c in 0..g.n_cells() {
            let change = after[c] - before[c];
            let predicted = -(k_lam[c] as f64);
            assert!(
                (change - predicted).abs() < 0.05 * largest,
                "cell {:?}: scatter changed by {change:.3e}, K λ predicts {predicted:.3e}",
                g.cell_ij(c)
            );
        }
    }

    #[test]
    fn the_velocity_keeps_only_what_stops_the_approach() {
        // Falling at 0.3 m/s, pushed up by 0.5: stops (keeps 0.3), the rest only moves it.
        assert_eq!(kept_velocity(-0.3, 0.5), 0.3);
        // Falling at 0.3, pushed up by 0.1: slows to 0.2.
        assert_eq!(kept_velocity(-0.3, 0.1), 0.1);
        // Already rising: the push adds nothing.
        assert_eq!(kept_velocity(0.2, 0.5), 0.0);
        // The same downward.
        assert_eq!(kept_velocity(0.4, -1.0), -0.4);
        assert_eq!(kept_velocity(-0.4, -1.0), 0.0);
        assert_eq!(kept_velocity(0.0, 0.0), 0.0);
    }
}
