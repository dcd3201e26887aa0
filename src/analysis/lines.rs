//! Probes a user places in the domain: a point, or a straight line sampled at equally spaced
//! points, reading a cell-centred field (εp, a time-averaged solids velocity of eq. 13, a
//! bubble probability of eq. 15, ...). The paper's lateral profiles are such lines, e.g. the
//! bubble probability across the bed at y = 0.25 m (Fig. 4), compared with measurements through
//! eq. 16–17 in [`super::compare`].
//!
//! Values live at the cell centres ((i + ½) dx, (j + ½) dy). Between centres the field is
//! interpolated bilinearly, so a field linear in x and y is reproduced exactly. In the half cell
//! between the outermost centres and a wall there is no centre beyond to interpolate towards:
//! the position is clamped to the nearest centre (constant extrapolation along that axis), which
//! never invents a value outside the range of the cells next to the wall.
//!
//! Fields are row-major, index `i + j·nx`, j = 0 at the bottom; positions in m with the origin
//! at the bottom-left corner of the domain.

use super::check_cell_field;
use crate::grid::Grid;
use crate::{Error, Result};

/// A probe: where a field is read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Probe {
    /// One position (x, y) in m.
    Point { x: f64, y: f64 },
    /// `points` equally spaced positions from `start` to `end` (both included), (x, y) in m.
    Line {
        start: [f64; 2],
        end: [f64; 2],
        points: usize,
    },
}

/// One probe reading.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Distance from the probe's start along the line (m); 0 for a point.
    pub s: f64,
    /// Position (m).
    pub x: f64,
    /// Position (m).
    pub y: f64,
    /// The interpolated field value.
    pub value: f64,
}

impl Probe {
    /// The probe's positions as (s, x, y): one for a point; for a line the start, `points − 2`
    /// interior points and the end, the end points exactly as given. An error for a non-finite
    /// coordinate, a line of fewer than 2 points or of zero length.
    pub fn positions(&self) -> Result<Vec<[f64; 3]>> {
        match *self {
            Probe::Point { x, y } => {
                check_finite("point probe", &[x, y])?;
                Ok(vec![[0.0, x, y]])
            }
            Probe::Line { start, end, points } => {
                check_finite("line probe", &[start[0], start[1], end[0], end[1]])?;
                if points < 2 {
                    return Err(Error::Input(format!(
                        "line probe from ({}, {}) to ({}, {}): {points} point(s), at least 2 are needed",
                        start[0], start[1], end[0], end[1]
                    )));
                }
                let length = (end[0] - start[0]).hypot(end[1] - start[1]);
                if length == 0.0 {
                    return Err(Error::Input(format!(
                        "line probe from ({}, {}) to itself: zero length",
                        start[0], start[1]
                    )));
                }
                let last = (points - 1) as f64;
                Ok((0..points)
                    .map(|k| {
                        let t = k as f64 / last;
                        // (1 − t)·a + t·b gives a at t = 0 and b at t = 1 exactly.
                        let at = |a: f64, b: f64| (1.0 - t) * a + t * b;
                        [t * length, at(start[0], end[0]), at(start[1], end[1])]
                    })
                    .collect())
            }
        }
    }

    /// Read `field` (one value per cell of `grid`) at the probe's positions by
    /// [`sample_cell_field`]. An error for a bad probe (see [`Probe::positions`]), a position
    /// outside the domain or a field that does not fit the grid.
    pub fn sample<T: Copy + Into<f64>>(&self, field: &[T], grid: &Grid) -> Result<Vec<Sample>> {
        self.positions()?
            .into_iter()
            .map(|[s, x, y]| {
                Ok(Sample {
                    s,
                    x,
                    y,
                    value: sample_cell_field(field, grid, x, y)?,
                })
            })
            .collect()
    }
}

fn check_finite(what: &str, coordinates: &[f64]) -> Result<()> {
    match coordinates.iter().find(|c| !c.is_finite()) {
        Some(c) => Err(Error::Input(format!(
            "{what}: coordinate {c} is not a finite number"
        ))),
        None => Ok(()),
    }
}

/// The cell-centred `field` at (x, y) (m): bilinear between the four surrounding cell centres,
/// the position clamped to the outermost centres in the half cell next to a wall. An error for
/// a field that does not fit the grid or a position outside the domain (beyond a rounding
/// tolerance of 10⁻⁶ of the domain's size, so a wall given as `width` still counts as inside).
pub fn sample_cell_field<T: Copy + Into<f64>>(
    field: &[T],
    grid: &Grid,
    x: f64,
    y: f64,
) -> Result<f64> {
    check_cell_field("probed field", field.len(), grid)?;
    let (dx, dy) = (grid.dx as f64, grid.dy as f64);
    let (width, height) = (dx * grid.nx as f64, dy * grid.ny as f64);
    let inside = |c: f64, extent: f64| c >= -1e-6 * extent && c <= extent * (1.0 + 1e-6);
    if !(inside(x, width) && inside(y, height)) {
        return Err(Error::Input(format!(
            "probe position ({x}, {y}) m is outside the domain [0, {width}] x [0, {height}] m"
        )));
    }
    let (i0, tx) = bracket(x / dx - 0.5, grid.nx);
    let (j0, ty) = bracket(y / dy - 0.5, grid.ny);
    let i1 = (i0 + 1).min(grid.nx - 1);
    let j1 = (j0 + 1).min(grid.ny - 1);
    let f = |i: usize, j: usize| -> f64 { field[grid.cell(i, j)].into() };
    let bottom = (1.0 - tx) * f(i0, j0) + tx * f(i1, j0);
    let top = (1.0 - tx) * f(i0, j1) + tx * f(i1, j1);
    Ok((1.0 - ty) * bottom + ty * top)
}

/// For a position in cell-centre units (centre k at k), clamped to [0, n − 1]: the index of the
/// centre at or below it (at most n − 2 so the next centre exists) and the weight of the next.
fn bracket(u: f64, n: usize) -> (usize, f64) {
    if n == 1 {
        return (0, 0.0);
    }
    let u = u.clamp(0.0, (n - 1) as f64);
    let k = (u.floor() as usize).min(n - 2);
    (k, u - k as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 4 × 3 cells of 0.5 m × 0.25 m (exact in f32): domain 2 m × 0.75 m.
    fn grid() -> Grid {
        Grid {
            nx: 4,
            ny: 3,
            dx: 0.5,
            dy: 0.25,
            lz: 1.0,
        }
    }

    fn linear(x: f64, y: f64) -> f64 {
        1.5 + 2.0 * x - 3.0 * y
    }

    /// `linear` at every cell centre.
    fn linear_field(g: &Grid) -> Vec<f64> {
        let mut f = vec![0.0; g.n_cells()];
        for j in 0..g.ny {
            for i in 0..g.nx {
                let (x, y) = ((i as f64 + 0.5) * 0.5, (j as f64 + 0.5) * 0.25);
                f[g.cell(i, j)] = linear(x, y);
            }
        }
        f
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs().max(1.0)
    }

    #[test]
    fn linear_field_is_reproduced_between_centres() {
        let g = grid();
        let f = linear_field(&g);
        // Anywhere inside the lattice of centres, x in [0.25, 1.75], y in [0.125, 0.625].
        for &(x, y) in &[
            (0.25, 0.125),
            (1.75, 0.625),
            (0.3, 0.2),
            (1.0, 0.375),
            (1.6, 0.6),
            (0.75, 0.125),
        ] {
            let v = sample_cell_field(&f, &g, x, y).unwrap();
            assert!(
                close(v, linear(x, y)),
                "({x}, {y}): {v} vs {}",
                linear(x, y)
            );
        }
        // A cell centre gives the cell's value.
        assert_eq!(
            sample_cell_field(&f, &g, 0.75, 0.375).unwrap(),
            f[g.cell(1, 1)]
        );
    }

    #[test]
    fn constant_field_everywhere() {
        let g = grid();
        let f = vec![0.42f32; g.n_cells()];
        for &(x, y) in &[(0.0, 0.0), (2.0, 0.75), (0.1, 0.7), (1.3, 0.3), (2.0, 0.0)] {
            let v = sample_cell_field(&f, &g, x, y).unwrap();
            assert!(close(v, 0.42f32 as f64), "({x}, {y}): {v}");
        }
    }

    #[test]
    fn clamped_in_the_half_cell_next_to_a_wall() {
        let g = grid();
        let f = linear_field(&g);
        // Left wall: x clamps to the first centre (0.25), y still interpolates.
        for x in [0.0, 0.1, 0.25] {
            let v = sample_cell_field(&f, &g, x, 0.3).unwrap();
            assert!(close(v, linear(0.25, 0.3)), "x = {x}: {v}");
        }
        // Top wall: y clamps to the last centre (0.625).
        let v = sample_cell_field(&f, &g, 1.1, 0.75).unwrap();
        assert!(close(v, linear(1.1, 0.625)));
        // Corners give the corner cells.
        assert_eq!(
            sample_cell_field(&f, &g, 0.0, 0.0).unwrap(),
            f[g.cell(0, 0)]
        );
        assert_eq!(
            sample_cell_field(&f, &g, 2.0, 0.75).unwrap(),
            f[g.cell(3, 2)]
        );
        // One cell across: constant in that direction.
        let one = Grid { nx: 1, ..g };
        let column: Vec<f64> = (0..3).map(|j| j as f64).collect();
        assert_eq!(sample_cell_field(&column, &one, 0.1, 0.25).unwrap(), 0.5);
        assert_eq!(sample_cell_field(&column, &one, 0.4, 0.25).unwrap(), 0.5);
    }

    #[test]
    fn outside_the_domain_or_misfit_field_is_an_error() {
        let g = grid();
        let f = linear_field(&g);
        let e = sample_cell_field(&f, &g, 2.1, 0.3).unwrap_err().to_string();
        assert!(
            e.contains("(2.1, 0.3)") && e.contains("outside the domain"),
            "{e}"
        );
        assert!(sample_cell_field(&f, &g, 0.3, -0.01).is_err());
        assert!(sample_cell_field(&f[..5], &g, 0.3, 0.3).is_err());
    }

    #[test]
    fn line_end_points_and_spacing() {
        let g = grid();
        let f = linear_field(&g);
        let (start, end) = ([0.1, 0.7], [1.9, 0.1]);
        let line = Probe::Line {
            start,
            end,
            points: 7,
        };
        let samples = line.sample(&f, &g).unwrap();
        assert_eq!(samples.len(), 7);
        let (first, last) = (samples[0], samples[6]);
        assert_eq!((first.s, first.x, first.y), (0.0, start[0], start[1]));
        assert_eq!((last.x, last.y), (end[0], end[1]));
        let length = (1.8f64).hypot(0.6);
        assert!(close(last.s, length));
        assert_eq!(first.value, sample_cell_field(&f, &g, 0.1, 0.7).unwrap());
        assert_eq!(last.value, sample_cell_field(&f, &g, 1.9, 0.1).unwrap());
        for (k, p) in samples.iter().enumerate() {
            assert!(close(p.s, length * k as f64 / 6.0));
            assert!(close(p.x, 0.1 + 0.3 * k as f64));
            assert!(close(p.y, 0.7 - 0.1 * k as f64));
        }
        // The interior points lie inside the centre lattice: the linear field exactly.
        for p in &samples[1..6] {
            assert!(close(p.value, linear(p.x, p.y)), "{p:?}");
        }
        // A horizontal line across the bed at a height, wall to wall.
        let across = Probe::Line {
            start: [0.0, 0.375],
            end: [2.0, 0.375],
            points: 5,
        };
        let s = across.sample(&f, &g).unwrap();
        assert!(close(s[2].value, linear(1.0, 0.375)));
        assert!(close(s[0].value, linear(0.25, 0.375)));
        assert!(close(s[4].value, linear(1.75, 0.375)));
    }

    #[test]
    fn point_probe_and_bad_probes() {
        let g = grid();
        let f = linear_field(&g);
        let p = Probe::Point { x: 1.0, y: 0.375 }.sample(&f, &g).unwrap();
        assert_eq!(p.len(), 1);
        assert_eq!((p[0].s, p[0].x, p[0].y), (0.0, 1.0, 0.375));
        assert!(close(p[0].value, linear(1.0, 0.375)));
        let bad = |probe: Probe, needle: &str| {
            let e = probe.sample(&f, &g).unwrap_err().to_string();
            assert!(e.contains(needle), "`{needle}` missing from: {e}");
        };
        bad(
            Probe::Line {
                start: [0.0, 0.0],
                end: [1.0, 0.0],
                points: 1,
            },
            "at least 2",
        );
        bad(
            Probe::Line {
                start: [0.5, 0.5],
                end: [0.5, 0.5],
                points: 3,
            },
            "zero length",
        );
        bad(
            Probe::Point {
                x: f64::NAN,
                y: 0.0,
            },
            "not a finite number",
        );
        bad(
            Probe::Line {
                start: [0.0, 0.0],
                end: [3.0, 0.0],
                points: 3,
            },
            "outside the domain",
        );
    }
}
