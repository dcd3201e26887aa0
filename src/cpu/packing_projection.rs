//! `packing_projection` (in `gather_advect`, between the velocity update and the move;
//! `numerics.packing_projection`, CPU backend only so far): the guard at εmax of SPEC §2.4 as a
//! projection of the parcels' new velocities, so that the KTGF p_p, not a limiter below εmax,
//! carries the dense phase (issue 27, docs/decisions/0020).
//!
//! The solids flux the new velocities would carry on every face (`predicted_solids_fraction`)
//! predicts each cell's εp* = εp − Δt ∇·(εp v̄). In the dense region D (cells within
//! [`PROJECTION_DENSE_MARGIN`] of εmax, and every cell the flux would pack past εmax) solve
//!
//!   −∇·(εp_f ∇φ) = max(0, εp* − εmax)/Δt,  φ = 0 outside D, no flux through the walls,
//!
//! and add w = −∇φ to every parcel's velocity. The right-hand side is ≥ 0 and the boundary data
//! zero, so φ ≥ 0: the projection only pushes apart, and only the compression past εmax is
//! removed (εp* becomes min(εp*, εmax) in D). Through a packed column φ is harmonic, so the
//! column's support is carried like a pressure, in one solve; a packed plug that lifts off or
//! shears compresses nothing and keeps its velocity. Positions do not move here: what the
//! scatter's parcel noise leaves past εmax is the implicit correction's, which then keeps none
//! of its u_c as velocity (`Solver::step`).

use super::gather_advect::interpolate;
use super::pressure_solve::{system_solve, CgWork, System};
use crate::grid::{cic_weights, weight_fraction, Grid, CENTRE_OFFSET, FACE_OFFSET};
use crate::numerics::Preconditioner;
use crate::packing::{
    packing_wall_velocity, PROJECTION_DENSE_MARGIN, PROJECTION_MAX_ITERATIONS, PROJECTION_TOLERANCE,
};
use crate::params::Params;
use crate::state::{Fields, Parcels};

/// The projection's scratch, kept by the CPU backend between steps so the time loop allocates
/// nothing: the cells' new mean velocity and its CIC weights, εp*, the dense region, the system
/// and φ.
#[derive(Default)]
pub struct ProjectionWork {
    weight: Vec<f32>,
    velocity: Vec<[f32; 2]>,
    predicted: Vec<f32>,
    dense: Vec<bool>,
    coef_x: Vec<f32>,
    coef_y: Vec<f32>,
    diag: Vec<f32>,
    rhs: Vec<f32>,
    phi: Vec<f32>,
    cg: CgWork,
}

/// The cloud-in-cell mean velocity of the live parcels in every cell (m/s) into `v`, zero in a
/// cell none reaches (`weight`: scratch for the CIC weight sums). Weighted as the scatter
/// weights εp (every parcel carries the same volume).
pub fn cell_velocity(
    p: &Params,
    g: &Grid,
    parcels: &Parcels,
    weight: &mut Vec<f32>,
    v: &mut Vec<[f32; 2]>,
) {
    let n = g.n_cells();
    weight.clear();
    weight.resize(n, 0.0);
    v.clear();
    v.resize(n, [0.0; 2]);
    for k in 0..parcels.len() {
        if parcels.alive[k] == 0 {
            continue;
        }
        let [x, y] = parcels.pos[k];
        let [vx, vy] = parcels.vel[k];
        let (i0, i1, wx0, wx1) = cic_weights(x, p.inv_dx_fixed, CENTRE_OFFSET, g.nx);
        let (j0, j1, wy0, wy1) = cic_weights(y, p.inv_dy_fixed, CENTRE_OFFSET, g.ny);
        for (c, w) in [
            (g.cell(i0, j0), wx0 * wy0),
            (g.cell(i1, j0), wx1 * wy0),
            (g.cell(i0, j1), wx0 * wy1),
            (g.cell(i1, j1), wx1 * wy1),
        ] {
            let w = weight_fraction(w);
            weight[c] += w;
            v[c][0] += w * vx;
            v[c][1] += w * vy;
        }
    }
    for (vc, &m) in v.iter_mut().zip(weight.iter()) {
        if m > 0.0 {
            *vc = [vc[0] / m, vc[1] / m];
        }
    }
}

/// εp* of every cell after the flux the velocities carry for `dt`: on each face the
/// solids-weighted mean velocity v_f = (εa va + εb vb)/(εa + εb) times the upwind cell's εp
/// (a plain face mean would see a flux out of an empty cell, so a plug rising into the freeboard
/// would seem to compress its top row); walls, distributor and outlet carry none.
pub fn predicted_solids_fraction(
    g: &Grid,
    dt: f32,
    eps: &[f32],
    v: &[[f32; 2]],
    out: &mut Vec<f32>,
) {
    let flux = |a: usize, b: usize, axis: usize| {
        let mass = eps[a] + eps[b];
        if mass <= 0.0 {
            return 0.0;
        }
        let vf = (eps[a] * v[a][axis] + eps[b] * v[b][axis]) / mass;
        vf * if vf > 0.0 { eps[a] } else { eps[b] }
    };
    let fx = |i: usize, j: usize| {
        if i == 0 || i == g.nx {
            0.0
        } else {
            flux(g.cell(i - 1, j), g.cell(i, j), 0)
        }
    };
    let fy = |i: usize, j: usize| {
        if j == 0 || j == g.ny {
            0.0
        } else {
            flux(g.cell(i, j - 1), g.cell(i, j), 1)
        }
    };
    out.clear();
    out.extend((0..g.n_cells()).map(|c| {
        let (i, j) = g.cell_ij(c);
        let div = (fx(i + 1, j) - fx(i, j)) / g.dx + (fy(i, j + 1) - fy(i, j)) / g.dy;
        eps[c] - dt * div
    }));
}

/// The face coefficient εp_f of −∇·(εp ∇φ) between cells a and b (divided by h² where it is
/// applied), εp_f the denser side's: on the edge of D (a free surface) the mean with the empty
/// side would double the jump of φ there and push the top row up.
fn coef(eps: &[f32], a: usize, b: usize) -> f32 {
    eps[a].max(eps[b])
}

/// The system of φ in the form of the pressure's CG (`pressure_solve::System`): on D the face
/// coefficients of −∇·(εp ∇φ) between two cells of D, and a diagonal holding every non-wall
/// face of the cell (a face to a cell off D is its φ = 0), plus a tiny term that keeps a dense
/// region touching no cell off D (packed wall to wall to the top) regular; off D the identity
/// row with a zero right-hand side, so φ = 0 there. `w.rhs` holds max(0, εp* − εmax)/Δt.
fn assemble(g: &Grid, eps: &[f32], dense: &[bool], w: &mut ProjectionWork) {
    let regular = 1e-6 / (g.dx * g.dy);
    w.coef_x.clear();
    w.coef_x.resize(g.n_xfaces(), 0.0);
    w.coef_y.clear();
    w.coef_y.resize(g.n_yfaces(), 0.0);
    w.diag.clear();
    w.diag.resize(g.n_cells(), 1.0);
    for j in 0..g.ny {
        for i in 1..g.nx {
            let (a, b) = (g.cell(i - 1, j), g.cell(i, j));
            if dense[a] && dense[b] {
                w.coef_x[g.xface(i, j)] = coef(eps, a, b);
            }
        }
    }
    for j in 1..g.ny {
        for i in 0..g.nx {
            let (a, b) = (g.cell(i, j - 1), g.cell(i, j));
            if dense[a] && dense[b] {
                w.coef_y[g.yface(i, j)] = coef(eps, a, b);
            }
        }
    }
    let (ix2, iy2) = (1.0 / (g.dx * g.dx), 1.0 / (g.dy * g.dy));
    for (c, &in_d) in dense.iter().enumerate() {
        if !in_d {
            w.rhs[c] = 0.0;
            continue;
        }
        let (i, j) = g.cell_ij(c);
        let mut d = regular;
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
        w.diag[c] = d;
    }
}

/// Project the live parcels' velocities (see the module); returns the CG iterations (0: no
/// cell would pack past εmax, nothing changed).
pub fn packing_projection(
    p: &Params,
    f: &Fields,
    parcels: &mut Parcels,
    w: &mut ProjectionWork,
) -> usize {
    // The start-up's gather at Δt = 0 (`Solver::new`) moves nothing and packs nothing.
    if p.dt <= 0.0 {
        return 0;
    }
    let g = p.grid();
    let eps = &f.solids_fraction;
    cell_velocity(p, &g, parcels, &mut w.weight, &mut w.velocity);
    predicted_solids_fraction(&g, p.dt, eps, &w.velocity, &mut w.predicted);
    let emax = p.packing_limit;
    w.rhs.clear();
    w.rhs
        .extend(w.predicted.iter().map(|&e| (e - emax).max(0.0) / p.dt));
    if w.rhs.iter().all(|&r| r == 0.0) {
        return 0;
    }
    let mut dense = std::mem::take(&mut w.dense);
    dense.clear();
    dense.extend(
        (0..g.n_cells()).map(|c| eps[c] >= emax - PROJECTION_DENSE_MARGIN || w.rhs[c] > 0.0),
    );
    assemble(&g, eps, &dense, w);
    w.dense = dense;
    w.phi.clear();
    w.phi.resize(g.n_cells(), 0.0);
    let system = System {
        coef_x: &w.coef_x,
        coef_y: &w.coef_y,
        diag: &w.diag,
        rhs: &w.rhs,
    };
    let report = system_solve(
        &g,
        &system,
        &mut w.phi,
        &mut w.cg,
        PROJECTION_TOLERANCE,
        PROJECTION_MAX_ITERATIONS as u32,
        1,
        Preconditioner::Jacobi,
    );
    let phi = &w.phi;
    let wx = |i: usize, j: usize| {
        if i == 0 || i == g.nx {
            0.0
        } else {
            -(phi[g.cell(i, j)] - phi[g.cell(i - 1, j)]) / g.dx
        }
    };
    let w_interior_y = |i: usize, j: usize| -(phi[g.cell(i, j)] - phi[g.cell(i, j - 1)]) / g.dy;
    // The distributor passes on the support of the face above it, as in the correction
    // (`packing::packing_wall_velocity`): with zero there the bottom half-row would get half.
    let wy = |i: usize, j: usize| {
        if j == 0 && g.ny > 1 {
            packing_wall_velocity(w_interior_y(i, 1), 1.0)
        } else if j == 0 || j == g.ny {
            0.0
        } else {
            w_interior_y(i, j)
        }
    };
    for k in 0..parcels.len() {
        if parcels.alive[k] == 0 {
            continue;
        }
        let [x, y] = parcels.pos[k];
        parcels.vel[k][0] += interpolate(p, x, y, FACE_OFFSET, CENTRE_OFFSET, g.nx + 1, g.ny, wx);
        parcels.vel[k][1] += interpolate(p, x, y, CENTRE_OFFSET, FACE_OFFSET, g.nx, g.ny + 1, wy);
    }
    report.iterations as usize
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let g = p.grid();
        let (mut weight, mut v, mut predicted) = (Vec::new(), Vec::new(), Vec::new());
        cell_velocity(p, &g, parcels, &mut weight, &mut v);
        predicted_solids_fraction(&g, p.dt, &f.solids_fraction, &v, &mut predicted);
        predicted.into_iter().fold(0.0, f32::max)
    }

    fn project(p: &Params, f: &Fields, parcels: &mut Parcels) -> usize {
        packing_projection(p, f, parcels, &mut ProjectionWork::default())
    }

    #[test]
    fn a_packed_column_falling_onto_the_distributor_is_held() {
        // Falling at 0.1 m/s the bottom row would reach 0.6 + 1e-3·0.06/0.01 = 0.606.
        let (p, f, mut parcels) = column(6, 0.6, [0.0, -0.1]);
        assert!((max_predicted(&p, &f, &parcels) - 0.606).abs() < 1e-5);
        let iterations = project(&p, &f, &mut parcels);
        assert!(iterations > 0);
        // No cell past εmax after it, within the CG's tolerance (1e-5 of the 6/s excess rate,
        // times Δt) and f32 rounding of εp (1e-6).
        let after = max_predicted(&p, &f, &parcels);
        assert!(after <= 0.6 + 2e-6, "{after}");
        // The support passes up the whole column: φ is linear in height from the distributor
        // to the free surface (−∇·(0.6 ∇φ) = 6/s in the bottom row only), so −∇φ is the
        // 0.1 m/s of the fall on every face and every parcel stops; f32 rounding of the φ
        // differences leaves ~1e-6 m/s.
        for (k, v) in parcels.vel.iter().enumerate() {
            assert!(v[1].abs() < 1e-5, "parcel {k} moves at {}", v[1]);
            assert!(v[0].abs() < 1e-6, "parcel {k} pushed sideways: {v:?}");
        }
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
