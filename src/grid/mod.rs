//! Staggered (MAC) Cartesian grid and its index helpers.
//!
//! Cell centres hold scalars (εp, εg, p, Θ, ...); x-faces hold the gas x-velocity, y-faces the gas
//! y-velocity. Every kernel indexes through these helpers (never a raw `i + j*nx`), so a third
//! dimension can be added here without touching the algorithm. The interpolation kernel is in
//! [`interpolation`], the operators the passes share in [`operators`].

mod interpolation;
mod operators;

pub use interpolation::*;
pub use operators::*;

/// Grid geometry. Lengths in m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    pub nx: usize,
    pub ny: usize,
    /// Cell width (m).
    pub dx: f32,
    /// Cell height (m).
    pub dy: f32,
    /// Depth of the pseudo-2D bed (m); sets cell volumes.
    pub lz: f32,
}

impl Grid {
    pub fn new(nx: usize, ny: usize, width: f32, height: f32, depth: f32) -> Self {
        Grid {
            nx,
            ny,
            dx: width / nx as f32,
            dy: height / ny as f32,
            lz: depth,
        }
    }
    pub fn width(&self) -> f32 {
        self.dx * self.nx as f32
    }
    pub fn height(&self) -> f32 {
        self.dy * self.ny as f32
    }
    pub fn n_cells(&self) -> usize {
        self.nx * self.ny
    }
    /// x-faces: (nx+1) per row, ny rows. Face (i, j) is the west face of cell (i, j).
    pub fn n_xfaces(&self) -> usize {
        (self.nx + 1) * self.ny
    }
    /// y-faces: nx per row, ny+1 rows. Face (i, j) is the south face of cell (i, j).
    pub fn n_yfaces(&self) -> usize {
        self.nx * (self.ny + 1)
    }
    /// Cell volume (m³).
    pub fn cell_volume(&self) -> f32 {
        self.dx * self.dy * self.lz
    }
    #[inline]
    pub fn cell(&self, i: usize, j: usize) -> usize {
        i + j * self.nx
    }
    #[inline]
    pub fn xface(&self, i: usize, j: usize) -> usize {
        i + j * (self.nx + 1)
    }
    #[inline]
    pub fn yface(&self, i: usize, j: usize) -> usize {
        i + j * self.nx
    }
    /// (i, j) of cell c, of x-face k and of y-face k: the inverses of `cell`, `xface`, `yface`.
    #[inline]
    pub fn cell_ij(&self, c: usize) -> (usize, usize) {
        (c % self.nx, c / self.nx)
    }
    #[inline]
    pub fn xface_ij(&self, k: usize) -> (usize, usize) {
        (k % (self.nx + 1), k / (self.nx + 1))
    }
    #[inline]
    pub fn yface_ij(&self, k: usize) -> (usize, usize) {
        (k % self.nx, k / self.nx)
    }
    /// x-face column i lies on a side wall.
    #[inline]
    pub fn xface_on_side_wall(&self, i: usize) -> bool {
        i == 0 || i == self.nx
    }
    /// y-face row j is the outlet (row 0 is the distributor).
    #[inline]
    pub fn yface_is_outlet(&self, j: usize) -> bool {
        j == self.ny
    }
    /// The last column and row of cells.
    #[inline]
    pub fn last_column(&self) -> usize {
        self.nx - 1
    }
    #[inline]
    pub fn last_row(&self) -> usize {
        self.ny - 1
    }
    /// Centre of cell (i, j) (m).
    pub fn cell_centre(&self, i: usize, j: usize) -> (f32, f32) {
        ((i as f32 + 0.5) * self.dx, (j as f32 + 0.5) * self.dy)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn index_helpers_are_row_major() {
        let g = Grid::new(4, 3, 0.4, 0.3, 0.01);
        assert_eq!(g.cell(3, 2), 11);
        assert_eq!(g.xface(4, 2), 14);
        assert_eq!(g.yface(3, 3), 15);
        assert_eq!(g.n_xfaces(), 15);
        assert_eq!(g.n_yfaces(), 16);
        for c in 0..g.n_cells() {
            let (i, j) = g.cell_ij(c);
            assert_eq!(g.cell(i, j), c);
        }
        for k in 0..g.n_xfaces() {
            let (i, j) = g.xface_ij(k);
            assert!(i <= g.nx && j < g.ny);
            assert_eq!(g.xface(i, j), k);
        }
        for k in 0..g.n_yfaces() {
            let (i, j) = g.yface_ij(k);
            assert!(i < g.nx && j <= g.ny);
            assert_eq!(g.yface(i, j), k);
        }
        assert!(g.xface_on_side_wall(0) && g.xface_on_side_wall(4) && !g.xface_on_side_wall(3));
        assert!(g.yface_is_outlet(3) && !g.yface_is_outlet(2));
    }
}
