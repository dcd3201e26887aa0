//! `packing_projection` (pass 6b, after `gather_advect`'s velocity update and before the move;
//! `numerics.packing_projection`; CPU twin of `packing_projection.wgsl`): the guard at
//! εmax of SPEC §2.4 as a projection of the parcels' new velocities, so that the KTGF p_p, not a
//! limiter below εmax, carries the dense phase (issue 27, docs/decisions/0020).
//!
//! Moving every parcel by Δt times its new velocity and scattering it as pass 1 does gives the
//! solids fraction εp* the move would leave (`projection_predicted_fraction`). In the dense
//! region D (cells within [`PROJECTION_DENSE_MARGIN`] of εmax, and every cell εp* puts past
//! εmax) solve
//!
//!   −∇·(εp_f ∇φ) = max(0, εp* − εmax)/Δt,  φ = 0 outside D, no flux through the walls,
//!
//! and add w = −∇φ to every parcel's velocity: to first order in Δt w the move then changes εp*
//! by −Δt ∇·(εp w), which removes the excess. The right-hand side is ≥ 0 and the boundary data
//! zero, so φ ≥ 0: the projection only pushes apart, and only the compression past εmax is
//! removed. Through a packed column φ is harmonic, so the column's support is carried like a
//! pressure, in one solve; a packed plug that lifts off or shears compresses nothing and keeps
//! its velocity. What the passes leave past εmax (and the scatter's noise) is the implicit
//! correction's, which then keeps none of its u_c as velocity (`Solver::step`): without it the
//! projection pulled that noise back with velocity kicks, and a bed at rest kept moving
//! (docs/decisions/0020).
//!
//! εp* is the scatter's own, not a flux model's (the first version's upwind flux of cell-mean
//! velocities), which does not see what the parcels' spread about the mean and the CIC weights
//! at a free surface pack.
//!
//! One linearised solve removes about half of a compression a cell or two wide (the move
//! interpolates w and the scatter deposits with CIC weights, which spread it), and less at large
//! Courant numbers, so `Solver::step` runs further passes while one leaves a cell more than
//! `PACKING_OVERSHOOT` past εmax, up to `numerics.packing_projection_passes`.
//!
//! The steps, each named as its WGSL entry point: `projection_apply` (a later pass adds the
//! last w), `projection_predicted_fraction` (on the GPU `gather_advect` and `projection_apply`
//! add the moved parcels to the sums as they update the velocities), `projection_excess`,
//! `projection_assemble`, the solve (the pressure's CG on the `projection_*` fields),
//! `projection_velocity` (w per face), and after the last pass `projection_move`.

use crate::cpu::gather_advect::{advect, wall_bounce};
use crate::cpu::pressure_solve::{system_solve, CgWork, System};
use crate::cpu::projection_parcels::{
    parcel_apply, parcel_move, parcel_pass, parcel_rest, parcel_start, ParcelWork,
};
use crate::grid::{interpolate, Grid, CENTRE_OFFSET, FACE_OFFSET};
use crate::numerics::Preconditioner;
use crate::params::{Params, PROJECTION_OPERATOR_PARCELS};
use crate::physics::packing::{packing_wall_velocity, PROJECTION_DENSE_MARGIN};
use crate::state::{CgReport, Fields, Parcels, StepStats};

/// The projection's scratch, kept by the CPU backend between steps so the time loop allocates
/// nothing: the parcels as the move would leave them and their scatter sums (the GPU reuses its
/// accumulators), and the CG's.
#[derive(Default)]
pub struct ProjectionWork {
    moved: Parcels,
    accumulators: Vec<i32>,
    cg: CgWork,
    /// The parcel operator's (`numerics.packing_projection_operator = "parcels"`).
    parcels: ParcelWork,
}

/// The solids fraction εp* the move would leave with the velocities as they are (without the
/// projection) into `projection_predicted_fraction`: every live parcel moved by Δt v and bounced
/// off the walls as `advect` moves it (those past the outlet leave), then scattered as pass 1
/// scatters (`scatter::scatter`) and decoded as `scatter_decode` decodes εp. The GPU adds the
/// parcels to its sums as it updates their velocities, so both sides get the same integers.
pub fn projection_predicted_fraction(
    p: &Params,
    parcels: &Parcels,
    w: &mut ProjectionWork,
    f: &mut Fields,
) {
    let n = (p.nx * p.ny) as usize;
    let h = p.dy * p.ny as f32;
    w.moved.clone_from(parcels);
    for k in 0..parcels.len() {
        if parcels.alive[k] == 0 {
            continue;
        }
        let [x, y] = parcels.pos[k];
        let [vx, vy] = parcels.vel[k];
        let (pos, _) = wall_bounce(p, [x + p.dt * vx, y + p.dt * vy], [vx, vy]);
        w.moved.pos[k] = pos;
        if pos[1] >= h {
            w.moved.alive[k] = 0;
        }
    }
    w.accumulators.resize(n, 0);
    crate::cpu::scatter::scatter_solids(p, &w.moved.pos, &w.moved.alive, &mut w.accumulators);
    for c in 0..n {
        f.projection_predicted_fraction[c] = w.accumulators[c] as f32 * p.solids_decode;
    }
}

/// `projection_excess`: into `projection_rhs`, max(0, εp* − εmax − `Params::projection_floor`)/Δt
/// per cell (1/s). A cell already past εmax is pulled back to it: holding it at its εp instead
/// let the scatter's noise ratchet the full bubbling bed's peak to 0.65 in 0.3 s without the
/// correction, and cost 749 repeats in 144 steps with it (docs/decisions/0020).
pub fn projection_excess(p: &Params, f: &mut Fields) {
    for (r, &e) in f
        .projection_rhs
        .iter_mut()
        .zip(&f.projection_predicted_fraction)
    {
        *r = (e - p.packing_limit - p.projection_floor).max(0.0) / p.dt;
    }
}

/// Whether cell c is in the dense region D (see the module).
fn dense(p: &Params, f: &Fields, c: usize) -> bool {
    f.solids_fraction[c] >= p.packing_limit - PROJECTION_DENSE_MARGIN || f.projection_rhs[c] > 0.0
}

/// The face coefficient εp_f of −∇·(εp ∇φ) between cells a and b (divided by h² where it is
/// applied), εp_f the denser side's: on the edge of D (a free surface) the mean with the empty
/// side would double the jump of φ there and push the top row up.
fn coef(eps: &[f32], a: usize, b: usize) -> f32 {
    eps[a].max(eps[b])
}

/// `projection_assemble`: the system of φ in the form of the pressure's CG
/// (`pressure_solve::System`). On D the face coefficients of −∇·(εp ∇φ) between two cells of D,
/// and a diagonal holding every non-wall face of the cell (a face to a cell off D is its φ = 0),
/// plus a tiny term that keeps a dense region touching no cell off D (packed wall to wall to the
/// top) regular; off D the identity row (its right-hand side is zero: a positive one puts the
/// cell in D), so φ = 0 there, where it is also set as the solve's start.
pub fn projection_assemble(p: &Params, f: &mut Fields) {
    let g = p.grid();
    let eps = &f.solids_fraction;
    for j in 0..g.ny {
        for i in 0..=g.nx {
            let on_d = i > 0 && i < g.nx && {
                let (a, b) = (g.cell(i - 1, j), g.cell(i, j));
                dense(p, f, a) && dense(p, f, b)
            };
            f.projection_coef_x[g.xface(i, j)] = if on_d {
                coef(eps, g.cell(i - 1, j), g.cell(i, j))
            } else {
                0.0
            };
        }
    }
    for j in 0..=g.ny {
        for i in 0..g.nx {
            let on_d = j > 0 && j < g.ny && {
                let (a, b) = (g.cell(i, j - 1), g.cell(i, j));
                dense(p, f, a) && dense(p, f, b)
            };
            f.projection_coef_y[g.yface(i, j)] = if on_d {
                coef(eps, g.cell(i, j - 1), g.cell(i, j))
            } else {
                0.0
            };
        }
    }
    for c in 0..g.n_cells() {
        f.projection_diag[c] = projection_diagonal(p, &g, f, c);
        // The solve starts from the last step's φ on D (the support of a packed bed changes
        // little from step to step) and from its solution, 0, off D.
        if !dense(p, f, c) {
            f.projection_potential[c] = 0.0;
        }
    }
}

/// The diagonal of cell c (1/m²): 1 off D.
fn projection_diagonal(p: &Params, g: &Grid, f: &Fields, c: usize) -> f32 {
    if !dense(p, f, c) {
        return 1.0;
    }
    let eps = &f.solids_fraction;
    let (ix2, iy2) = (1.0 / (g.dx * g.dx), 1.0 / (g.dy * g.dy));
    let (i, j) = g.cell_ij(c);
    let mut d = 1e-6 / (g.dx * g.dy);
    if i > 0 {
        d += coef(eps, g.cell(i - 1, j), c) * ix2;
    }
    if i + 1 < g.nx {
        d += coef(eps, g.cell(i + 1, j), c) * ix2;
    }
    if j > 0 {
        d += coef(eps, g.cell(i, j - 1), c) * iy2;
    }
    if j + 1 < g.ny {
        d += coef(eps, g.cell(i, j + 1), c) * iy2;
    }
    d
}

/// The solve of φ, warm-started by `projection_assemble`: the pressure's CG with one multigrid
/// V-cycle, its hierarchy coarsened from this step's system (D changes every step); half
/// Jacobi's iterations.
pub fn projection_solve(
    g: &Grid,
    f: &mut Fields,
    cg: &mut CgWork,
    tolerance: f32,
    max_iterations: u32,
) -> CgReport {
    let system = System {
        coef_x: &f.projection_coef_x,
        coef_y: &f.projection_coef_y,
        diag: &f.projection_diag,
        rhs: &f.projection_rhs,
    };
    system_solve(
        g,
        &system,
        &mut f.projection_potential,
        cg,
        tolerance,
        max_iterations,
        1,
        Preconditioner::Multigrid,
    )
}

/// `projection_velocity`: w = −∇φ per face, zero through the side walls and the outlet; the
/// distributor passes on the support of the face above it, as in the correction
/// (`packing::packing_wall_velocity`): with zero there the bottom half-row would get half.
pub fn projection_velocity(p: &Params, f: &mut Fields) {
    let g = p.grid();
    let phi = &f.projection_potential;
    for j in 0..g.ny {
        for i in 0..=g.nx {
            f.projection_velocity_x[g.xface(i, j)] = if i == 0 || i == g.nx {
                0.0
            } else {
                -(phi[g.cell(i, j)] - phi[g.cell(i - 1, j)]) / g.dx
            };
        }
    }
    let interior_y = |i: usize, j: usize| -(phi[g.cell(i, j)] - phi[g.cell(i, j - 1)]) / g.dy;
    for j in 0..=g.ny {
        for i in 0..g.nx {
            f.projection_velocity_y[g.yface(i, j)] = if j == 0 && g.ny > 1 {
                packing_wall_velocity(interior_y(i, 1), 1.0)
            } else if j == 0 || j == g.ny {
                0.0
            } else {
                interior_y(i, j)
            };
        }
    }
}

/// w interpolated at (x, y) (m/s), as the gather interpolates the face velocities.
fn projection_velocity_at(p: &Params, g: &Grid, f: &Fields, x: f32, y: f32) -> [f32; 2] {
    [
        interpolate(
            p,
            x,
            y,
            FACE_OFFSET,
            CENTRE_OFFSET,
            g.nx + 1,
            g.ny,
            |i, j| f.projection_velocity_x[g.xface(i, j)],
        ),
        interpolate(
            p,
            x,
            y,
            CENTRE_OFFSET,
            FACE_OFFSET,
            g.nx,
            g.ny + 1,
            |i, j| f.projection_velocity_y[g.yface(i, j)],
        ),
    ]
}

/// `projection_apply`: every live parcel's velocity plus w interpolated at it, before the next
/// pass predicts εp* again (the GPU adds the parcels to the sums in the same pass).
pub fn projection_apply(p: &Params, f: &Fields, parcels: &mut Parcels) {
    let g = p.grid();
    for k in 0..parcels.len() {
        if parcels.alive[k] == 0 {
            continue;
        }
        let [x, y] = parcels.pos[k];
        let [wx, wy] = projection_velocity_at(p, &g, f, x, y);
        parcels.vel[k][0] += wx;
        parcels.vel[k][1] += wy;
    }
}

/// `projection_move`: every live parcel's velocity plus w interpolated at it, then moved as
/// `gather_advect` moves it.
pub fn projection_move(
    p: &Params,
    f: &Fields,
    parcels: &mut Parcels,
    w: &ProjectionWork,
    stats: &mut StepStats,
) {
    if p.projection_operator == PROJECTION_OPERATOR_PARCELS {
        parcel_move(p, parcels, &w.parcels, stats);
        return;
    }
    let g = p.grid();
    let h = g.height();
    for k in 0..parcels.len() {
        if parcels.alive[k] == 0 {
            continue;
        }
        let [x, y] = parcels.pos[k];
        let [vx, vy] = parcels.vel[k];
        let [wx, wy] = projection_velocity_at(p, &g, f, x, y);
        advect(p, h, parcels, k, [vx + wx, vy + wy], stats);
    }
}

/// One pass of the projection (see the module): after the first, the last pass's w is added to
/// the velocities; then εp*, the excess past `Params::projection_floor`, the system, φ and w.
/// At Δt = 0 (the start-up's gather, `Solver::new`) nothing is pushed. The solve's report
/// (zero iterations: no excess, w = 0).
pub fn projection_pass(
    p: &Params,
    f: &mut Fields,
    parcels: &mut Parcels,
    w: &mut ProjectionWork,
    tolerance: f32,
    max_iterations: u32,
    first: bool,
) -> CgReport {
    let on_parcels = p.projection_operator == PROJECTION_OPERATOR_PARCELS;
    let mut faces = CgReport {
        converged: true,
        ..Default::default()
    };
    if on_parcels && first && p.dt > 0.0 {
        // The velocities take the face projection's w, a pressure at εmax that is zero across
        // every free surface; the parcel operator then corrects the positions only. Its own
        // push, kept in the velocities, held a bed at 1.5 Umf packed (docs/decisions/0022).
        projection_predicted_fraction(p, parcels, w, f);
        projection_excess(p, f);
        projection_assemble(p, f);
        faces = projection_solve(&p.grid(), f, &mut w.cg, tolerance, max_iterations);
        projection_velocity(p, f);
        projection_apply(p, f, parcels);
    }
    match (first, on_parcels) {
        (true, true) => parcel_start(parcels, &mut w.parcels),
        (false, true) => parcel_apply(parcels, &w.parcels),
        (false, false) => projection_apply(p, f, parcels),
        (true, false) => {}
    }
    if p.dt <= 0.0 {
        f.projection_potential.fill(0.0);
        projection_velocity(p, f);
        if on_parcels {
            parcel_rest(parcels.len(), f, &mut w.parcels);
        }
        return CgReport {
            converged: true,
            ..Default::default()
        };
    }
    projection_predicted_fraction(p, parcels, w, f);
    projection_excess(p, f);
    if on_parcels {
        let r = parcel_pass(
            p,
            f,
            &w.moved.pos,
            &w.moved.alive,
            |f, c| dense(p, f, c),
            &mut w.parcels,
            tolerance,
            max_iterations,
            first,
        );
        return CgReport {
            iterations: faces.iterations + r.iterations,
            converged: faces.converged && r.converged,
            ..r
        };
    }
    projection_assemble(p, f);
    let r = projection_solve(&p.grid(), f, &mut w.cg, tolerance, max_iterations);
    projection_velocity(p, f);
    r
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::packing::{PROJECTION_MAX_ITERATIONS, PROJECTION_TOLERANCE};
    use crate::state::ACC_PLANES;

    /// A 4 × 12 column of 1 cm cells, εmax 0.6, one parcel at every cell centre of the bottom
    /// `rows` rows (so each cell's mean velocity is its parcel's), those cells at `eps`.
    fn column(rows: usize, eps: f32, vel: [f32; 2]) -> (Params, Fields, Parcels) {
        let (nx, ny, h) = (4usize, 12usize, 0.01f32);
        let mut p = Params {
            nx: nx as u32,
            ny: ny as u32,
            dx: h,
            dy: h,
            lz: 0.01,
            dt: 1e-3,
            packing_limit: 0.6,
            ..bytemuck::Zeroable::zeroed()
        };
        let fixed = crate::grid::CIC_ONE as f32;
        p.inv_dx_fixed = fixed / h;
        p.inv_dy_fixed = fixed / h;
        // 10⁶ counts per unit of εp, each parcel `eps` of its cell's.
        p.solids_unit = eps * 1e6 / (fixed * fixed);
        p.solids_decode = 1e-6;
        let g = p.grid();
        let mut f = Fields::new(&g);
        let mut parcels = Parcels::default();
        for j in 0..rows {
            for i in 0..nx {
                f.solids_fraction[g.cell(i, j)] = eps;
                let (x, y) = g.cell_centre(i, j);
                parcels.pos.push([x, y]);
                parcels.vel.push(vel);
                parcels.drag.push(0.0);
                parcels.alive.push(1);
            }
        }
        (p, f, parcels)
    }

    fn max_predicted(p: &Params, f: &Fields, parcels: &Parcels) -> f32 {
        let mut f = f.clone();
        projection_predicted_fraction(p, parcels, &mut ProjectionWork::default(), &mut f);
        f.projection_predicted_fraction
            .into_iter()
            .fold(0.0, f32::max)
    }

    #[test]
    fn the_solids_scatter_is_the_full_scatters_solids_plane() {
        let (p, _, mut parcels) = column(6, 0.55, [0.1, -0.2]);
        // Off the cell centres, some at the walls and one dead: every weight and clamp path.
        for (k, pos) in parcels.pos.iter_mut().enumerate() {
            pos[0] = (pos[0] + 0.0037 * k as f32) % 0.04;
            pos[1] += 0.0021 * (k % 5) as f32;
        }
        parcels.alive[3] = 0;
        let n = (p.nx * p.ny) as usize;
        let mut full = vec![0; ACC_PLANES * n];
        crate::cpu::scatter::scatter(&p, &parcels, &mut full);
        let mut solids = vec![7; n];
        crate::cpu::scatter::scatter_solids(&p, &parcels.pos, &parcels.alive, &mut solids);
        assert_eq!(solids, full[..n]);
        assert!(solids.iter().any(|&c| c > 0));
    }

    /// The largest εp of a scatter of the parcels where they are.
    fn max_scattered(p: &Params, parcels: &Parcels) -> f32 {
        let mut acc = vec![0; ACC_PLANES * (p.nx * p.ny) as usize];
        crate::cpu::scatter::scatter(p, parcels, &mut acc);
        let n = (p.nx * p.ny) as usize;
        acc[..n]
            .iter()
            .map(|&c| c as f32 * p.solids_decode)
            .fold(0.0, f32::max)
    }

    /// The projection (up to three passes, as `Solver::step` runs them) and the move; the CG
    /// iterations.
    fn project(p: &Params, f: &Fields, parcels: &mut Parcels) -> usize {
        let (mut f, mut p) = (f.clone(), *p);
        let mut w = ProjectionWork::default();
        let mut iterations = 0;
        for pass in 0..3 {
            p.projection_floor = crate::physics::packing::projection_floor(p.solids_decode, pass);
            let r = projection_pass(
                &p,
                &mut f,
                parcels,
                &mut w,
                PROJECTION_TOLERANCE,
                PROJECTION_MAX_ITERATIONS as u32,
                pass == 0,
            );
            assert!(r.converged);
            iterations += r.iterations as usize;
            if r.iterations == 0 {
                break;
            }
        }
        projection_move(&p, &f, parcels, &w, &mut StepStats::default());
        iterations
    }

    #[test]
    fn a_packed_column_falling_onto_the_distributor_is_held() {
        // Falling at 0.1 m/s the bottom row would reach 0.6 + 1e-3·0.06/0.01 = 0.606.
        let (p, f, mut parcels) = column(6, 0.6, [0.0, -0.1]);
        // 1 % of a cell (1e-4 m) of row 1 falls into row 0, as the fixed-point CIC weights
        // resolve it (328/32768 of the cell, 0.606006), and the rows above shift alike.
        let before = max_predicted(&p, &f, &parcels);
        assert!((before - 0.606).abs() < 5e-5, "{before}");
        let iterations = project(&p, &f, &mut parcels);
        assert!(iterations > 0);
        // No cell past εmax + the floor (1e-4 here) after the move, within the CG's tolerance
        // (1e-5 of the 6/s excess rate, times Δt) and the fixed-point CIC weights: the move
        // left (1.7e-6 m) is 5.5 quanta of 1/32768 cell, each 1.8e-5 of εp here, so it packs
        // row 0 to within two quanta of the floor.
        let after = max_scattered(&p, &parcels);
        assert!(after <= 0.6 + 1e-4 + 4e-5, "{after}");
        // The support passes up the whole column: φ is linear in height from the distributor
        // to the free surface (−∇·(0.6 ∇φ) = rhs in the bottom row only), so −∇φ is the same
        // on every face and every parcel slows alike, to the fall the floor leaves:
        // 1e-4 h/(εmax Δt) = 1.7e-3 m/s, give or take the excess's quantum (1.8e-5 of the
        // 1e-4 floor, so ±0.3e-3 m/s).
        for (k, v) in parcels.vel.iter().enumerate() {
            assert!(
                v[1] < 0.0 && (v[1] + 1.67e-3).abs() < 3.5e-4,
                "parcel {k} moves at {}",
                v[1]
            );
            // The columns' excesses differ by the fixed-point quanta of their weights (1.8e-5
            // of εp in a 6e-3 excess), so their φ by ~0.3 %: a sideways push of a thousandth
            // of the 0.1 m/s fall at most.
            assert!(v[0].abs() < 1e-4, "parcel {k} pushed sideways: {v:?}");
        }
    }

    /// The column on the parcel operator, each parcel split into four at the quarter points of
    /// its cell. With one parcel at each centre no hat of the top row's reaches the empty row
    /// above, so at first order the column cannot rise and K has no solution (the parcel
    /// operator's limit, docs/decisions/0022); a bed's parcels spread over their cells.
    fn on_parcels((mut p, f, parcels): (Params, Fields, Parcels)) -> (Params, Fields, Parcels) {
        p.projection_operator = PROJECTION_OPERATOR_PARCELS;
        p.solids_unit /= 4.0;
        let q = p.dx / 4.0;
        let mut spread = Parcels::default();
        for k in 0..parcels.len() {
            for [ox, oy] in [[-q, -q], [q, -q], [-q, q], [q, q]] {
                spread
                    .pos
                    .push([parcels.pos[k][0] + ox, parcels.pos[k][1] + oy]);
                spread.vel.push(parcels.vel[k]);
                spread.drag.push(0.0);
                spread.alive.push(1);
            }
        }
        (p, f, spread)
    }

    #[test]
    fn a_packed_column_falling_onto_the_distributor_is_stopped_by_the_parcel_operator() {
        let (p, f, mut parcels) = on_parcels(column(6, 0.6, [0.0, -0.1]));
        assert!(project(&p, &f, &mut parcels) > 0);
        // As with the faces (same floor, CG tolerance and CIC quanta), in one pass.
        let after = max_scattered(&p, &parcels);
        assert!(after <= 0.6 + 1e-4 + 4e-5, "{after}");
        // The velocities are the faces' (the same first solve as the face test above): every
        // parcel slows alike to the fall the floor leaves, 1.7e-3 ± 0.35e-3 m/s.
        for (k, v) in parcels.vel.iter().enumerate() {
            assert!(
                v[1] < 0.0 && (v[1] + 1.67e-3).abs() < 3.5e-4,
                "parcel {k} moves at {}",
                v[1]
            );
            assert!(v[0].abs() < 1e-4, "parcel {k} pushed sideways: {v:?}");
        }
    }

    #[test]
    fn the_parcel_operator_leaves_a_lifting_plug_and_a_loose_bed_alone() {
        let (p, f, mut parcels) = on_parcels(column(6, 0.6, [0.0, 0.2]));
        assert_eq!(project(&p, &f, &mut parcels), 0);
        assert!(parcels.vel.iter().all(|v| *v == [0.0, 0.2]));
        let (p, f, mut parcels) = on_parcels(column(6, 0.3, [0.0, -1.0]));
        assert_eq!(project(&p, &f, &mut parcels), 0);
        assert!(parcels.vel.iter().all(|v| *v == [0.0, -1.0]));
    }

    #[test]
    fn a_packed_plug_lifting_off_keeps_its_velocity() {
        // Moving up as one body it compresses nothing: the anchor's per-parcel limiting held
        // such a plug down (docs/decisions/0002, variant 2).
        let (p, f, mut parcels) = column(6, 0.6, [0.0, 0.2]);
        assert_eq!(project(&p, &f, &mut parcels), 0);
        assert!(parcels.vel.iter().all(|v| *v == [0.0, 0.2]));
    }

    #[test]
    fn nothing_moves_at_a_zero_step() {
        let (mut p, f, mut parcels) = column(6, 0.6, [0.0, -0.1]);
        p.dt = 0.0;
        assert_eq!(project(&p, &f, &mut parcels), 0);
        assert!(parcels.vel.iter().all(|v| *v == [0.0, -0.1]));
    }

    #[test]
    fn a_loose_bed_converging_is_left_alone() {
        // 0.3 packing at 1 m/s into the distributor reaches 0.3 + 1e-3·0.3/0.01 = 0.33.
        let (p, f, mut parcels) = column(6, 0.3, [0.0, -1.0]);
        assert_eq!(project(&p, &f, &mut parcels), 0);
        assert!(parcels.vel.iter().all(|v| *v == [0.0, -1.0]));
    }
}
