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
//! - **Positions only.** The parcels move by the whole push, and their velocities are those the
//!   face projection (`cpu::packing_projection`) left before the first pass: its w = −∇φ is a
//!   pressure at εmax that vanishes across every free surface. This operator's own push cannot
//!   be kept in the velocities: kept whole, its noise (from the parcels' positions in K) left a
//!   bed at rest jittering; kept only where it stops an approach, it held a bed at 1.5 Umf
//!   packed (docs/decisions/0022).

use crate::cpu::gather_advect::advect;
use crate::cpu::pressure_solve::{operator_solve, CgWork, System};
use crate::grid::{cic_weights, weight_fraction, Grid, CENTRE_OFFSET, CIC_BITS, CIC_ONE};
use crate::numerics::Preconditioner;
use crate::params::Params;
use crate::physics::packing::{
    projection_excess_floor, PROJECTION_ACTIVE_SET_ROUNDS as ACTIVE_SET_ROUNDS,
    PROJECTION_MOMENT_PLANES as MOMENT_PLANES,
};
use crate::state::{CgReport, Fields, Parcels, StepStats};

/// The parcel operator's scratch: the block moments, each parcel's push, the velocities before
/// the first pass, and a pass's λ and D.
#[derive(Default)]
pub struct ParcelWork {
    moments: Vec<i32>,
    /// Each parcel's push −∇Λ at its predicted position (m/s).
    kick: Vec<[f32; 2]>,
    start_velocity: Vec<[f32; 2]>,
    lambda: Vec<f32>,
    on_d: Vec<bool>,
    cg: CgWork,
}

/// One parcel's εp in the cell that holds all of it.
fn parcel_solids_fraction(p: &Params) -> f32 {
    p.solids_unit * (CIC_ONE as f32) * (CIC_ONE as f32) * p.solids_decode
}

/// K's regularization on D's diagonal (1/m² · εp): keeps a packed region that touches no cell
/// off D regular, far below any parcel's entry.
fn regularization(p: &Params) -> f32 {
    1e-6 * parcel_solids_fraction(p) / (p.dx * p.dy)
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

/// The block of a position on one axis of `n` cells and its weight toward the block's upper
/// cell (1/2^15), as `cic_weights` computes them: block k lies between the centres of cells
/// k − 1 and k; blocks 0 and n are the half cells along the walls, where both are one cell.
pub fn cic_block(pos: f32, inv_h_fixed: f32, n: usize) -> (usize, i32) {
    let q = (crate::grid::floor(pos * inv_h_fixed) as i32).saturating_sub(CENTRE_OFFSET);
    let k0 = q >> CIC_BITS;
    (
        k0.saturating_add(1).clamp(0, n as i32) as usize,
        q & (CIC_ONE - 1),
    )
}

/// `parcel_moments`: the five moments of every block over the live parcels at `pos`.
fn gather_moments(p: &Params, g: &Grid, pos: &[[f32; 2]], alive: &[u32], m: &mut Vec<i32>) {
    let blocks = (g.nx + 1) * (g.ny + 1);
    m.clear();
    m.resize(MOMENT_PLANES * blocks, 0);
    for (k, &[x, y]) in pos.iter().enumerate() {
        if alive[k] == 0 {
            continue;
        }
        let (bx, wx) = cic_block(x, p.inv_dx_fixed, g.nx);
        let (by, wy) = cic_block(y, p.inv_dy_fixed, g.ny);
        let b = bx + (g.nx + 1) * by;
        m[b] += 1;
        m[blocks + b] += wx;
        m[2 * blocks + b] += (wx * wx) >> CIC_BITS;
        m[3 * blocks + b] += wy;
        m[4 * blocks + b] += (wy * wy) >> CIC_BITS;
    }
}

/// The cells of block (bx, by) in the roles (a, c), (b, c), (a, d), (b, d) of `hat_gradients`
/// (a, b along x, c, d along y; one cell twice where the block is folded at a wall).
fn block_cells(g: &Grid, bx: usize, by: usize) -> [(usize, usize); 4] {
    let (a, b) = (bx.saturating_sub(1).min(g.nx - 1), bx.min(g.nx - 1));
    let (c, d) = (by.saturating_sub(1).min(g.ny - 1), by.min(g.ny - 1));
    [(a, c), (b, c), (a, d), (b, d)]
}

/// Σ_p q ∇W_m·∇W_l over block `b`'s parcels for the roles m, l of `block_cells`, from its
/// moments: the x-components of the gradients hold only y-weights t, the y-components only
/// x-weights s, so the sums are Σ(1 − t)², Σ t(1 − t), Σ t² and the same in s.
fn block_entry(
    p: &Params,
    m: &[i32],
    b: usize,
    folded: (bool, bool),
    roles: (usize, usize),
) -> f32 {
    let blocks = m.len() / MOMENT_PLANES;
    let unit = 1.0 / CIC_ONE as f32;
    let n = m[b] as f32;
    let (s1, s2) = (m[blocks + b] as f32 * unit, m[2 * blocks + b] as f32 * unit);
    let (t1, t2) = (
        m[3 * blocks + b] as f32 * unit,
        m[4 * blocks + b] as f32 * unit,
    );
    let pair = |n: f32, a1: f32, a2: f32, u: usize, v: usize| match (u, v) {
        (0, 0) => n - 2.0 * a1 + a2,
        (1, 1) => a2,
        _ => a1 - a2,
    };
    let (ml, ll) = roles;
    let gx = if folded.0 { 0.0 } else { 1.0 / p.dx };
    let gy = if folded.1 { 0.0 } else { 1.0 / p.dy };
    // The sign of the x-gradient flips with the x-role (a −, b +), of the y-gradient with the y-role.
    let sx = if ml % 2 == ll % 2 { 1.0 } else { -1.0 };
    let sy = if ml / 2 == ll / 2 { 1.0 } else { -1.0 };
    let x_part = pair(n, t1, t2, ml / 2, ll / 2) * sx;
    let y_part = pair(n, s1, s2, ml % 2, ll % 2) * sy;
    parcel_solids_fraction(p) * (gx * gx * x_part + gy * gy * y_part)
}

/// `parcel_assemble` (the stencil): K's nine entries per cell, offset (di, dj) at
/// (di + 1) + 3 (dj + 1), summed over the cell's four blocks in a fixed order (the GPU's).
fn assemble(p: &Params, g: &Grid, m: &[i32], stencil: &mut [[f32; 9]]) {
    for j in 0..g.ny {
        for i in 0..g.nx {
            let mut k = [0.0f32; 9];
            for by in [j, j + 1] {
                for bx in [i, i + 1] {
                    let b = bx + (g.nx + 1) * by;
                    if m[b] == 0 {
                        continue;
                    }
                    let cells = block_cells(g, bx, by);
                    let folded = (cells[0].0 == cells[1].0, cells[0].1 == cells[2].1);
                    for (ml, &own) in cells.iter().enumerate() {
                        if own != (i, j) {
                            continue;
                        }
                        for (ll, &(ci, cj)) in cells.iter().enumerate() {
                            k[(ci + 1 - i) + 3 * (cj + 1 - j)] +=
                                block_entry(p, m, b, folded, (ml, ll));
                        }
                    }
                }
            }
            stencil[g.cell(i, j)] = k;
        }
    }
}

/// (K x)_c: the nine entries times x at the neighbours, in stencil order, a neighbour outside
/// the grid clamped into it (its entry is zero), as the GPU sums it.
fn stencil_row(g: &Grid, stencil: &[[f32; 9]], c: usize, x: &[f32]) -> f32 {
    stencil_row_over(g, stencil, c, x, |_| true)
}

/// `stencil_row` over the columns `column` keeps (the others count as zero).
fn stencil_row_over(
    g: &Grid,
    stencil: &[[f32; 9]],
    c: usize,
    x: &[f32],
    column: impl Fn(usize) -> bool,
) -> f32 {
    let (i, j) = g.cell_ij(c);
    let (im, ip) = (i.saturating_sub(1), (i + 1).min(g.nx - 1));
    let (jm, jp) = (j.saturating_sub(1), (j + 1).min(g.ny - 1));
    let around = [
        (im, jm),
        (i, jm),
        (ip, jm),
        (im, j),
        (i, j),
        (ip, j),
        (im, jp),
        (i, jp),
        (ip, jp),
    ];
    let mut s = 0.0f32;
    for (&k, &(ii, jj)) in stencil[c].iter().zip(&around) {
        let nb = g.cell(ii, jj);
        s += k * if column(nb) { x[nb] } else { 0.0 };
    }
    s
}

/// K's nine entries of cell c read at `offset` (di, dj).
fn entry(stencil: &[[f32; 9]], c: usize, (di, dj): (i32, i32)) -> f32 {
    stencil[c][((di + 1) + 3 * (dj + 1)) as usize]
}

/// The five-point approximation of K that preconditions its CG (one multigrid V-cycle): the
/// conductance of a face is its own coupling plus a quarter of the diagonal couplings of the two
/// squares beside it (which lumps them onto the edges: for parcels spread evenly it is exactly
/// the bilinear Laplacian's 2/3 of the five-point one, within a factor 1.5 of K's spectrum),
/// never negative; the conductances of K per x-face (`x`, true) or y-face, between cells a
/// (west or south) and b.
fn face_conductance(stencil: &[[f32; 9]], a: usize, b: usize, x: bool) -> f32 {
    let (own, corners) = if x {
        (
            entry(stencil, a, (1, 0)),
            entry(stencil, a, (1, 1))
                + entry(stencil, b, (-1, 1))
                + entry(stencil, a, (1, -1))
                + entry(stencil, b, (-1, -1)),
        )
    } else {
        (
            entry(stencil, a, (0, 1)),
            entry(stencil, a, (1, 1))
                + entry(stencil, b, (1, -1))
                + entry(stencil, a, (-1, 1))
                + entry(stencil, b, (-1, -1)),
        )
    };
    (-own - 0.25 * corners).max(0.0)
}

/// `parcel_faces`: the preconditioner's system on D (`projection_coef_*` times h², as the
/// pressure's coefficients are stored; zero unless both cells are on D) and the diagonal, the
/// sum of every interior face's conductance plus the regularization (off D the identity).
fn parcel_faces(p: &Params, g: &Grid, f: &mut Fields, on_d: &[bool]) {
    let (hx2, hy2) = (g.dx * g.dx, g.dy * g.dy);
    for j in 0..g.ny {
        for i in 0..=g.nx {
            let mut coef = 0.0;
            if i > 0 && i < g.nx {
                let (a, b) = (g.cell(i - 1, j), g.cell(i, j));
                if on_d[a] && on_d[b] {
                    coef = face_conductance(&f.projection_stencil, a, b, true) * hx2;
                }
            }
            f.projection_coef_x[g.xface(i, j)] = coef;
        }
    }
    for j in 0..=g.ny {
        for i in 0..g.nx {
            let mut coef = 0.0;
            if j > 0 && j < g.ny {
                let (a, b) = (g.cell(i, j - 1), g.cell(i, j));
                if on_d[a] && on_d[b] {
                    coef = face_conductance(&f.projection_stencil, a, b, false) * hy2;
                }
            }
            f.projection_coef_y[g.yface(i, j)] = coef;
        }
    }
    let reg = regularization(p);
    for j in 0..g.ny {
        for i in 0..g.nx {
            let c = g.cell(i, j);
            if !on_d[c] {
                f.projection_diag[c] = 1.0;
                continue;
            }
            let s = &f.projection_stencil;
            let mut d = reg;
            if i > 0 {
                d += face_conductance(s, g.cell(i - 1, j), c, true);
            }
            if i + 1 < g.nx {
                d += face_conductance(s, c, g.cell(i + 1, j), true);
            }
            if j > 0 {
                d += face_conductance(s, g.cell(i, j - 1), c, false);
            }
            if j + 1 < g.ny {
                d += face_conductance(s, c, g.cell(i, j + 1), false);
            }
            f.projection_diag[c] = d;
        }
    }
}

/// The CG's operator: K on D's rows and columns, the identity off D (`parcel_cg_start`,
/// `parcel_cg_apply`), so the system is symmetric although the preconditioner's coarse levels
/// mix cells on and off D.
fn d_apply(g: &Grid, stencil: &[[f32; 9]], on_d: &[bool], x: &[f32], y: &mut [f32]) {
    for c in 0..g.n_cells() {
        y[c] = if on_d[c] {
            stencil_row_over(g, stencil, c, x, |nb| on_d[nb])
        } else {
            x[c]
        };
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

/// One pass: the moments of the parcels at their predicted positions `pos`, K
/// (`projection_stencil`), D (`dense` and a parcel's entry on the diagonal), K λ = the excess in
/// `projection_rhs` on D, the active set, then each parcel's push. φ (`projection_potential`)
/// holds the sum over the step's passes; the first pass starts from the last step's first λ
/// (`projection_first_potential`), a later one from zero (its excess is what the earlier ones
/// left).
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
    gather_moments(p, &g, pos, alive, &mut w.moments);
    assemble(p, &g, &w.moments, &mut f.projection_stencil);
    let reg = regularization(p);
    // `parcel_assemble`: D, its right-hand side and diagonal (the identity off D), λ's start.
    w.on_d.clear();
    w.lambda.clear();
    w.lambda.resize(n, 0.0);
    for c in 0..n {
        let k4 = f.projection_stencil[c][4];
        let on = dense(f, c) && k4 > reg;
        w.on_d.push(on);
        if !on {
            f.projection_rhs[c] = 0.0;
        } else if first {
            w.lambda[c] = f.projection_first_potential[c];
        }
    }
    parcel_faces(p, &g, f, &w.on_d);
    let floor = projection_excess_floor(p.solids_decode);
    let limit = p.packing_limit + floor;
    let mut report = CgReport {
        converged: true,
        ..Default::default()
    };
    for _ in 0..ACTIVE_SET_ROUNDS {
        if f.projection_rhs.iter().all(|&r| r == 0.0) {
            w.lambda.fill(0.0);
            break;
        }
        let system = System {
            coef_x: &f.projection_coef_x,
            coef_y: &f.projection_coef_y,
            diag: &f.projection_diag,
            rhs: &f.projection_rhs,
        };
        let (stencil, on_d) = (&f.projection_stencil, &w.on_d);
        let apply = |x: &[f32], y: &mut [f32]| d_apply(&g, stencil, on_d, x, y);
        let r = operator_solve(
            &g,
            &system,
            &apply,
            &mut w.lambda,
            &mut w.cg,
            (tolerance, max_iterations),
            Preconditioner::Multigrid,
        );
        report.iterations += r.iterations.max(1);
        report.relative_residual = r.relative_residual;
        report.converged = r.converged;
        // `parcel_join`: a cell off D that the push fills past εmax joins D, held there.
        let mut joined = false;
        for c in 0..n {
            let k4 = f.projection_stencil[c][4];
            if w.on_d[c] || k4 <= reg {
                continue;
            }
            let change = stencil_row(&g, &f.projection_stencil, c, &w.lambda);
            let predicted = f.projection_predicted_fraction[c];
            if predicted - p.dt * change > limit {
                w.on_d[c] = true;
                f.projection_rhs[c] = (predicted - p.packing_limit - floor) / p.dt;
                joined = true;
            }
        }
        if !joined {
            break;
        }
        parcel_faces(p, &g, f, &w.on_d);
    }
    w.kick.clear();
    w.kick.resize(pos.len(), [0.0; 2]);
    for (k, &[x, y]) in pos.iter().enumerate() {
        if alive[k] != 0 {
            w.kick[k] = push_at(p, &g, &w.lambda, x, y);
        }
    }
    // `parcel_keep_first`: the next step's start (φ stays the faces').
    if first {
        f.projection_first_potential.copy_from_slice(&w.lambda);
    }
    report
}

/// At Δt = 0 (the start-up's gather) nothing is pushed: no kick, and the next first pass starts
/// from λ = 0.
pub fn parcel_rest(parcels: usize, f: &mut Fields, w: &mut ParcelWork) {
    w.kick.clear();
    w.kick.resize(parcels, [0.0; 2]);
    w.lambda.fill(0.0);
    f.projection_first_potential.fill(0.0);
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

/// The move: every parcel by Δt (v + the last push), bounced as `gather_advect` bounces it; its
/// velocity is the one it had before the first pass (the faces' w included), its sign flipped
/// where the wall bounced it.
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
            sign(bounced[0], moved[0]) * ux,
            sign(bounced[1], moved[1]) * uy,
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
        let mut moments = Vec::new();
        gather_moments(&p, &g, &pos, &alive, &mut moments);
        let mut stencil = vec![[0.0f32; 9]; g.n_cells()];
        assemble(&p, &g, &moments, &mut stencil);
        let k_lam: Vec<f32> = (0..g.n_cells())
            .map(|c| stencil_row(&g, &stencil, c, &lam))
            .collect();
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
    fn the_moments_give_the_parcels_gram_matrix() {
        // K from the five block moments against Σ_p q ∇W_c·∇W_d summed parcel by parcel in
        // f64, on a 5 × 4 grid of 1 cm cells with parcels everywhere, the wall half cells
        // included. The moments round w² down to 1/2^15 (≤ 3e-5 of a parcel's s²) and decode
        // in f32 (n − 2 s1 + s2 loses ~1e-7 · n), so the entries agree to 1e-4 of the largest.
        let (nx, ny, h) = (5usize, 4usize, 0.01f32);
        let fixed = CIC_ONE as f32;
        let p = Params {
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
        let g = p.grid();
        let mut seed = 99u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 40) as f32 / (1u64 << 24) as f32
        };
        let pos: Vec<[f32; 2]> = (0..300)
            .map(|_| [next() * nx as f32 * h, next() * ny as f32 * h])
            .collect();
        let alive = vec![1; pos.len()];
        let mut moments = Vec::new();
        gather_moments(&p, &g, &pos, &alive, &mut moments);
        let mut stencil = vec![[0.0f32; 9]; g.n_cells()];
        assemble(&p, &g, &moments, &mut stencil);
        let mut direct = vec![[0.0f64; 9]; g.n_cells()];
        let q = parcel_solids_fraction(&p) as f64;
        for &[x, y] in &pos {
            let (cells, grads) = hat_gradients(&p, &g, x, y);
            for m in 0..4 {
                for l in 0..4 {
                    let v = grads[m][0] as f64 * grads[l][0] as f64
                        + grads[m][1] as f64 * grads[l][1] as f64;
                    let (i, j) = g.cell_ij(cells[m]);
                    let (ci, cj) = g.cell_ij(cells[l]);
                    direct[cells[m]][(ci + 1 - i) + 3 * (cj + 1 - j)] += q * v;
                }
            }
        }
        let largest = direct.iter().flatten().fold(0.0f64, |a, &b| a.max(b.abs()));
        assert!(largest > 0.0);
        for c in 0..g.n_cells() {
            for o in 0..9 {
                let (a, b) = (stencil[c][o] as f64, direct[c][o]);
                assert!(
                    (a - b).abs() <= 1e-4 * largest,
                    "cell {:?} offset {o}: moments {a:.6e}, parcels {b:.6e}",
                    g.cell_ij(c)
                );
            }
        }
    }
}
