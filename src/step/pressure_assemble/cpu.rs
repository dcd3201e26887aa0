//! Pass 4a, `pressure_assemble` (CPU twin of `pressure_assemble.wgsl`): right-hand
//! side and diagonal of the pressure equation ∇·(εg² Δt_eff ∇p) = ∇·(εg u*) + ∂εg/∂t, and the
//! solve's starting pressure.

use crate::cpu::gas_fraction::{xface_gas_fraction, yface_gas_fraction};
use crate::params::Params;
use crate::state::Fields;

/// Δt/Δt_prev, the ratio the pressure is extrapolated by; zero where Δt_prev is unset (0). A
/// run's first step extrapolates from p = p_prev = 0, so it starts from 0 either way.
#[inline]
pub fn extrapolation_ratio(p: &Params) -> f32 {
    if p.dt_prev > 0.0 {
        p.dt / p.dt_prev
    } else {
        0.0
    }
}

/// The CG's starting pressure (Pa): the last two solutions extrapolated linearly to this step,
/// p + (Δt/Δt_prev)(p − p_prev). Consecutive pressures change smoothly, so this starts nearer
/// the answer than p itself: about one pressure iteration in four fewer on the bubbling bed
/// (docs/decisions/0012). The answer is the solve's, to its tolerance, from either start.
#[inline]
pub fn extrapolated_pressure(now: f32, previous: f32, ratio: f32) -> f32 {
    now + ratio * (now - previous)
}

/// Pass 4a: b = −(∇·(εg u*) + ∂εg/∂t) and the diagonal of A, where
/// (A p)_P = Σ_faces K_f (p_P − p_nb)/h² and the outlet face (p = 0 half a cell above the top
/// centres) contributes 2 K p_P / dy². The CG then starts from p extrapolated in time,
/// [`extrapolated_pressure`], and `pressure_previous` keeps this step's starting p.
pub fn pressure_assemble(p: &Params, f: &mut Fields) {
    let g = p.grid();
    let ratio = extrapolation_ratio(p);
    for j in 0..g.ny {
        for i in 0..g.nx {
            let c = g.cell(i, j);
            let now = f.pressure[c];
            f.pressure[c] = extrapolated_pressure(now, f.pressure_previous[c], ratio);
            f.pressure_previous[c] = now;
            let flux_x =
                |ii: usize| xface_gas_fraction(&g, f, ii, j) * f.gas_predicted_x[g.xface(ii, j)];
            let flux_y =
                |jj: usize| yface_gas_fraction(&g, f, i, jj) * f.gas_predicted_y[g.yface(i, jj)];
            let div = (flux_x(i + 1) - flux_x(i)) / g.dx + (flux_y(j + 1) - flux_y(j)) / g.dy;
            // ∂εg/∂t = −∂εp/∂t, lagged one step (the εp change the last advection produced).
            let d_eg_dt = -(f.solids_fraction[c] - f.solids_fraction_prev[c]) / p.dt_prev;
            f.pressure_rhs[c] = -(div + d_eg_dt);
            let kx = f.pressure_coef_x[g.xface(i, j)] + f.pressure_coef_x[g.xface(i + 1, j)];
            let top = if j == g.last_row() { 2.0 } else { 1.0 };
            let ky = f.pressure_coef_y[g.yface(i, j)] + top * f.pressure_coef_y[g.yface(i, j + 1)];
            f.pressure_diag[c] = kx / (g.dx * g.dx) + ky / (g.dy * g.dy);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_start_extrapolates_the_last_two_pressures_by_the_step_ratio() {
        // p = 100 Pa now, 96 Pa a step before; Δt 4e-4 after 2e-4: 100 + 2 · 4 = 108 Pa.
        assert_eq!(extrapolated_pressure(100.0, 96.0, 2.0), 108.0);
        assert_eq!(extrapolated_pressure(100.0, 100.0, 1.0), 100.0);
        let mut p = Params {
            dt: 4e-4,
            dt_prev: 2e-4,
            ..bytemuck::Zeroable::zeroed()
        };
        assert_eq!(extrapolation_ratio(&p), 2.0);
        p.dt_prev = 0.0;
        assert_eq!(
            extrapolation_ratio(&p),
            0.0,
            "no previous step: start from p"
        );
    }
}
