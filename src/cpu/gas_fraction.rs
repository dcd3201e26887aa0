//! The gas volume fraction εg at cells and faces, shared by the gas passes (WGSL twins
//! `gas_fraction` and `face_gas_fraction` in shaders/common.wgsl).

use crate::grid::Grid;
use crate::state::Fields;

/// Gas volume fraction at a cell, floored so a momentarily overpacked cell keeps a finite
/// pressure coefficient.
#[inline]
pub fn gas_fraction(eps_p: f32) -> f32 {
    (1.0 - eps_p).max(0.05)
}

/// Gas fraction used for the flux through x-face k (walls carry no flux).
pub fn xface_gas_fraction(g: &Grid, f: &Fields, i: usize, j: usize) -> f32 {
    if g.xface_on_side_wall(i) {
        0.0
    } else {
        0.5 * (gas_fraction(f.solids_fraction[g.cell(i - 1, j)])
            + gas_fraction(f.solids_fraction[g.cell(i, j)]))
    }
}

/// Gas fraction used for the flux through y-face (i, j).
pub fn yface_gas_fraction(g: &Grid, f: &Fields, i: usize, j: usize) -> f32 {
    if j == 0 {
        gas_fraction(f.solids_fraction[g.cell(i, 0)])
    } else if g.yface_is_outlet(j) {
        gas_fraction(f.solids_fraction[g.cell(i, g.last_row())])
    } else {
        0.5 * (gas_fraction(f.solids_fraction[g.cell(i, j - 1)])
            + gas_fraction(f.solids_fraction[g.cell(i, j)]))
    }
}
