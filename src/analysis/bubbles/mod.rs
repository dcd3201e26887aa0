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
    /// Mean εp over the interior cells; NaN for a void too thin to have any. JSON writes NaN
    /// as null, so null reads back as NaN: a checkpoint holding such a void must restart.
    #[serde(default = "nan", deserialize_with = "nan_if_null")]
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

/// A number, or NaN where JSON holds null (serde_json writes a NaN so).
fn nan_if_null<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    use serde::Deserialize;
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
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
mod tests;
