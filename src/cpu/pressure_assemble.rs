//! Pass 4a, `pressure_assemble` (CPU twin of `shaders/pressure_assemble.wgsl`): right-hand
//! side and diagonal of the pressure equation ∇·(εg² Δt_eff ∇p) = ∇·(εg u*) + ∂εg/∂t.

use super::gas_fraction::{xface_gas_fraction, yface_gas_fraction};
use crate::params::Params;
use crate::state::Fields;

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
            let top = if j == g.last_row() { 2.0 } else { 1.0 };
            let ky = f.pressure_coef_y[g.yface(i, j)] + top * f.pressure_coef_y[g.yface(i, j + 1)];
            f.pressure_diag[c] = kx / (g.dx * g.dx) + ky / (g.dy * g.dy);
        }
    }
}
