//! Parcel–grid interpolation: the fixed-point cloud-in-cell weights shared by the scatter and
//! every gather, and the bilinear interpolation built on them. WGSL twins in `shaders/common.wgsl`
//! (`cic_weights`) and the gathering kernels.

use crate::params::Params;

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

/// Bilinear interpolation of a field on a lattice with `nxl × nyl` nodes and the given offsets.
/// (Position, staggering and extent per axis are the natural arguments; a struct would only rename them.)
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn interpolate(
    p: &Params,
    x: f32,
    y: f32,
    ox: i32,
    oy: i32,
    nxl: usize,
    nyl: usize,
    at: impl Fn(usize, usize) -> f32,
) -> f32 {
    let (i0, i1, wx0, wx1) = cic_weights(x, p.inv_dx_fixed, ox, nxl);
    let (j0, j1, wy0, wy1) = cic_weights(y, p.inv_dy_fixed, oy, nyl);
    let (fx0, fx1, fy0, fy1) = (
        weight_fraction(wx0),
        weight_fraction(wx1),
        weight_fraction(wy0),
        weight_fraction(wy1),
    );
    fy0 * (fx0 * at(i0, j0) + fx1 * at(i1, j0)) + fy1 * (fx0 * at(i0, j1) + fx1 * at(i1, j1))
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
