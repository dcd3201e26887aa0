//! Derived probe quantities computed from downloaded fields (SPEC §8).

use crate::grid::Grid;
use crate::state::Fields;

/// Gas pressure at the distributor minus the outlet pressure (Pa): the bottom-row pressure
/// extrapolated linearly half a cell down to the bottom face, averaged across the width.
pub fn pressure_drop(g: &Grid, f: &Fields) -> f64 {
    let mut s = 0.0f64;
    for i in 0..g.nx {
        let p0 = f.pressure[g.cell(i, 0)] as f64;
        let p1 = if g.ny > 1 {
            f.pressure[g.cell(i, 1)] as f64
        } else {
            p0
        };
        s += p0 + 0.5 * (p0 - p1);
    }
    s / g.nx as f64
}

/// Mean gas pressure of row j (Pa).
pub fn row_pressure(g: &Grid, f: &Fields, j: usize) -> f64 {
    (0..g.nx)
        .map(|i| f.pressure[g.cell(i, j)] as f64)
        .sum::<f64>()
        / g.nx as f64
}

/// Mean solids fraction of row j.
pub fn row_solids_fraction(g: &Grid, f: &Fields, j: usize) -> f64 {
    (0..g.nx)
        .map(|i| f.solids_fraction[g.cell(i, j)] as f64)
        .sum::<f64>()
        / g.nx as f64
}

/// Height below which `fraction` of the solids volume lies (m), interpolated within the row.
pub fn bed_height(g: &Grid, f: &Fields, fraction: f64) -> f64 {
    let rows: Vec<f64> = (0..g.ny).map(|j| row_solids_fraction(g, f, j)).collect();
    let total: f64 = rows.iter().sum();
    if total <= 0.0 {
        return 0.0;
    }
    let target = fraction * total;
    let mut acc = 0.0;
    for (j, &r) in rows.iter().enumerate() {
        if acc + r >= target {
            let t = if r > 0.0 { (target - acc) / r } else { 0.0 };
            return (j as f64 + t) * g.dy as f64;
        }
        acc += r;
    }
    g.height() as f64
}

/// Largest cell solids fraction.
pub fn max_solids_fraction(f: &Fields) -> f64 {
    f.solids_fraction.iter().fold(0.0f32, |m, &e| m.max(e)) as f64
}
