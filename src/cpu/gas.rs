//! Passes 3–5 for the gas (CPU twins of `shaders/gas.wgsl`): momentum predictor with implicit
//! drag, pressure-equation assembly, velocity correction.
//!
//! Pressure–velocity coupling is a projection on the staggered grid. The predictor leaves the
//! pressure gradient out, u* = [εgρg u/Δt − εgρg (u·∇)u + εg μg ∇²u + εgρg g + β v_d] Δt_eff with
//! Δt_eff = 1/(εgρg/Δt + β); the corrected velocity is u = u* − Δt_eff εg ∇p, and continuity
//! ∇·(εg u) = −∂εg/∂t gives the SPD system ∇·(εg² Δt_eff ∇p) = ∇·(εg u*) + ∂εg/∂t. Solving for
//! p itself (the correction p′ = p − pⁿ in SPEC §3.3, same matrix) warm-starts CG from pⁿ and makes
//! the tolerance relative to the full right-hand side.

use crate::grid::Grid;
use crate::params::Params;
use crate::state::Fields;

/// Gas volume fraction at a cell, floored so a momentarily overpacked cell keeps a finite
/// pressure coefficient.
#[inline]
pub fn gas_fraction(eps_p: f32) -> f32 {
    (1.0 - eps_p).max(0.05)
}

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
        u[g.xface(i, g.ny - 1)]
    } else {
        u[g.xface(i, j as usize)]
    }
}

/// y-velocity at y-face (i, j) with no-slip ghosts at the side walls.
fn v_at(g: &Grid, v: &[f32], i: i64, j: usize) -> f32 {
    if i < 0 {
        -v[g.yface(0, j)]
    } else if i as usize >= g.nx {
        -v[g.yface(g.nx - 1, j)]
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
            if i == 0 || i == g.nx {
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
            let top = j == g.ny;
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

/// Gas fraction used for the flux through x-face k (walls carry no flux).
fn xface_gas_fraction(g: &Grid, f: &Fields, i: usize, j: usize) -> f32 {
    if i == 0 || i == g.nx {
        0.0
    } else {
        0.5 * (gas_fraction(f.solids_fraction[g.cell(i - 1, j)])
            + gas_fraction(f.solids_fraction[g.cell(i, j)]))
    }
}

/// Gas fraction used for the flux through y-face (i, j).
fn yface_gas_fraction(g: &Grid, f: &Fields, i: usize, j: usize) -> f32 {
    if j == 0 {
        gas_fraction(f.solids_fraction[g.cell(i, 0)])
    } else if j == g.ny {
        gas_fraction(f.solids_fraction[g.cell(i, g.ny - 1)])
    } else {
        0.5 * (gas_fraction(f.solids_fraction[g.cell(i, j - 1)])
            + gas_fraction(f.solids_fraction[g.cell(i, j)]))
    }
}

/// Pass 4a: b = −(∇·(εg u*) + ∂εg/∂t) and the diagonal of A, where
/// (A p)_P = Σ_faces K_f (p_P − p_nb)/h² and the outlet face (p = 0 half a cell above the top
/// centres) contributes 2 K p_P / dy².
pub fn pressure_assemble(p: &Params, f: &mut Fields) {
    let g = p.grid();
    for j in 0..g.ny {
        for i in 0..g.nx {
            let c = g.cell(i, j);
            let flux_x =
                |ii: usize| xface_gas_fraction(&g, f, ii, j) * f.gas_predicted_x[g.xface(ii, j)];
            let flux_y =
                |jj: usize| yface_gas_fraction(&g, f, i, jj) * f.gas_predicted_y[g.yface(i, jj)];
            let div = (flux_x(i + 1) - flux_x(i)) / g.dx + (flux_y(j + 1) - flux_y(j)) / g.dy;
            // ∂εg/∂t = −∂εp/∂t, lagged one step (the εp change the last advection produced).
            let d_eg_dt = -(f.solids_fraction[c] - f.solids_fraction_prev[c]) / p.dt_prev;
            f.pressure_rhs[c] = -(div + d_eg_dt);
            let kx = f.pressure_coef_x[g.xface(i, j)] + f.pressure_coef_x[g.xface(i + 1, j)];
            let top = if j + 1 == g.ny { 2.0 } else { 1.0 };
            let ky = f.pressure_coef_y[g.yface(i, j)] + top * f.pressure_coef_y[g.yface(i, j + 1)];
            f.pressure_diag[c] = kx / (g.dx * g.dx) + ky / (g.dy * g.dy);
        }
    }
}

/// y = A x for the pressure matrix (the CG operator; CPU twin of `cg.wgsl`'s `pressure_apply`).
pub fn pressure_apply(g: &Grid, f: &Fields, x: &[f32], y: &mut [f32]) {
    let (ix2, iy2) = (1.0 / (g.dx * g.dx), 1.0 / (g.dy * g.dy));
    for j in 0..g.ny {
        for i in 0..g.nx {
            let c = g.cell(i, j);
            let xp = x[c];
            let mut s = f.pressure_diag[c] * xp;
            if i > 0 {
                s -= f.pressure_coef_x[g.xface(i, j)] * ix2 * x[g.cell(i - 1, j)];
            }
            if i + 1 < g.nx {
                s -= f.pressure_coef_x[g.xface(i + 1, j)] * ix2 * x[g.cell(i + 1, j)];
            }
            if j > 0 {
                s -= f.pressure_coef_y[g.yface(i, j)] * iy2 * x[g.cell(i, j - 1)];
            }
            if j + 1 < g.ny {
                s -= f.pressure_coef_y[g.yface(i, j + 1)] * iy2 * x[g.cell(i, j + 1)];
            }
            y[c] = s;
        }
    }
}

/// Pass 5: u = u* − (K/εg) ∂p/∂n at every face that is not a wall or the inlet.
/// Returns the largest gas speed over faces (m/s).
pub fn correct(p: &Params, f: &mut Fields) -> f32 {
    let g = p.grid();
    let mut vmax = 0.0f32;
    for j in 0..g.ny {
        for i in 0..=g.nx {
            let k = g.xface(i, j);
            let mut u = f.gas_predicted_x[k];
            if i > 0 && i < g.nx {
                let eg = xface_gas_fraction(&g, f, i, j);
                let dpdx = (f.pressure[g.cell(i, j)] - f.pressure[g.cell(i - 1, j)]) / g.dx;
                u -= f.pressure_coef_x[k] / eg * dpdx;
            }
            f.gas_velocity_x[k] = u;
            vmax = vmax.max(u.abs());
        }
    }
    for j in 0..=g.ny {
        for i in 0..g.nx {
            let k = g.yface(i, j);
            let mut v = f.gas_predicted_y[k];
            if j > 0 {
                let eg = yface_gas_fraction(&g, f, i, j);
                let dpdy = if j == g.ny {
                    (0.0 - f.pressure[g.cell(i, j - 1)]) / (0.5 * g.dy)
                } else {
                    (f.pressure[g.cell(i, j)] - f.pressure[g.cell(i, j - 1)]) / g.dy
                };
                v -= f.pressure_coef_y[k] / eg * dpdy;
            }
            f.gas_velocity_y[k] = v;
            vmax = vmax.max(v.abs());
        }
    }
    vmax
}
