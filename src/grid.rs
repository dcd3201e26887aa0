//! Staggered (MAC) Cartesian grid and its index helpers.
//!
//! Cell centres hold scalars (εp, εg, p, Θ, ...); x-faces hold the gas x-velocity, y-faces the gas
//! y-velocity. Every kernel indexes through these helpers (never a raw `i + j*nx`), so a third
//! dimension can be added here without touching the algorithm.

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

/// Bits of the fixed-point CIC weights: a weight is an integer in [0, 2^CIC_BITS].
pub const CIC_BITS: u32 = 15;
/// Weight of a whole node.
pub const CIC_ONE: i32 = 1 << CIC_BITS;
/// Lattice offset of cell centres (half a cell) in fixed point.
pub const CENTRE_OFFSET: i32 = CIC_ONE / 2;
/// Lattice offset of faces normal to the axis.
pub const FACE_OFFSET: i32 = 0;

/// Cloud-in-cell (bilinear) weights along one axis of a point at `pos` (m) on a lattice whose
/// node k sits at `k·h + offset` (offset in fixed point: [`CENTRE_OFFSET`] or [`FACE_OFFSET`]);
/// `inv_h_fixed` = 2^CIC_BITS / h. Returns the two node indices and their integer weights, which
/// sum to [`CIC_ONE`].
///
/// This one function is the parcel–grid interpolation kernel for both directions (scatter and
/// gather) and every staggering. The position is turned into a fixed-point lattice coordinate
/// with a single multiply and a floor, then everything is integer arithmetic: the weights are
/// bit-identical on every backend, which makes the fixed-point scatter exactly reproducible.
/// At the ends the index is clamped to the nearest node, which folds the weight that would fall
/// outside the domain back onto the boundary node: weights always sum to one, so scatter conserves
/// mass exactly and a uniform parcel density gives a uniform field up to the walls.
#[inline]
pub fn cic_weights(pos: f32, inv_h_fixed: f32, offset: i32, n: usize) -> (usize, usize, i32, i32) {
    let q = (floor(pos * inv_h_fixed) as i32).saturating_sub(offset);
    let k0 = q >> CIC_BITS;
    let w1 = q & (CIC_ONE - 1);
    let last = n as i32 - 1;
    let a = k0.clamp(0, last) as usize;
    let b = k0.saturating_add(1).clamp(0, last) as usize;
    (a, b, CIC_ONE - w1, w1)
}

/// `f32::round_ties_even`, bit for bit (NaN, ±0, ±∞ and |x| ≥ 2²³ included), inline: on the
/// x86-64 baseline (no SSE4.1) std's is a libm call, and the scatter's fixed-point counts made
/// it a third of a CPU step. Adding and removing 2²³ rounds |x| < 2²³ to an integer in the
/// default round-to-nearest-even mode; the sign is put back so −0.4 gives −0.
#[inline]
pub fn round_ties_even(x: f32) -> f32 {
    const TWO_23: f32 = 8_388_608.0;
    let t = x.abs();
    if t < TWO_23 {
        ((t + TWO_23) - TWO_23).copysign(x)
    } else {
        x
    }
}

/// `f32::floor`, bit for bit, inline (see [`round_ties_even`]): the nearest integer, less one
/// where that is above x.
#[inline]
pub fn floor(x: f32) -> f32 {
    let r = round_ties_even(x);
    if r > x {
        r - 1.0
    } else {
        r
    }
}

/// A weight as a fraction in [0, 1].
#[inline]
pub fn weight_fraction(w: i32) -> f32 {
    w as f32 * (1.0 / CIC_ONE as f32)
}

#[cfg(test)]
mod tests {
    use super::{floor, round_ties_even};

    #[test]
    fn rounding_is_std_bit_for_bit() {
        let mut bits: Vec<u32> = (0..u32::MAX / 613).map(|k| k * 613).collect();
        // Ties, the 2²³ edge, signed zeros, infinities and NaN.
        for x in [
            0.5f32,
            1.5,
            2.5,
            -0.5,
            -1.5,
            -2.5,
            0.49999997,
            8_388_607.5,
            8_388_608.0,
            -8_388_607.5,
            16_777_215.0,
            0.0,
            -0.0,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            f32::MIN_POSITIVE,
            -f32::MIN_POSITIVE,
            f32::MAX,
            f32::MIN,
            -0.3,
            0.3,
        ] {
            bits.push(x.to_bits());
        }
        for b in bits {
            let x = f32::from_bits(b);
            assert_eq!(
                round_ties_even(x).to_bits(),
                x.round_ties_even().to_bits(),
                "{x:e}"
            );
            assert_eq!(floor(x).to_bits(), x.floor().to_bits(), "{x:e}");
        }
    }

    use super::*;

    #[test]
    fn weights_sum_to_one_and_clamp_at_walls() {
        let inv = CIC_ONE as f32 / 0.01;
        for &x in &[
            -0.001f32, 0.0, 0.001, 0.0049, 0.0051, 0.25, 0.4999, 0.5, 0.51,
        ] {
            let (a, b, wa, wb) = cic_weights(x, inv, CENTRE_OFFSET, 50);
            assert_eq!(wa + wb, CIC_ONE);
            assert!(a < 50 && b < 50);
        }
        // Inside the first half cell both weights land on cell 0.
        let (a, b, _, _) = cic_weights(0.002, inv, CENTRE_OFFSET, 50);
        assert_eq!((a, b), (0, 0));
        // Midway between centres 3 and 4 (x = 0.04) the weights are one half each (to one count).
        let (a, b, wa, wb) = cic_weights(0.04, inv, CENTRE_OFFSET, 50);
        assert_eq!((a, b), (3, 4));
        assert!((wa - CIC_ONE / 2).abs() <= 1 && (wb - CIC_ONE / 2).abs() <= 1);
        // On the face lattice x = 0.04 is face 4 exactly.
        let (a, _, wa, _) = cic_weights(0.04, inv, FACE_OFFSET, 51);
        assert!(a == 4 && wa >= CIC_ONE - 1 || a == 3 && wa <= 1);
    }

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
