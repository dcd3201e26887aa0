//! The error measures of `fluidbed bench accuracy`, pure functions on time-averaged fields,
//! profiles and scalars: a run against the reference run of the same case.
//!
//! Runs on different grids are compared on the coarser of the two: both fields are restricted
//! (area-weighted, conservative) onto it, so a finer run is not charged for resolving what the
//! coarser cannot hold.

/// A cell field on a uniform `nx × ny` grid covering the whole domain; cell `(i, j)` at
/// `i + j·nx`, `j = 0` the bottom row.
#[derive(Clone, Debug, PartialEq)]
pub struct CellField {
    pub nx: usize,
    pub ny: usize,
    pub values: Vec<f64>,
}

impl CellField {
    pub fn new(nx: usize, ny: usize, values: Vec<f64>) -> CellField {
        assert_eq!(values.len(), nx * ny, "a cell field has nx·ny values");
        CellField { nx, ny, values }
    }
    pub fn at(&self, i: usize, j: usize) -> f64 {
        self.values[i + j * self.nx]
    }
}

/// Overlap weights of `fine` equal cells on `[0, 1]` onto `coarse` equal cells: `w[I]` lists
/// `(i, fraction of coarse cell I covered by fine cell i)`; each coarse cell's fractions sum to 1.
fn overlap_weights(fine: usize, coarse: usize) -> Vec<Vec<(usize, f64)>> {
    (0..coarse)
        .map(|big| {
            let (lo, hi) = (big as f64 / coarse as f64, (big + 1) as f64 / coarse as f64);
            let first = ((lo * fine as f64).floor() as usize).min(fine - 1);
            (first..fine)
                .map(|i| {
                    let (a, b) = (i as f64 / fine as f64, (i + 1) as f64 / fine as f64);
                    (i, (b.min(hi) - a.max(lo)).max(0.0) * coarse as f64)
                })
                .take_while(|&(i, _)| (i as f64) / (fine as f64) < hi)
                .filter(|&(_, w)| w > 0.0)
                .collect()
        })
        .collect()
}

/// `field` remapped onto an `nx × ny` grid of the same domain by area-weighted averaging (the
/// integral over every new cell is kept, so the total of a conserved quantity is unchanged). Onto
/// the same shape it is the identity.
pub fn restrict(field: &CellField, nx: usize, ny: usize) -> CellField {
    if (nx, ny) == (field.nx, field.ny) {
        return field.clone();
    }
    let (wx, wy) = (overlap_weights(field.nx, nx), overlap_weights(field.ny, ny));
    let mut values = vec![0.0; nx * ny];
    for (big_j, row) in wy.iter().enumerate() {
        for (big_i, col) in wx.iter().enumerate() {
            values[big_i + big_j * nx] = row
                .iter()
                .flat_map(|&(j, fy)| col.iter().map(move |&(i, fx)| fx * fy * field.at(i, j)))
                .sum();
        }
    }
    CellField::new(nx, ny, values)
}

/// Root-mean-square difference of two equally long series.
pub fn rmsd(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "rmsd of series of different lengths");
    let sum: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
    (sum / a.len() as f64).sqrt()
}

/// Both fields restricted onto the coarser grid of the two (per direction).
pub fn on_coarser(a: &CellField, b: &CellField) -> (CellField, CellField) {
    let (nx, ny) = (a.nx.min(b.nx), a.ny.min(b.ny));
    (restrict(a, nx, ny), restrict(b, nx, ny))
}

/// RMSD of two cell fields after restriction onto the coarser grid.
pub fn field_rmsd(run: &CellField, reference: &CellField) -> f64 {
    let (a, b) = on_coarser(run, reference);
    rmsd(&a.values, &b.values)
}

/// The lateral profile of a cell field at height fraction `y` (0 the distributor, 1 the top):
/// linear between the rows' centres, the nearest row beyond the first and last centre.
pub fn lateral_profile(field: &CellField, y: f64) -> Vec<f64> {
    let s = (y * field.ny as f64 - 0.5).clamp(0.0, (field.ny - 1) as f64);
    let j0 = (s.floor() as usize).min(field.ny - 1);
    let j1 = (j0 + 1).min(field.ny - 1);
    let t = s - j0 as f64;
    (0..field.nx)
        .map(|i| (1.0 - t) * field.at(i, j0) + t * field.at(i, j1))
        .collect()
}

/// RMSD of the lateral profiles at height fraction `y`, both fields first restricted onto the
/// coarser grid.
pub fn profile_rmsd(run: &CellField, reference: &CellField, y: f64) -> f64 {
    let (a, b) = on_coarser(run, reference);
    rmsd(&lateral_profile(&a, y), &lateral_profile(&b, y))
}

/// The mean of the cells of `reference` at or above `threshold`: the scale of the solids-fraction
/// RMSD (the bed's mean solids fraction, the freeboard left out).
pub fn mean_where_above(reference: &CellField, threshold: f64) -> f64 {
    let dense: Vec<f64> = reference
        .values
        .iter()
        .copied()
        .filter(|&v| v >= threshold)
        .collect();
    if dense.is_empty() {
        f64::NAN
    } else {
        dense.iter().sum::<f64>() / dense.len() as f64
    }
}

/// |value − reference| / |reference| (NaN when the reference is zero or either is not finite).
pub fn relative_error(value: f64, reference: f64) -> f64 {
    if reference == 0.0 || !value.is_finite() || !reference.is_finite() {
        f64::NAN
    } else {
        (value - reference).abs() / reference.abs()
    }
}

/// The mean relative error of a run's series against the reference's at the reference's
/// points (`(time, value)` pairs, the run's value taken at the same time within `slack`); a
/// reference point with a zero value or no run value at its time counts as a full (100 %)
/// error only when the run is missing it. `None` when the reference has no usable point.
pub fn series_relative_error(
    run: &[(f64, f64)],
    reference: &[(f64, f64)],
    slack: f64,
) -> Option<f64> {
    let errors: Vec<f64> = reference
        .iter()
        .filter(|&&(_, r)| r > 0.0)
        .map(|&(t, r)| {
            run.iter()
                .find(|&&(s, _)| (s - t).abs() <= slack)
                .map_or(1.0, |&(_, v)| relative_error(v, r))
        })
        .collect();
    (!errors.is_empty()).then(|| errors.iter().sum::<f64>() / errors.len() as f64)
}

/// Indices of the Pareto front of `(cost, error)` points: no other point is as cheap and more
/// accurate, or cheaper and as accurate. Points with a non-finite coordinate are left out. In
/// order of increasing cost.
pub fn pareto_front(points: &[(f64, f64)]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..points.len())
        .filter(|&k| points[k].0.is_finite() && points[k].1.is_finite())
        .collect();
    order.sort_by(|&a, &b| {
        points[a]
            .0
            .total_cmp(&points[b].0)
            .then(points[a].1.total_cmp(&points[b].1))
    });
    let mut front = Vec::new();
    let mut best = f64::INFINITY;
    for k in order {
        if points[k].1 < best {
            best = points[k].1;
            front.push(k);
        }
    }
    front
}

/// The cheapest point with an error at or below `target` (finite coordinates only).
pub fn cheapest_within(points: &[(f64, f64)], target: f64) -> Option<usize> {
    (0..points.len())
        .filter(|&k| points[k].0.is_finite() && points[k].1.is_finite() && points[k].1 <= target)
        .min_by(|&a, &b| points[a].0.total_cmp(&points[b].0))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        // Sums of a few products of exact binary fractions: rounding only.
        (a - b).abs() < 1e-12
    }

    #[test]
    fn restriction_by_two_is_the_block_mean() {
        let f = CellField::new(4, 2, vec![1.0, 3.0, 5.0, 7.0, 2.0, 4.0, 6.0, 8.0]);
        let r = restrict(&f, 2, 1);
        // (1 + 3 + 2 + 4) / 4 and (5 + 7 + 6 + 8) / 4.
        assert!(close(r.values[0], 2.5) && close(r.values[1], 6.5), "{r:?}");
    }

    #[test]
    fn restriction_by_three_halves_uses_overlaps() {
        // Three cells onto two: the first coarse cell is fine cell 0 and half of cell 1.
        let f = CellField::new(3, 1, vec![3.0, 6.0, 9.0]);
        let r = restrict(&f, 2, 1);
        assert!(close(r.values[0], (2.0 * 3.0 + 6.0) / 3.0), "{r:?}");
        assert!(close(r.values[1], (6.0 + 2.0 * 9.0) / 3.0), "{r:?}");
    }

    #[test]
    fn restriction_keeps_the_integral_and_constants() {
        let (nx, ny) = (7, 11);
        let values: Vec<f64> = (0..nx * ny).map(|k| ((k * 37) % 13) as f64).collect();
        let f = CellField::new(nx, ny, values);
        let r = restrict(&f, 3, 4);
        let fine = f.values.iter().sum::<f64>() / (nx * ny) as f64;
        let coarse = r.values.iter().sum::<f64>() / 12.0;
        assert!((fine - coarse).abs() < 1e-12, "{fine} vs {coarse}");
        let c = restrict(&CellField::new(5, 5, vec![0.4; 25]), 2, 3);
        assert!(c.values.iter().all(|&v| (v - 0.4).abs() < 1e-15));
        assert_eq!(restrict(&f, nx, ny), f);
    }

    #[test]
    fn rmsd_of_a_known_offset_and_of_unresolved_noise() {
        let base: Vec<f64> = (0..16).map(|k| 0.3 + 0.01 * k as f64).collect();
        let a = CellField::new(4, 4, base.clone());
        let b = CellField::new(4, 4, base.iter().map(|v| v + 0.05).collect());
        assert!(close(field_rmsd(&b, &a), 0.05));
        // A checkerboard of ±0.1 on the fine grid is nothing the 2 × 2 grid resolves.
        let checker: Vec<f64> = (0..16)
            .map(|k| base[k] + if (k % 4 + k / 4) % 2 == 0 { 0.1 } else { -0.1 })
            .collect();
        let fine = CellField::new(4, 4, checker);
        let coarse = restrict(&a, 2, 2);
        assert!(field_rmsd(&fine, &coarse).abs() < 1e-12);
        // On the same grid it is the full 0.1.
        assert!(close(field_rmsd(&fine, &a), 0.1));
    }

    #[test]
    fn lateral_profile_interpolates_between_row_centres() {
        // Value = row index: at height fraction y the profile is y·ny − 0.5.
        let f = CellField::new(2, 4, (0..8).map(|k| (k / 2) as f64).collect());
        assert!(lateral_profile(&f, 0.5).iter().all(|&v| close(v, 1.5)));
        assert!(lateral_profile(&f, 0.3).iter().all(|&v| close(v, 0.7)));
        assert!(lateral_profile(&f, 0.0).iter().all(|&v| close(v, 0.0)));
        assert!(lateral_profile(&f, 1.0).iter().all(|&v| close(v, 3.0)));
        let g = CellField::new(2, 4, (0..8).map(|k| (k / 2) as f64 + 0.2).collect());
        assert!(close(profile_rmsd(&g, &f, 0.4), 0.2));
    }

    #[test]
    fn relative_and_series_errors() {
        assert!(close(relative_error(110.0, 100.0), 0.1));
        assert!(relative_error(1.0, 0.0).is_nan());
        let reference = [(0.1, 0.02), (0.2, 0.04), (0.3, 0.0)];
        let run = [(0.1001, 0.03), (0.2, 0.03)];
        // (0.5 + 0.25) / 2: the zero reference point is left out.
        assert!(close(
            series_relative_error(&run, &reference, 1e-3).unwrap(),
            0.375
        ));
        // A bubble the run does not have at 0.2 s is a full error.
        let partial = [(0.1, 0.02)];
        assert!(close(
            series_relative_error(&partial, &reference, 1e-3).unwrap(),
            0.5
        ));
        assert!(series_relative_error(&run, &[(0.1, 0.0)], 1e-3).is_none());
    }

    #[test]
    fn pareto_front_and_cheapest_within_target() {
        let pts = [
            (10.0, 0.05),
            (5.0, 0.20),
            (20.0, 0.01),
            (12.0, 0.08), // dominated by (10, 0.05)
            (5.0, 0.10),  // dominates (5, 0.20)
            (f64::NAN, 0.0),
        ];
        assert_eq!(pareto_front(&pts), vec![4, 0, 2]);
        assert_eq!(cheapest_within(&pts, 0.06), Some(0));
        assert_eq!(cheapest_within(&pts, 0.10), Some(4));
        assert_eq!(cheapest_within(&pts, 0.001), None);
        assert!(
            (mean_where_above(&CellField::new(3, 1, vec![0.0, 0.4, 0.6]), 0.1) - 0.5).abs() < 1e-15
        );
    }
}
