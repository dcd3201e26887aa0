//! `statistics_sample` and `statistics_pressure_drop` (CPU twins of `statistics.wgsl`):
//! one sample of the time averages of SPEC §6 (paper eq. 13–15). The per-cell sums are `Fields`
//! members; dividing by the sample count (`Statistics::samples`) gives the time-averaged solids
//! fraction (eq. 14), the bubble probability Σ(1 − C)/N (eq. 15), the emulsion-phase vertical
//! solids velocity Σ C v̄p,y / Σ C (eq. 13) and the mean gas pressure.

use crate::params::Params;
use crate::state::{Fields, Statistics};

/// The bubble indicator C of a cell: 1 in the emulsion (εp at or above `threshold`), 0 inside
/// a bubble.
#[inline]
pub fn emulsion_indicator(solids_fraction: f32, threshold: f32) -> f32 {
    if solids_fraction >= threshold {
        1.0
    } else {
        0.0
    }
}

/// Add the current fields to the per-cell sums with the bubble threshold `threshold`.
pub fn statistics_sample(p: &Params, f: &mut Fields, threshold: f32) {
    for c in 0..(p.nx * p.ny) as usize {
        let eps = f.solids_fraction[c];
        let emulsion = emulsion_indicator(eps, threshold);
        f.solids_fraction_sum[c] += eps;
        // Every void cell, the freeboard's too: see statistics.wgsl.
        f.bubble_count[c] += 1.0 - emulsion;
        f.emulsion_count[c] += emulsion;
        f.emulsion_solids_velocity_y_sum[c] += emulsion * f.solids_velocity[c][1];
        f.pressure_sum[c] += f.pressure[c];
    }
}

/// The pressure drop of the current fields (Pa, distributor minus outlet: the bottom row's
/// pressure extrapolated half a cell down, averaged across the width, summed in f32 in cell
/// order as the GPU does) folded into the running mean and variance (Welford), and the sample
/// counted.
pub fn statistics_pressure_drop(p: &Params, f: &Fields, s: &mut Statistics) {
    let g = p.grid();
    let mut sum = 0.0f32;
    for i in 0..g.nx {
        let p0 = f.pressure[g.cell(i, 0)];
        let p1 = if g.ny > 1 {
            f.pressure[g.cell(i, 1)]
        } else {
            p0
        };
        sum += p0 + 0.5 * (p0 - p1);
    }
    let dp = sum / g.nx as f32;
    s.samples += 1;
    let delta = dp - s.pressure_drop_mean;
    s.pressure_drop_mean += delta / s.samples as f32;
    s.pressure_drop_m2 += delta * (dp - s.pressure_drop_mean);
    s.threshold_sum += s.threshold;
}
