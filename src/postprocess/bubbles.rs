//! Bubbles in one snapshot of the cell solids fraction εp.
//!
//! The paper marks each cell with the bubble indicator C (the quantity averaged over snapshots
//! into the bubble probability, eq. 15): C = 1 in the emulsion, where εp is at or above a
//! threshold, and C = 0 in a void. Its recommended threshold is the arithmetic mean of the
//! largest and smallest solids fraction, [`mean_of_extremes_threshold`]; any other value can be
//! passed instead.
//!
//! A bubble is a connected set of void cells. Cells are connected through shared faces only
//! (4-connectivity): two voids that touch at a corner are two bubbles, since gas does not flow
//! from one to the other through a corner on the staggered grid. For each void
//! [`find_voids`] reports the cell count, the area per unit depth (count · dx · dy), the
//! equivalent diameter of the 2D circle of that area, sqrt(4A/π), the centroid of its cell
//! centres and the mean εp inside (the paper's Fig. 6 quantity).
//!
//! The freeboard above a bed is void too, and it is connected to the top row of cells; a bubble
//! that erupts at the surface merges with it. Such a void is no bubble: it is marked
//! [`Void::touches_top`] and, unless [`BubbleOptions::include_top`] is set, left out of the
//! bubble count and statistics of [`detect_bubbles`] (counting it would add one huge "bubble"
//! per snapshot whose size is the freeboard's, not the bed's).
//!
//! Fields are row-major, index `i + j·nx`, j = 0 at the bottom (the distributor); cell (i, j)
//! has its centre at ((i + ½) dx, (j + ½) dy).

use super::check_cell_field;
use crate::grid::Grid;
use crate::{Error, Result};

/// The paper's threshold: (max εp + min εp) / 2 over the field. An error for an empty field or
/// one with a non-finite value.
pub fn mean_of_extremes_threshold<T: Copy + Into<f64>>(field: &[T]) -> Result<f64> {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for (k, &v) in field.iter().enumerate() {
        let v: f64 = v.into();
        if !v.is_finite() {
            return Err(Error::Input(format!(
                "solids fraction field: cell {k} is {v}, not a finite number"
            )));
        }
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if field.is_empty() {
        return Err(Error::Input(
            "solids fraction field is empty: no threshold".to_string(),
        ));
    }
    Ok(0.5 * (hi + lo))
}

/// The bubble indicator C per cell: 1 in the emulsion (εp ≥ `threshold`), 0 in a void.
pub fn emulsion_indicator<T: Copy + Into<f64>>(field: &[T], threshold: f64) -> Vec<u8> {
    field
        .iter()
        .map(|&v| u8::from(v.into() >= threshold))
        .collect()
}

/// One connected void (C = 0) of a snapshot.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Void {
    /// Number of cells.
    pub cells: usize,
    /// Area per unit depth (m²): cells · dx · dy.
    pub area: f64,
    /// Diameter of the circle of the same area (m): sqrt(4 · area / π).
    pub equivalent_diameter: f64,
    /// Mean of the cell-centre coordinates (m): x, then y.
    pub centroid: [f64; 2],
    /// Mean εp over the void's cells.
    pub mean_solids_fraction: f64,
    /// Whether the void reaches the top row of cells (the freeboard and bubbles merged with it).
    pub touches_top: bool,
    /// Smallest and largest column index i of its cells.
    pub columns: [usize; 2],
    /// Smallest and largest row index j of its cells.
    pub rows: [usize; 2],
}

/// Every connected void of `field` (cells with εp < `threshold`, joined through shared faces),
/// in the order of their lowest-index cell (bottom row first, then left to right). An error if
/// the field's length is not the grid's cell count.
pub fn find_voids<T: Copy + Into<f64>>(
    field: &[T],
    grid: &Grid,
    threshold: f64,
) -> Result<Vec<Void>> {
    check_cell_field("solids fraction field", field.len(), grid)?;
    let (nx, ny) = (grid.nx, grid.ny);
    let (dx, dy) = (grid.dx as f64, grid.dy as f64);
    let emulsion = emulsion_indicator(field, threshold);
    let mut seen = vec![false; field.len()];
    let mut stack = Vec::new();
    let mut voids = Vec::new();
    for start in 0..field.len() {
        if emulsion[start] == 1 || seen[start] {
            continue;
        }
        seen[start] = true;
        stack.push(start);
        let mut cells = 0usize;
        let (mut sum_i, mut sum_j, mut sum_eps) = (0.0f64, 0.0f64, 0.0f64);
        let (mut columns, mut rows) = ([usize::MAX, 0], [usize::MAX, 0]);
        while let Some(k) = stack.pop() {
            let (i, j) = (k % nx, k / nx);
            cells += 1;
            sum_i += i as f64;
            sum_j += j as f64;
            sum_eps += field[k].into();
            columns = [columns[0].min(i), columns[1].max(i)];
            rows = [rows[0].min(j), rows[1].max(j)];
            let mut visit = |n: usize| {
                if emulsion[n] == 0 && !seen[n] {
                    seen[n] = true;
                    stack.push(n);
                }
            };
            if i > 0 {
                visit(k - 1);
            }
            if i + 1 < nx {
                visit(k + 1);
            }
            if j > 0 {
                visit(k - nx);
            }
            if j + 1 < ny {
                visit(k + nx);
            }
        }
        let n = cells as f64;
        let area = n * dx * dy;
        voids.push(Void {
            cells,
            area,
            equivalent_diameter: (4.0 * area / std::f64::consts::PI).sqrt(),
            centroid: [(sum_i / n + 0.5) * dx, (sum_j / n + 0.5) * dy],
            mean_solids_fraction: sum_eps / n,
            touches_top: rows[1] == ny - 1,
            columns,
            rows,
        });
    }
    Ok(voids)
}

/// How [`detect_bubbles`] decides what a bubble is.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BubbleOptions {
    /// εp below which a cell is void; `None`: [`mean_of_extremes_threshold`] of the snapshot.
    pub threshold: Option<f64>,
    /// Count voids that reach the top row (the freeboard) as bubbles too.
    pub include_top: bool,
}

/// The bubbles of one snapshot.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BubbleSummary {
    /// The εp threshold used.
    pub threshold: f64,
    /// The voids counted as bubbles, in [`find_voids`] order.
    pub bubbles: Vec<Void>,
    /// The voids left out because they reach the top row (empty with `include_top`).
    pub excluded: Vec<Void>,
    /// Number of bubbles (`bubbles.len()`).
    pub count: usize,
    /// Equivalent diameters of the bubbles (m), in the order of `bubbles`.
    pub diameters: Vec<f64>,
    /// The bubble of largest area (the first of equal ones); `None` without bubbles.
    pub largest: Option<Void>,
}

/// Find the bubbles of one εp snapshot (see the module notes): voids below the threshold,
/// connected through faces, without the ones that reach the top row unless
/// `options.include_top`. An error for a field that does not fit the grid or, when the
/// threshold is to be computed, one with a non-finite value.
pub fn detect_bubbles<T: Copy + Into<f64>>(
    field: &[T],
    grid: &Grid,
    options: &BubbleOptions,
) -> Result<BubbleSummary> {
    check_cell_field("solids fraction field", field.len(), grid)?;
    let threshold = match options.threshold {
        Some(t) => t,
        None => mean_of_extremes_threshold(field)?,
    };
    let (bubbles, excluded): (Vec<Void>, Vec<Void>) = find_voids(field, grid, threshold)?
        .into_iter()
        .partition(|v| options.include_top || !v.touches_top);
    let largest = bubbles
        .iter()
        .fold(None::<&Void>, |best, v| match best {
            Some(b) if b.cells >= v.cells => Some(b),
            _ => Some(v),
        })
        .cloned();
    Ok(BubbleSummary {
        threshold,
        count: bubbles.len(),
        diameters: bubbles.iter().map(|v| v.equivalent_diameter).collect(),
        largest,
        bubbles,
        excluded,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const EMULSION: f64 = 0.6;

    /// An nx × ny grid of 0.5 m × 0.25 m cells (exact in f32), all emulsion.
    fn bed(nx: usize, ny: usize) -> (Grid, Vec<f64>) {
        let grid = Grid {
            nx,
            ny,
            dx: 0.5,
            dy: 0.25,
            lz: 1.0,
        };
        (grid, vec![EMULSION; nx * ny])
    }

    /// Set the cells of columns i0..i1 and rows j0..j1 to `value`.
    fn fill(
        field: &mut [f64],
        grid: &Grid,
        i: std::ops::Range<usize>,
        j: std::ops::Range<usize>,
        value: f64,
    ) {
        for jj in j {
            for ii in i.clone() {
                field[grid.cell(ii, jj)] = value;
            }
        }
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs().max(1.0)
    }

    #[test]
    fn threshold_is_the_mean_of_the_extremes() {
        assert_eq!(
            mean_of_extremes_threshold(&[0.1f64, 0.6, 0.3]).unwrap(),
            0.35
        );
        assert_eq!(mean_of_extremes_threshold(&[0.5f32]).unwrap(), 0.5);
        assert!(mean_of_extremes_threshold::<f64>(&[]).is_err());
        let e = mean_of_extremes_threshold(&[0.1, f64::NAN])
            .unwrap_err()
            .to_string();
        assert!(e.contains("cell 1"), "{e}");
        assert_eq!(emulsion_indicator(&[0.1, 0.35, 0.6], 0.35), vec![0, 1, 1]);
    }

    #[test]
    fn two_square_voids() {
        // 10 × 8 cells; a 2 × 2 void at i 1..3, j 1..3 (εp 0.1) and a 3 × 3 one at i 5..8,
        // j 3..6 (εp 0.0 and one cell 0.09 to check the mean).
        let (grid, mut eps) = bed(10, 8);
        fill(&mut eps, &grid, 1..3, 1..3, 0.1);
        fill(&mut eps, &grid, 5..8, 3..6, 0.0);
        eps[grid.cell(6, 4)] = 0.09;
        let s = detect_bubbles(&eps, &grid, &BubbleOptions::default()).unwrap();
        assert_eq!(s.threshold, 0.3);
        assert_eq!(s.count, 2);
        assert!(s.excluded.is_empty());
        let (a, b) = (&s.bubbles[0], &s.bubbles[1]);
        let cell_area = 0.5 * 0.25;
        assert_eq!((a.cells, b.cells), (4, 9));
        assert!(close(a.area, 4.0 * cell_area) && close(b.area, 9.0 * cell_area));
        let d = |area: f64| (4.0 * area / std::f64::consts::PI).sqrt();
        assert!(close(a.equivalent_diameter, d(4.0 * cell_area)));
        assert!(close(b.equivalent_diameter, d(9.0 * cell_area)));
        assert_eq!(
            s.diameters,
            vec![a.equivalent_diameter, b.equivalent_diameter]
        );
        // Centroids: the centre of the squares, columns 1–2 → x = 2 · 0.5, rows 1–2 → y = 2 · 0.25;
        // columns 5–7 → x = 6.5 · 0.5, rows 3–5 → y = 4.5 · 0.25.
        assert!(close(a.centroid[0], 1.0) && close(a.centroid[1], 0.5));
        assert!(close(b.centroid[0], 3.25) && close(b.centroid[1], 1.125));
        assert!(close(a.mean_solids_fraction, 0.1));
        assert!(close(b.mean_solids_fraction, 0.01));
        assert_eq!((a.columns, a.rows), ([1, 2], [1, 2]));
        assert_eq!((b.columns, b.rows), ([5, 7], [3, 5]));
        assert!(!a.touches_top && !b.touches_top);
        assert_eq!(s.largest.as_ref(), Some(b));
        // f32 fields give the same voids.
        let eps32: Vec<f32> = eps.iter().map(|&v| v as f32).collect();
        let s32 = detect_bubbles(&eps32, &grid, &BubbleOptions::default()).unwrap();
        assert_eq!(s32.count, 2);
        assert_eq!((s32.bubbles[0].cells, s32.bubbles[1].cells), (4, 9));
    }

    #[test]
    fn diagonal_contact_is_two_voids() {
        let (grid, mut eps) = bed(4, 4);
        eps[grid.cell(1, 1)] = 0.0;
        eps[grid.cell(2, 2)] = 0.0;
        let voids = find_voids(&eps, &grid, 0.3).unwrap();
        assert_eq!(voids.len(), 2);
        assert_eq!(voids[0].cells, 1);
        assert_eq!(voids[1].cells, 1);
        // A face-sharing neighbour joins them: (2, 1) touches both.
        eps[grid.cell(2, 1)] = 0.0;
        let voids = find_voids(&eps, &grid, 0.3).unwrap();
        assert_eq!(voids.len(), 1);
        assert_eq!(voids[0].cells, 3);
    }

    #[test]
    fn void_touching_the_top_is_excluded() {
        // A freeboard (top two rows empty) with a bubble erupting into it (column 2, rows 3–5),
        // and a separate bubble lower down.
        let (grid, mut eps) = bed(6, 8);
        fill(&mut eps, &grid, 0..6, 6..8, 0.0);
        fill(&mut eps, &grid, 2..3, 3..6, 0.05);
        fill(&mut eps, &grid, 4..5, 1..2, 0.05);
        let s = detect_bubbles(&eps, &grid, &BubbleOptions::default()).unwrap();
        assert_eq!(s.count, 1);
        assert_eq!(s.bubbles[0].cells, 1);
        assert_eq!(s.excluded.len(), 1);
        assert!(s.excluded[0].touches_top);
        assert_eq!(s.excluded[0].cells, 12 + 3);
        // Counted when asked for.
        let all = detect_bubbles(
            &eps,
            &grid,
            &BubbleOptions {
                include_top: true,
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(all.count, 2);
        assert!(all.excluded.is_empty());
        assert_eq!(all.largest.unwrap().cells, 15);
    }

    #[test]
    fn all_emulsion_has_no_bubbles() {
        let (grid, eps) = bed(5, 5);
        let s = detect_bubbles(&eps, &grid, &BubbleOptions::default()).unwrap();
        assert_eq!(s.threshold, EMULSION);
        assert_eq!(s.count, 0);
        assert!(s.bubbles.is_empty() && s.excluded.is_empty() && s.diameters.is_empty());
        assert_eq!(s.largest, None);
        // An explicit threshold below every value: nothing is void either.
        let s = detect_bubbles(
            &eps,
            &grid,
            &BubbleOptions {
                threshold: Some(0.3),
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(s.count, 0);
    }

    #[test]
    fn field_must_fit_the_grid() {
        let (grid, eps) = bed(3, 3);
        let e = find_voids(&eps[..8], &grid, 0.3).unwrap_err().to_string();
        assert!(e.contains("8 values for a 3 x 3 grid"), "{e}");
    }
}
