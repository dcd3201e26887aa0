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
//! centres and the mean εp over its cells.
//!
//! That mean cannot reach the threshold: every cell of a void is below it. What is inside a
//! bubble is measured over the bubble's *region*: its void cells and the emulsion cells it
//! encloses (clusters of solids falling through it, which no path of emulsion joins to the
//! emulsion outside), without its rim: the region's cells with a face neighbour outside the
//! region (a wall is not outside). [`Void::interior_solids_fraction`] is the mean εp over
//! those interior cells; it is bounded by εmax only, and is the Fig. 6 quantity.
//!
//! The freeboard above a bed is void too, and it is connected to the top row of cells; a bubble
//! that erupts at the surface merges with it. Such a void is no bubble: it is marked
//! [`Void::touches_top`] and, unless [`BubbleOptions::include_top`] is set, left out of the
//! bubble count and statistics of [`detect_bubbles`] (counting it would add one huge "bubble"
//! per snapshot whose size is the freeboard's, not the bed's), and out of the cells
//! [`detect_bubbles_with_cells`] marks for the bubble probability, so the maps and the
//! detection agree. So are voids smaller than [`BubbleOptions::min_cells`] cells or
//! [`BubbleOptions::min_diameter`] in equivalent diameter: single cells a few parcels short
//! of the threshold are the parcel noise of the εp field, not bubbles.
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
    /// Mean εp over the void's cells (below the threshold by construction).
    pub mean_solids_fraction: f64,
    /// Emulsion cells (εp at or above the threshold) the void encloses: no face-connected
    /// path of cells outside the void joins them to the rest of the grid.
    #[serde(default)]
    pub enclosed_cells: usize,
    /// Cells of the region (the void and what it encloses) whose face neighbours in the grid
    /// all belong to the region: the region without its rim.
    #[serde(default)]
    pub interior_cells: usize,
    /// Mean εp over the interior cells; NaN for a void too thin to have any.
    #[serde(default = "nan")]
    pub interior_solids_fraction: f64,
    /// Whether the void reaches the top row of cells (the freeboard and bubbles merged with it).
    pub touches_top: bool,
    /// Smallest and largest column index i of its cells.
    pub columns: [usize; 2],
    /// Smallest and largest row index j of its cells.
    pub rows: [usize; 2],
}

fn nan() -> f64 {
    f64::NAN
}

/// No void: the label of an emulsion cell in [`label_voids`].
const EMULSION_CELL: usize = usize::MAX;

/// Every connected void of `field` (cells with εp < `threshold`, joined through shared faces),
/// in the order of their lowest-index cell (bottom row first, then left to right). An error if
/// the field's length is not the grid's cell count.
pub fn find_voids<T: Copy + Into<f64>>(
    field: &[T],
    grid: &Grid,
    threshold: f64,
) -> Result<Vec<Void>> {
    Ok(label_voids(field, grid, threshold)?.0)
}

/// [`find_voids`] and, per cell, the index of its void in that list ([`EMULSION_CELL`] for
/// the emulsion).
fn label_voids<T: Copy + Into<f64>>(
    field: &[T],
    grid: &Grid,
    threshold: f64,
) -> Result<(Vec<Void>, Vec<usize>)> {
    check_cell_field("solids fraction field", field.len(), grid)?;
    let (nx, ny) = (grid.nx, grid.ny);
    let (dx, dy) = (grid.dx as f64, grid.dy as f64);
    let emulsion = emulsion_indicator(field, threshold);
    let mut label = vec![EMULSION_CELL; field.len()];
    let mut stack = Vec::new();
    let mut voids = Vec::new();
    for start in 0..field.len() {
        if emulsion[start] == 1 || label[start] != EMULSION_CELL {
            continue;
        }
        let id = voids.len();
        label[start] = id;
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
                if emulsion[n] == 0 && label[n] == EMULSION_CELL {
                    label[n] = id;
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
            enclosed_cells: 0,
            interior_cells: 0,
            interior_solids_fraction: f64::NAN,
            touches_top: rows[1] == ny - 1,
            columns,
            rows,
        });
    }
    for (id, v) in voids.iter_mut().enumerate() {
        measure_region(field, grid, &label, id, v);
    }
    Ok((voids, label))
}

/// The enclosed and interior cells of void `id` and the mean εp over the interior (see the
/// module notes). Works in the void's bounding box grown by a cell: what the box's border
/// reaches without crossing the void is outside; the rest of the box that is not the void is
/// enclosed by it.
fn measure_region<T: Copy + Into<f64>>(
    field: &[T],
    grid: &Grid,
    label: &[usize],
    id: usize,
    v: &mut Void,
) {
    let (nx, ny) = (grid.nx, grid.ny);
    let (i0, i1) = (
        v.columns[0].saturating_sub(1),
        (v.columns[1] + 1).min(nx - 1),
    );
    let (j0, j1) = (v.rows[0].saturating_sub(1), (v.rows[1] + 1).min(ny - 1));
    let (bw, bh) = (i1 - i0 + 1, j1 - j0 + 1);
    let at = |i: usize, j: usize| (i - i0) + (j - j0) * bw;
    let in_void = |i: usize, j: usize| label[i + j * nx] == id;
    // Outside: reached from the box's border through cells that are not this void.
    let mut outside = vec![false; bw * bh];
    let mut stack = Vec::new();
    for j in j0..=j1 {
        for i in i0..=i1 {
            let border = i == i0 || i == i1 || j == j0 || j == j1;
            if border && !in_void(i, j) {
                outside[at(i, j)] = true;
                stack.push((i, j));
            }
        }
    }
    while let Some((i, j)) = stack.pop() {
        let neighbours = [
            (i > i0).then(|| (i - 1, j)),
            (i < i1).then(|| (i + 1, j)),
            (j > j0).then(|| (i, j - 1)),
            (j < j1).then(|| (i, j + 1)),
        ];
        for (a, b) in neighbours.into_iter().flatten() {
            if !in_void(a, b) && !outside[at(a, b)] {
                outside[at(a, b)] = true;
                stack.push((a, b));
            }
        }
    }
    let in_region = |i: usize, j: usize| !outside[at(i, j)];
    let (mut enclosed, mut interior, mut sum) = (0usize, 0usize, 0.0f64);
    for j in j0..=j1 {
        for i in i0..=i1 {
            if !in_region(i, j) {
                continue;
            }
            if !in_void(i, j) {
                enclosed += 1;
            }
            // A neighbour beyond the grid is a wall, not emulsion: it makes no rim. One
            // inside the grid but outside the box is outside the region.
            let inside = |a: Option<usize>, b: Option<usize>| match (a, b) {
                (Some(a), Some(b)) if a < nx && b < ny => {
                    (i0..=i1).contains(&a) && (j0..=j1).contains(&b) && in_region(a, b)
                }
                _ => true,
            };
            let rim = !(inside(i.checked_sub(1), Some(j))
                && inside(Some(i + 1), Some(j))
                && inside(Some(i), j.checked_sub(1))
                && inside(Some(i), Some(j + 1)));
            if !rim {
                interior += 1;
                sum += field[i + j * nx].into();
            }
        }
    }
    v.enclosed_cells = enclosed;
    v.interior_cells = interior;
    v.interior_solids_fraction = if interior > 0 {
        sum / interior as f64
    } else {
        f64::NAN
    };
}

/// How [`detect_bubbles`] decides what a bubble is.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BubbleOptions {
    /// εp below which a cell is void; `None`: [`mean_of_extremes_threshold`] of the snapshot.
    pub threshold: Option<f64>,
    /// Count voids that reach the top row (the freeboard) as bubbles too.
    pub include_top: bool,
    /// Fewest cells of a bubble; smaller voids are left out (0 or 1: none is).
    pub min_cells: usize,
    /// Smallest equivalent diameter of a bubble (m); smaller voids are left out.
    pub min_diameter: f64,
}

impl BubbleOptions {
    /// Whether a void is large enough to be a bubble.
    pub fn large_enough(&self, v: &Void) -> bool {
        v.cells >= self.min_cells && v.equivalent_diameter >= self.min_diameter
    }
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
    /// Voids left out because they are smaller than the minimum size (and do not reach the top).
    #[serde(default)]
    pub small_voids: usize,
    /// Number of bubbles (`bubbles.len()`).
    pub count: usize,
    /// Equivalent diameters of the bubbles (m), in the order of `bubbles`.
    pub diameters: Vec<f64>,
    /// The bubble of largest area (the first of equal ones); `None` without bubbles.
    pub largest: Option<Void>,
}

/// Find the bubbles of one εp snapshot (see the module notes): voids below the threshold,
/// connected through faces, of at least the minimum size, without the ones that reach the top
/// row unless `options.include_top`. An error for a field that does not fit the grid or, when
/// the threshold is to be computed, one with a non-finite value.
pub fn detect_bubbles<T: Copy + Into<f64>>(
    field: &[T],
    grid: &Grid,
    options: &BubbleOptions,
) -> Result<BubbleSummary> {
    Ok(detect_bubbles_with_cells(field, grid, options)?.0)
}

/// [`detect_bubbles`] and, per cell, whether it is a void cell of one of the bubbles: the
/// bubble indicator 1 − C of the bubble probability (eq. 15), with the freeboard and the voids
/// below the minimum size left out as in the detection.
pub fn detect_bubbles_with_cells<T: Copy + Into<f64>>(
    field: &[T],
    grid: &Grid,
    options: &BubbleOptions,
) -> Result<(BubbleSummary, Vec<bool>)> {
    check_cell_field("solids fraction field", field.len(), grid)?;
    let threshold = match options.threshold {
        Some(t) => t,
        None => mean_of_extremes_threshold(field)?,
    };
    let (voids, label) = label_voids(field, grid, threshold)?;
    let counted: Vec<bool> = voids
        .iter()
        .map(|v| (options.include_top || !v.touches_top) && options.large_enough(v))
        .collect();
    let in_bubble = label
        .iter()
        .map(|&l| l != EMULSION_CELL && counted[l])
        .collect();
    let small_voids = voids
        .iter()
        .filter(|v| (options.include_top || !v.touches_top) && !options.large_enough(v))
        .count();
    let (bubbles, excluded): (Vec<Void>, Vec<Void>) = voids
        .into_iter()
        .filter(|v| v.touches_top && !options.include_top || options.large_enough(v))
        .partition(|v| options.include_top || !v.touches_top);
    let largest = bubbles
        .iter()
        .fold(None::<&Void>, |best, v| match best {
            Some(b) if b.cells >= v.cells => Some(b),
            _ => Some(v),
        })
        .cloned();
    let summary = BubbleSummary {
        threshold,
        count: bubbles.len(),
        diameters: bubbles.iter().map(|v| v.equivalent_diameter).collect(),
        largest,
        bubbles,
        excluded,
        small_voids,
    };
    Ok((summary, in_bubble))
}

/// Mean εp over the interior cells of all bubbles of a sample (the cells counted, not the
/// bubbles: a large bubble weighs by its size); NaN when no bubble has an interior. The
/// Fig. 6 measure: see the module notes for why it is not the mean over the void cells.
pub fn interior_solids_fraction(bubbles: &[Void]) -> f64 {
    let (sum, n) =
        bubbles
            .iter()
            .filter(|b| b.interior_cells > 0)
            .fold((0.0, 0usize), |(s, n), b| {
                (
                    s + b.interior_solids_fraction * b.interior_cells as f64,
                    n + b.interior_cells,
                )
            });
    if n > 0 {
        sum / n as f64
    } else {
        f64::NAN
    }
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
    fn voids_below_the_minimum_size_are_no_bubbles() {
        // 12 × 12 cells of 0.5 × 0.25 m: a 1-cell void, a 2 × 2 one and a 4 × 4 one.
        let (grid, mut eps) = bed(12, 12);
        eps[grid.cell(1, 1)] = 0.0;
        fill(&mut eps, &grid, 4..6, 1..3, 0.0);
        fill(&mut eps, &grid, 2..6, 6..10, 0.0);
        let options = |min_cells, min_diameter| BubbleOptions {
            threshold: Some(0.3),
            min_cells,
            min_diameter,
            ..Default::default()
        };
        let all = detect_bubbles(&eps, &grid, &options(0, 0.0)).unwrap();
        assert_eq!((all.count, all.small_voids), (3, 0));
        // Four cells at least: the single cell goes.
        let s = detect_bubbles(&eps, &grid, &options(4, 0.0)).unwrap();
        assert_eq!((s.count, s.small_voids), (2, 1));
        assert_eq!((s.bubbles[0].cells, s.bubbles[1].cells), (4, 16));
        // A diameter between the 2 × 2 void's and the 4 × 4 one's leaves the larger alone.
        let cell_area = 0.5 * 0.25;
        let d4 = (4.0 * 4.0 * cell_area / std::f64::consts::PI).sqrt();
        let d16 = (4.0 * 16.0 * cell_area / std::f64::consts::PI).sqrt();
        let s = detect_bubbles(&eps, &grid, &options(4, 0.5 * (d4 + d16))).unwrap();
        assert_eq!((s.count, s.small_voids), (1, 2));
        assert_eq!(s.largest.unwrap().cells, 16);
        // The diameter bound is inclusive: exactly d4 keeps the 2 × 2 void.
        let s = detect_bubbles(&eps, &grid, &options(1, d4 * (1.0 - 1e-12))).unwrap();
        assert_eq!((s.count, s.small_voids), (2, 1));
    }

    #[test]
    fn interior_solids_fraction_leaves_the_rim_out() {
        // A 5 × 5 void (threshold 0.3): rim cells at 0.25, the 3 × 3 interior at 0.05.
        let (grid, mut eps) = bed(9, 9);
        fill(&mut eps, &grid, 2..7, 2..7, 0.25);
        fill(&mut eps, &grid, 3..6, 3..6, 0.05);
        let v = &find_voids(&eps, &grid, 0.3).unwrap()[0];
        assert_eq!((v.cells, v.enclosed_cells, v.interior_cells), (25, 0, 9));
        assert!(close(v.interior_solids_fraction, 0.05));
        assert!(close(
            v.mean_solids_fraction,
            (16.0 * 0.25 + 9.0 * 0.05) / 25.0
        ));
        // A void two cells wide has no interior.
        let (grid, mut eps) = bed(6, 6);
        fill(&mut eps, &grid, 1..3, 1..5, 0.1);
        let v = &find_voids(&eps, &grid, 0.3).unwrap()[0];
        assert_eq!(v.interior_cells, 0);
        assert!(v.interior_solids_fraction.is_nan());
    }

    #[test]
    fn solids_a_bubble_encloses_count_inside_it() {
        // A 7 × 7 bubble whose void is a one-cell ring around a 5 × 5 cluster of solids at
        // 0.55 falling through it: the region is 7 × 7, its interior the cluster, so the
        // solids inside exceed the threshold, which a mean over void cells never could.
        let (grid, mut eps) = bed(11, 11);
        fill(&mut eps, &grid, 2..9, 2..9, 0.1);
        fill(&mut eps, &grid, 3..8, 3..8, 0.55);
        let s = detect_bubbles(
            &eps,
            &grid,
            &BubbleOptions {
                threshold: Some(0.3),
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(s.count, 1);
        let v = &s.bubbles[0];
        assert_eq!((v.cells, v.enclosed_cells, v.interior_cells), (24, 25, 25));
        assert!(close(v.interior_solids_fraction, 0.55));
        assert!(v.mean_solids_fraction < 0.3);
        assert!(close(interior_solids_fraction(&s.bubbles), 0.55));
        // Opened to the emulsion outside by one cell of the ring, the cluster is no longer
        // enclosed: the region is the ring alone, without an interior.
        eps[grid.cell(5, 2)] = EMULSION;
        let v = &find_voids(&eps, &grid, 0.3).unwrap()[0];
        assert_eq!((v.cells, v.enclosed_cells, v.interior_cells), (23, 0, 0));
    }

    #[test]
    fn a_wall_is_no_rim() {
        // A 3 × 4 void against the left wall: its cells at i = 0 are interior unless they
        // touch emulsion, so the interior is column 0–1 of rows 1–2.
        let (grid, mut eps) = bed(6, 6);
        fill(&mut eps, &grid, 0..3, 1..5, 0.1);
        eps[grid.cell(0, 2)] = 0.02;
        let v = &find_voids(&eps, &grid, 0.3).unwrap()[0];
        assert_eq!(v.interior_cells, 4);
        assert!(close(v.interior_solids_fraction, (3.0 * 0.1 + 0.02) / 4.0));
    }

    #[test]
    fn interior_mean_weighs_bubbles_by_their_interior_cells() {
        // Two 5 × 5 voids of interior 9 cells at 0.0 and a 7 × 7 one of 25 at 0.2; a thin void
        // (no interior) changes nothing.
        let (grid, mut eps) = bed(30, 10);
        fill(&mut eps, &grid, 1..6, 1..6, 0.1);
        fill(&mut eps, &grid, 2..5, 2..5, 0.0);
        fill(&mut eps, &grid, 8..15, 1..8, 0.2);
        fill(&mut eps, &grid, 20..22, 1..8, 0.1);
        let s = detect_bubbles(
            &eps,
            &grid,
            &BubbleOptions {
                threshold: Some(0.3),
                ..Default::default()
            },
        )
        .unwrap();
        assert_eq!(s.count, 3);
        assert!(close(
            interior_solids_fraction(&s.bubbles),
            25.0 * 0.2 / 34.0
        ));
        assert!(interior_solids_fraction(&[]).is_nan());
    }

    #[test]
    fn bubble_cells_leave_out_what_the_detection_leaves_out() {
        // The freeboard (top two rows) with a bubble erupting into it, a single-cell void and a
        // 3 × 3 bubble: only the last one's cells are bubble cells.
        let (grid, mut eps) = bed(8, 10);
        fill(&mut eps, &grid, 0..8, 8..10, 0.0);
        fill(&mut eps, &grid, 2..3, 5..8, 0.05);
        eps[grid.cell(6, 6)] = 0.1;
        fill(&mut eps, &grid, 4..7, 1..4, 0.1);
        let options = BubbleOptions {
            threshold: Some(0.3),
            min_cells: 4,
            ..Default::default()
        };
        let (s, cells) = detect_bubbles_with_cells(&eps, &grid, &options).unwrap();
        assert_eq!((s.count, s.small_voids, s.excluded.len()), (1, 1, 1));
        let marked: Vec<usize> = (0..cells.len()).filter(|&c| cells[c]).collect();
        let mut want = Vec::new();
        for j in 1..4 {
            for i in 4..7 {
                want.push(grid.cell(i, j));
            }
        }
        want.sort();
        assert_eq!(marked, want);
        assert_eq!(marked.len(), s.bubbles[0].cells);
        // With the freeboard counted its cells are marked too.
        let (_, cells) = detect_bubbles_with_cells(
            &eps,
            &grid,
            &BubbleOptions {
                include_top: true,
                ..options
            },
        )
        .unwrap();
        assert_eq!(cells.iter().filter(|&&c| c).count(), 9 + 16 + 3);
    }

    #[test]
    fn field_must_fit_the_grid() {
        let (grid, eps) = bed(3, 3);
        let e = find_voids(&eps[..8], &grid, 0.3).unwrap_err().to_string();
        assert!(e.contains("8 values for a 3 x 3 grid"), "{e}");
    }
}
