//! Pass 5, `correct` (CPU twin of `correct.wgsl`): face velocities from u* and the new
//! pressure, and the largest gas speed.

use crate::cpu::gas_fraction::{xface_gas_fraction, yface_gas_fraction};
use crate::grid::{pressure_gradient_x, pressure_gradient_y};
use crate::params::Params;
use crate::state::Fields;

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
                let dpdx = pressure_gradient_x(&g, &f.pressure, i, j);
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
                let dpdy = pressure_gradient_y(&g, &f.pressure, i, j);
                v -= f.pressure_coef_y[k] / eg * dpdy;
            }
            f.gas_velocity_y[k] = v;
            vmax = vmax.max(v.abs());
        }
    }
    vmax
}
