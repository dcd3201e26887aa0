//! Pass 3, `gas_predictor` (CPU twin of `gas_predictor.wgsl`): the gas momentum
//! predictor with implicit drag and the pressure-equation face coefficients.
//!
//! Pressure–velocity coupling is a projection on the staggered grid. The predictor leaves the
//! pressure gradient out, u* = [εgρg u/Δt − εgρg (u·∇)u + εg μg ∇²u + εgρg g + β v_d] Δt_eff with
//! Δt_eff = 1/(εgρg/Δt + β); the corrected velocity is u = u* − Δt_eff εg ∇p, and continuity
//! ∇·(εg u) = −∂εg/∂t gives the SPD system ∇·(εg² Δt_eff ∇p) = ∇·(εg u*) + ∂εg/∂t. Solving for
//! p itself (the correction p′ = p − pⁿ in SPEC §3.3, same matrix) warm-starts CG from pⁿ and makes
//! the tolerance relative to the full right-hand side.

use crate::cpu::gas_fraction::gas_fraction;
use crate::grid::Grid;
use crate::params::{Params, CONVECTION_VAN_LEER};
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

/// First-order upwind convective derivative a ∂q/∂x (q's unit × 1/s for a in m/s, h in m) of
/// `q` along a direction with advecting velocity `a`.
#[inline]
pub fn upwind(a: f32, q_minus: f32, q: f32, q_plus: f32, h: f32) -> f32 {
    if a > 0.0 {
        a * (q - q_minus) / h
    } else {
        a * (q_plus - q) / h
    }
}

/// The van Leer limiter ψ(r) = (r + |r|) / (1 + |r|) of the slope ratio r: 0 for r ≤ 0 (an
/// extremum: first order), ψ(1) = 1 (a linear profile is reconstructed exactly), → 2 as r → ∞.
/// The reconstruction uses it through [`van_leer_slope`], which never forms r.
#[inline]
pub fn van_leer_limiter(r: f32) -> f32 {
    (r + r.abs()) / (1.0 + r.abs())
}

/// The limited increment ψ(r) d_down with r = d_up / d_down, multiplied through by |d_down|
/// so that no ratio is formed (a flat neighbour pair, d_down = 0, would make r infinite):
/// (d_up |d_down| + |d_up| d_down) / (|d_up| + |d_down|), the harmonic mean of the two
/// differences where they have one sign, else 0.
#[inline]
pub fn van_leer_slope(d_up: f32, d_down: f32) -> f32 {
    let denominator = d_up.abs() + d_down.abs();
    if denominator > 0.0 {
        (d_up * d_down.abs() + d_up.abs() * d_down) / denominator
    } else {
        0.0
    }
}

/// Second-order TVD convective derivative a ∂q/∂x (MUSCL, van Leer limiter) at node q from
/// q_{−2} … q_{+2} at spacing h: (q_{+½} − q_{−½}) / h with each half-node value reconstructed
/// from its upwind node (by the sign of `a`) plus half its limited slope. Exact for a linear
/// profile, first order at extrema, and no new extremum for |a| Δt/h ≤ ½. A missing second
/// neighbour is passed as the first one (q_minus2 = q_minus), which zeroes that half-node's
/// slope: first-order upwind at that half-node only.
#[inline]
pub fn van_leer(
    a: f32,
    q_minus2: f32,
    q_minus: f32,
    q: f32,
    q_plus: f32,
    q_plus2: f32,
    h: f32,
) -> f32 {
    if a > 0.0 {
        let q_face_plus = q + 0.5 * van_leer_slope(q - q_minus, q_plus - q);
        let q_face_minus = q_minus + 0.5 * van_leer_slope(q_minus - q_minus2, q - q_minus);
        a * (q_face_plus - q_face_minus) / h
    } else {
        let q_face_plus = q_plus - 0.5 * van_leer_slope(q_plus2 - q_plus, q_plus - q);
        let q_face_minus = q - 0.5 * van_leer_slope(q_plus - q, q - q_minus);
        a * (q_face_plus - q_face_minus) / h
    }
}

/// The convective derivative a ∂q/∂x of the case's scheme (`Params::gas_convection`); upwind
/// reads only the nearest neighbours.
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn convective_derivative(
    scheme: u32,
    a: f32,
    q_minus2: f32,
    q_minus: f32,
    q: f32,
    q_plus: f32,
    q_plus2: f32,
    h: f32,
) -> f32 {
    if scheme == CONVECTION_VAN_LEER {
        van_leer(a, q_minus2, q_minus, q, q_plus, q_plus2, h)
    } else {
        upwind(a, q_minus, q, q_plus, h)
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

/// y-velocity at y-face (i, j) as lateral convection sees it: zero gradient beyond the side
/// walls. No gas comes through a wall, so gas moving away from it carries the wall column's own
/// v; the no-slip ghost −v there would be a momentum sink of u·2v/h that stalls the wall column
/// (docs/decisions/0011).
fn v_convected_at(g: &Grid, v: &[f32], i: i64, j: usize) -> f32 {
    v[g.yface(i.clamp(0, g.last_column() as i64) as usize, j)]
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
            // Second neighbours (van Leer): beyond a side wall there is none, so the first
            // stands in (first order at that half-node); in y, u_at's ghosts supply them: the
            // no-slip ghost below row 0 and zero gradient above the outlet, which repeat the
            // first neighbour where the second would lie two rows out (first order there too).
            let uww = if i >= 2 { u[g.xface(i - 2, j)] } else { uw };
            let uee = if i + 2 <= g.nx {
                u[g.xface(i + 2, j)]
            } else {
                ue
            };
            let (uss, unn) = (u_at(&g, u, i, j as i64 - 2), u_at(&g, u, i, j as i64 + 2));
            let scheme = p.gas_convection;
            let conv = convective_derivative(scheme, uc, uww, uw, uc, ue, uee, g.dx)
                + convective_derivative(scheme, vc, uss, us, uc, un, unn, g.dy);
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
            // Second neighbours in y (van Leer): below the inlet face none (the first stands
            // in); above the outlet zero gradient.
            let vss = if j >= 2 { v[g.yface(i, j - 2)] } else { vs };
            let vnn = if j + 2 <= g.ny {
                v[g.yface(i, j + 2)]
            } else {
                vn
            };
            let scheme = p.gas_convection;
            // Lateral convection reads v_convected_at: no gas crosses a side wall, so the
            // no-slip ghost (kept for the viscous term) must not be carried into the column.
            let vc_at = |di: i64| v_convected_at(&g, v, i as i64 + di, j);
            let conv = convective_derivative(
                scheme,
                uc,
                vc_at(-2),
                vc_at(-1),
                vc,
                vc_at(1),
                vc_at(2),
                g.dx,
            ) + convective_derivative(scheme, vc, vss, vs, vc, vn, vnn, g.dy);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::CONVECTION_UPWIND;

    #[test]
    fn van_leer_limiter_hand_values() {
        assert_eq!(van_leer_limiter(1.0), 1.0);
        assert_eq!(van_leer_limiter(0.0), 0.0);
        assert_eq!(van_leer_limiter(-0.5), 0.0);
        assert_eq!(van_leer_limiter(-1e6), 0.0);
        // (3 + 3) / (1 + 3)
        assert_eq!(van_leer_limiter(3.0), 1.5);
        // 2r / (1 + r) → 2 from below
        let big = van_leer_limiter(1e6);
        assert!(big < 2.0 && big > 2.0 - 1e-5, "ψ(1e6) = {big}");
        // Symmetric: ψ(r)/r = ψ(1/r), so the reconstruction looks the same from either side.
        assert!((van_leer_limiter(4.0) / 4.0 - van_leer_limiter(0.25)).abs() < 1e-7);
    }

    #[test]
    fn the_slope_is_the_limiter_times_the_downwind_difference() {
        // (1·3 + 1·3) / (1 + 3) = ψ(1/3)·3 = 1.5
        assert_eq!(van_leer_slope(1.0, 3.0), 1.5);
        assert_eq!(van_leer_slope(-1.0, -3.0), -1.5);
        // Opposite signs (an extremum) and flat pairs: no slope.
        assert_eq!(van_leer_slope(-1.0, 2.0), 0.0);
        assert_eq!(van_leer_slope(0.0, 2.0), 0.0);
        assert_eq!(van_leer_slope(2.0, 0.0), 0.0);
        assert_eq!(van_leer_slope(0.0, 0.0), 0.0);
        for (d_up, d_down) in [(0.3f32, 1.7f32), (2.5, 0.1), (-0.7, -0.2), (1.0, -4.0)] {
            let via_r = van_leer_limiter(d_up / d_down) * d_down;
            assert!(
                (van_leer_slope(d_up, d_down) - via_r).abs() <= 1e-6 * via_r.abs().max(1.0),
                "d_up {d_up}, d_down {d_down}: {} vs ψ(r) d_down {via_r}",
                van_leer_slope(d_up, d_down)
            );
        }
    }

    /// q = x² at x = 0…4, h = 1, node x = 2 (a > 0): q₊½ = 4 + ½·(2·3·5/8) = 5.875,
    /// q₋½ = 1 + ½·(2·1·3/4) = 1.75, so a ∂q/∂x = 4.125 (exact 4; upwind gives 3).
    #[test]
    fn van_leer_derivative_hand_value() {
        let d = van_leer(1.0, 0.0, 1.0, 4.0, 9.0, 16.0, 1.0);
        assert!((d - 4.125).abs() < 1e-6, "{d}");
        assert_eq!(upwind(1.0, 1.0, 4.0, 9.0, 1.0), 3.0);
        // a < 0 mirrors it: node x = 2 of x² read from the right is node x = −2 of the same
        // parabola read from the left, derivative −4.125 times a = −1.
        let d = van_leer(-1.0, 16.0, 9.0, 4.0, 1.0, 0.0, 1.0);
        assert!((d - 4.125).abs() < 1e-6, "{d}");
    }

    #[test]
    fn van_leer_is_exact_for_a_linear_field() {
        let h = 0.1f32;
        let q = |k: i32| 3.0 + 2.0 * (0.7 + k as f32 * h);
        for a in [1.5f32, -1.5] {
            let d = van_leer(a, q(-2), q(-1), q(0), q(1), q(2), h);
            // f32 differences of values near 4.4 over h = 0.1: a few ulp of 4.4 / 0.1.
            assert!((d - 2.0 * a).abs() < 1e-4, "a = {a}: {d} vs {}", 2.0 * a);
        }
    }

    /// Largest error of a ∂q/∂x for q = sin x at nodes in [x0, x1], for one spacing h and both
    /// signs of a.
    fn max_error(scheme: u32, h: f64, x0: f64, x1: f64) -> f64 {
        let n = ((x1 - x0) / h).round() as i32;
        let q = |x: f64| x.sin() as f32;
        let mut worst = 0.0f64;
        for a in [1.0f32, -1.0] {
            for k in 0..=n {
                let x = x0 + k as f64 * h;
                let s = |m: i32| q(x + m as f64 * h);
                let d = convective_derivative(scheme, a, s(-2), s(-1), s(0), s(1), s(2), h as f32);
                worst = worst.max((d as f64 - a as f64 * x.cos()).abs());
            }
        }
        worst
    }

    #[test]
    fn van_leer_converges_at_second_order_and_upwind_at_first() {
        // Nodes in [0.2, 0.9] rad: the stencil (±2h) stays ≥ 0.47 rad from the maximum at π/2,
        // where the slope ratio leaves 1 and the limiter is no longer smooth (with nodes up
        // to 1.2 the first ratio is 7: the h = 0.1 error is then set next to the extremum).
        let hs = [0.1, 0.05, 0.025];
        let vl: Vec<f64> = hs
            .iter()
            .map(|&h| max_error(CONVECTION_VAN_LEER, h, 0.2, 0.9))
            .collect();
        let up: Vec<f64> = hs
            .iter()
            .map(|&h| max_error(CONVECTION_UPWIND, h, 0.2, 0.9))
            .collect();
        println!("van Leer errors {vl:?}, upwind errors {up:?}");
        for k in 0..2 {
            let (r_vl, r_up) = (vl[k] / vl[k + 1], up[k] / up[k + 1]);
            // Asymptotic ratios 4 and 2; the bands leave room for the next order's share at
            // h = 0.1 and for f32 rounding (a few ulp of q over h ≲ 1e-6, against errors
            // ≥ 5e-5 here; at h = 0.0125 rounding would pull the ratio to 3.3).
            assert!((3.5..4.5).contains(&r_vl), "van Leer error ratio {r_vl}");
            assert!((1.8..2.2).contains(&r_up), "upwind error ratio {r_up}");
        }
        assert!(
            vl[2] < 0.2 * up[2],
            "van Leer {} vs upwind {}",
            vl[2],
            up[2]
        );
    }

    /// One explicit step q − Δt a ∂q/∂x of a profile on nodes 0…n−1 at Courant number ν = aΔt/h;
    /// the ends repeat the last node (the fallback of a missing neighbour), `derivative` the scheme.
    fn advect(q: &[f32], a: f32, nu: f32, derivative: impl Fn(f32, [f32; 5]) -> f32) -> Vec<f32> {
        let n = q.len() as i64;
        let at = |k: i64| q[k.clamp(0, n - 1) as usize];
        (0..n)
            .map(|k| {
                let s = [at(k - 2), at(k - 1), at(k), at(k + 1), at(k + 2)];
                // h = 1, Δt = ν / |a|
                q[k as usize] - nu / a.abs() * derivative(a, s)
            })
            .collect()
    }

    #[test]
    fn van_leer_creates_no_new_extremum_at_a_step() {
        // A step with a ramp on one side: the limiter must see both r = 0 and r → ∞.
        let mut q = vec![1.3f32; 8];
        q.extend([1.0, 0.7, 0.4, 0.2, 0.2, 0.2]);
        q.extend(vec![1.3f32; 6]);
        let (lo, hi) = (0.2f32, 1.3f32);
        let vl = |a: f32, s: [f32; 5]| van_leer(a, s[0], s[1], s[2], s[3], s[4], 1.0);
        // The same reconstruction without the limiter (ψ ≡ 1, Fromm's scheme): it overshoots,
        // which shows the bound below can fail.
        let fromm = |a: f32, s: [f32; 5]| {
            if a > 0.0 {
                a * ((s[2] + 0.5 * (s[3] - s[1]) * 0.5) - (s[1] + 0.5 * (s[2] - s[0]) * 0.5))
            } else {
                a * ((s[3] - 0.5 * (s[4] - s[2]) * 0.5) - (s[2] - 0.5 * (s[3] - s[1]) * 0.5))
            }
        };
        for a in [2.0f32, -2.0] {
            for nu in [0.25f32, 0.5] {
                let mut v = q.clone();
                for _ in 0..10 {
                    v = advect(&v, a, nu, vl);
                    let (min, max) = v
                        .iter()
                        .fold((f32::MAX, f32::MIN), |(m, x), &y| (m.min(y), x.max(y)));
                    // Round-off of a sum of a few terms of size 1.
                    assert!(
                        min >= lo - 1e-6 && max <= hi + 1e-6,
                        "a {a}, ν {nu}: range [{min}, {max}] outside [{lo}, {hi}]"
                    );
                }
            }
            let f = advect(&q, a, 0.5, fromm);
            let (min, max) = f
                .iter()
                .fold((f32::MAX, f32::MIN), |(m, x), &y| (m.min(y), x.max(y)));
            assert!(
                min < lo - 1e-3 || max > hi + 1e-3,
                "a {a}: the unlimited scheme stayed in [{min}, {max}]"
            );
        }
    }

    #[test]
    fn the_default_scheme_is_upwind() {
        for a in [1.3f32, -0.4, 0.0] {
            assert_eq!(
                convective_derivative(CONVECTION_UPWIND, a, 9.0, 1.0, 2.5, 4.0, -7.0, 0.01),
                upwind(a, 1.0, 2.5, 4.0, 0.01)
            );
        }
    }
}
