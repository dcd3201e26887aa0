//! Pass 1, `scatter` (CPU twin of `scatter.wgsl`): parcels → fixed-point cell sums, then
//! `scatter_decode` turns the sums into εp, v̄p, β and the drag-weighted parcel velocity.

use crate::grid::{cic_weights, round_ties_even, CENTRE_OFFSET};
use crate::params::Params;
use crate::state::*;

/// Round-to-nearest-even, as WGSL's `round`, so both backends produce the same counts.
#[inline]
pub fn to_count(x: f32) -> i32 {
    round_ties_even(x) as i32
}

/// The four cells a parcel at `pos` deposits into and their integer CIC weight products, in the
/// order scatter.wgsl's run sums them: (a, a), (b, a), (a, b), (b, b) in (x, y).
#[inline]
fn cic_targets([x, y]: [f32; 2], p: &Params, nx: usize, ny: usize) -> [(usize, i32); 4] {
    let (i0, i1, wx0, wx1) = cic_weights(x, p.inv_dx_fixed, CENTRE_OFFSET, nx);
    let (j0, j1, wy0, wy1) = cic_weights(y, p.inv_dy_fixed, CENTRE_OFFSET, ny);
    [
        (i0 + j0 * nx, wx0 * wy0),
        (i1 + j0 * nx, wx1 * wy0),
        (i0 + j1 * nx, wx0 * wy1),
        (i1 + j1 * nx, wx1 * wy1),
    ]
}

/// Accumulate every live parcel into the fixed-point planes (cleared first).
/// Integer addition is associative, so the sums do not depend on parcel order.
pub fn scatter(p: &Params, parcels: &Parcels, acc: &mut [i32]) {
    acc.fill(0);
    let n = (p.nx * p.ny) as usize;
    let (nx, ny) = (p.nx as usize, p.ny as usize);
    for k in 0..parcels.len() {
        if parcels.alive[k] == 0 {
            continue;
        }
        let [vx, vy] = parcels.vel[k];
        let drag = parcels.drag[k];
        for (c, w) in cic_targets(parcels.pos[k], p, nx, ny) {
            let wf = w as f32;
            acc[ACC_SOLIDS * n + c] += to_count(p.solids_unit * wf);
            acc[ACC_MOMENTUM_X * n + c] += to_count(p.momentum_unit * wf * vx);
            acc[ACC_MOMENTUM_Y * n + c] += to_count(p.momentum_unit * wf * vy);
            acc[ACC_DRAG * n + c] += to_count(p.drag_unit * wf * drag);
            acc[ACC_DRAG_MOMENTUM_X * n + c] += to_count(p.drag_momentum_unit * wf * drag * vx);
            acc[ACC_DRAG_MOMENTUM_Y * n + c] += to_count(p.drag_momentum_unit * wf * drag * vy);
        }
    }
}

/// The solids plane of [`scatter`] alone (`acc`: one count per cell, cleared first), the same
/// integers: what the projection needs of a trial move, at a sixth of the rounding.
pub fn scatter_solids(p: &Params, pos: &[[f32; 2]], alive: &[u32], acc: &mut [i32]) {
    acc.fill(0);
    let (nx, ny) = (p.nx as usize, p.ny as usize);
    for (&at, _) in pos.iter().zip(alive).filter(|(_, &a)| a != 0) {
        for (c, w) in cic_targets(at, p, nx, ny) {
            acc[c] += to_count(p.solids_unit * w as f32);
        }
    }
}

/// Decode the sums into cell fields; keeps last step's εp for ∂εg/∂t. Returns the largest εp
/// and the largest gas fraction 1 − εp.
pub fn scatter_decode(p: &Params, f: &mut Fields) -> (f32, f32) {
    let n = (p.nx * p.ny) as usize;
    let mut max_eps = 0.0f32;
    let mut max_gas = 0.0f32;
    for c in 0..n {
        let acc = |plane: usize| f.accumulators[plane * n + c] as f32;
        let eps = acc(ACC_SOLIDS) * p.solids_decode;
        f.solids_fraction_prev[c] = f.solids_fraction[c];
        f.solids_fraction[c] = eps;
        max_eps = max_eps.max(eps);
        max_gas = max_gas.max(1.0 - eps);
        f.solids_velocity[c] = if eps > 1e-9 {
            let m = p.momentum_decode / eps;
            [acc(ACC_MOMENTUM_X) * m, acc(ACC_MOMENTUM_Y) * m]
        } else {
            [0.0, 0.0]
        };
        let beta = acc(ACC_DRAG) * p.drag_decode;
        f.drag_coefficient[c] = beta;
        f.drag_velocity[c] = if beta > 0.0 {
            let m = p.drag_momentum_decode / beta;
            [acc(ACC_DRAG_MOMENTUM_X) * m, acc(ACC_DRAG_MOMENTUM_Y) * m]
        } else {
            f.solids_velocity[c]
        };
    }
    (max_eps, max_gas)
}
