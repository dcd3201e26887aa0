//! Pass 3, `gas_predictor` (CPU twin of `shaders/gas_predictor.wgsl`): the gas momentum
//! predictor with implicit drag and the pressure-equation face coefficients.
//!
//! Pressure–velocity coupling is a projection on the staggered grid. The predictor leaves the
//! pressure gradient out, u* = [εgρg u/Δt − εgρg (u·∇)u + εg μg ∇²u + εgρg g + β v_d] Δt_eff with
//! Δt_eff = 1/(εgρg/Δt + β); the corrected velocity is u = u* − Δt_eff εg ∇p, and continuity
//! ∇·(εg u) = −∂εg/∂t gives the SPD system ∇·(εg² Δt_eff ∇p) = ∇·(εg u*) + ∂εg/∂t. Solving for
//! p itself (the correction p′ = p − pⁿ in SPEC §3.3, same matrix) warm-starts CG from pⁿ and makes
//! the tolerance relative to the full right-hand side.

use super::gas_fraction::gas_fraction;
use crate::grid::Grid;
use crate::params::Params;
use crate::state::Fields;

/// Gas fraction, drag coefficient and drag-weighted parcel velocity (component `comp`) on the
/// face between cells a and b.
#[inline]
fn face_coupling(f: &Fields, a: usize, b: usize, comp: usize) -> (f32, f32, f32) {
    let eg = 0.5 * (gas_fraction(f.solids_fraction[a]) + gas_fraction(f.solids_fraction[b]));
    let beta = 0.5 * (f.drag_coefficient[a] + f.drag_coefficient[b]);
    let beta_v = 0.5
        * (f.drag_coefficient[a] * f.drag_velocity[a][comp]
            + f.drag_coefficient[b] * f.drag_velocity[b][comp]);
    (eg, beta, beta_v)
}

/// First-order upwind derivative of `q` along a direction with advecting velocity `a`.
#[inline]
fn upwind(a: f32, q_minus: f32, q: f32, q_plus: f32, h: f32) -> f32 {
    if a > 0.0 {
        a * (q - q_minus) / h
    } else {
        a * (q_plus - q) / h
    }
}

/// x-velocity at x-face (i, j) with ghosts: no-slip at the bottom (tangential velocity of the
/// distributor is zero), zero gradient at the outlet.
fn u_at(g: &Grid, u: &[f32], i: usize, j: i64) -> f32 {
    if j < 0 {
        -u[g.xface(i, 0)]
    } else if j as usize >= g.ny {
        u[g.xface(i, g.last_row())]
    } else {
        u[g.xface(i, j as usize)]
    }
}

/// y-velocity at y-face (i, j) with no-slip ghosts at the side walls.
fn v_at(g: &Grid, v: &[f32], i: i64, j: usize) -> f32 {
    if i < 0 {
        -v[g.yface(0, j)]
    } else if i as usize >= g.nx {
        -v[g.yface(g.last_column(), j)]
    } else {
        v[g.yface(i as usize, j)]
    }
}

/// Pass 3: predicted face velocities u*, v* and the pressure coefficients K = εg² Δt_eff.
pub fn gas_predictor(p: &Params, f: &mut Fields) {
    let g = p.grid();
    let (rho, mu, dt) = (p.gas_density, p.gas_viscosity, p.dt);
    let u = &f.gas_velocity_x;
    let v = &f.gas_velocity_y;
    // x-faces
    for j in 0..g.ny {
        for i in 0..=g.nx {
            let k = g.xface(i, j);
            if g.xface_on_side_wall(i) {
                f.gas_predicted_x[k] = 0.0;
                f.pressure_coef_x[k] = 0.0;
                continue;
            }
            let (a, b) = (g.cell(i - 1, j), g.cell(i, j));
            let (eg, beta, beta_v) = face_coupling(f, a, b, 0);
            let uc = u[k];
            let vc = 0.25
                * (v[g.yface(i - 1, j)]
                    + v[g.yface(i, j)]
                    + v[g.yface(i - 1, j + 1)]
                    + v[g.yface(i, j + 1)]);
            let (uw, ue) = (u[g.xface(i - 1, j)], u[g.xface(i + 1, j)]);
            let (us, un) = (u_at(&g, u, i, j as i64 - 1), u_at(&g, u, i, j as i64 + 1));
            let conv = upwind(uc, uw, uc, ue, g.dx) + upwind(vc, us, uc, un, g.dy);
            let lap = (ue - 2.0 * uc + uw) / (g.dx * g.dx) + (un - 2.0 * uc + us) / (g.dy * g.dy);
            let inertia = eg * rho / dt;
            let dt_eff = 1.0 / (inertia + beta);
            f.gas_predicted_x[k] =
                (inertia * uc - eg * rho * conv + eg * mu * lap + beta_v) * dt_eff;
            f.pressure_coef_x[k] = eg * eg * dt_eff;
        }
    }
    // y-faces
    for j in 0..=g.ny {
        for i in 0..g.nx {
            let k = g.yface(i, j);
            if j == 0 {
                // Inlet (or closed bottom): the superficial flux εg v is prescribed.
                let x0 = i as f32 * g.dx;
                let eg = gas_fraction(f.solids_fraction[g.cell(i, 0)]);
                f.gas_predicted_y[k] = p.inflow_at(x0, x0 + g.dx) / eg;
                f.pressure_coef_y[k] = 0.0;
                continue;
            }
            let top = g.yface_is_outlet(j);
            let (a, b) = if top {
                (g.cell(i, j - 1), g.cell(i, j - 1))
            } else {
                (g.cell(i, j - 1), g.cell(i, j))
            };
            let (eg, beta, beta_v) = face_coupling(f, a, b, 1);
            let vc = v[k];
            let uc = if top {
                0.5 * (u[g.xface(i, j - 1)] + u[g.xface(i + 1, j - 1)])
            } else {
                0.25 * (u[g.xface(i, j - 1)]
                    + u[g.xface(i + 1, j - 1)]
                    + u[g.xface(i, j)]
                    + u[g.xface(i + 1, j)])
            };
            let vs = v[g.yface(i, j - 1)];
            let vn = if top { vc } else { v[g.yface(i, j + 1)] };
            let (vw, ve) = (v_at(&g, v, i as i64 - 1, j), v_at(&g, v, i as i64 + 1, j));
            let conv = upwind(uc, vw, vc, ve, g.dx) + upwind(vc, vs, vc, vn, g.dy);
            let lap = (ve - 2.0 * vc + vw) / (g.dx * g.dx) + (vn - 2.0 * vc + vs) / (g.dy * g.dy);
            let inertia = eg * rho / dt;
            let dt_eff = 1.0 / (inertia + beta);
            f.gas_predicted_y[k] =
                (inertia * vc - eg * rho * conv + eg * mu * lap + eg * rho * p.gravity_y + beta_v)
                    * dt_eff;
            f.pressure_coef_y[k] = eg * eg * dt_eff;
        }
    }
}
