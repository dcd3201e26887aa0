//! Initial parcel placement: the bed region filled uniformly at the case's solids fraction.
//! It takes the region as plain numbers ([`BedRegion`], which `crate::io::case` maps a case onto),
//! so seeding knows no case format; `run::check_seeded_bed` starts a seeded case on the CPU.
//!
//! Parcels sit on a stratified lattice (one jittered sample per lattice cell), so the CIC solids
//! fraction is uniform up to small sampling noise, and the real-particle count per parcel comes
//! from the bed mass: the total mass is right for any parcel count (paper Fig. 1).

use crate::params::PACKING_TOLERANCE;
use crate::state::Parcels;
use crate::{Error, Result};

/// SplitMix64: tiny, seedable, deterministic across platforms.
pub struct SplitMix64(pub u64);
impl SplitMix64 {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// Fraction of each stratum the jitter may span. Below one so that neighbouring samples never
/// bunch up: keeps the seeded εp within a few per cent of the target in every cell.
const JITTER: f64 = 0.1;

/// The bed to seed: the case's `bed.parcels`, `domain.width`, `bed.height`, `bed.bottom` and
/// `bed.seed`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BedRegion {
    pub parcels: usize,
    /// The bed spans the domain's width (m) and this height (m) above `bottom` (m).
    pub width: f64,
    pub height: f64,
    pub bottom: f64,
    /// Seed of the jitter.
    pub seed: u64,
}

/// Place the bed's parcels at rest in its region; `bed` is a [`BedRegion`] or anything that
/// maps onto one (a `&Case`).
pub fn seed_parcels(bed: impl Into<BedRegion>) -> Parcels {
    let bed = bed.into();
    let n = bed.parcels;
    let (w, h0, y0) = (bed.width, bed.height, bed.bottom);
    let cols = ((n as f64 * w / h0).sqrt().round() as usize).clamp(1, n);
    let rows = n.div_ceil(cols);
    let (sx, sy) = (w / cols as f64, h0 / rows as f64);
    let mut rng = SplitMix64(bed.seed);
    let mut pos = Vec::with_capacity(n);
    for k in 0..n {
        let (c, r) = (k % cols, k / cols);
        let jx = 0.5 + JITTER * (rng.next_f64() - 0.5);
        let jy = 0.5 + JITTER * (rng.next_f64() - 0.5);
        pos.push([
            ((c as f64 + jx) * sx) as f32,
            (y0 + (r as f64 + jy) * sy) as f32,
        ]);
    }
    Parcels {
        pos,
        vel: vec![[0.0; 2]; n],
        drag: vec![0.0; n],
        alive: vec![1; n],
    }
}

/// A seeded bed with a cell past εmax + [`PACKING_TOLERANCE`] (the bound every output is held
/// to) after the start-up scatter is refused. A bed asked for at εmax (`bed.solids_fraction =
/// particles.packing_limit`, which the range checks allow) starts a little above it in some cells
/// — the lattice's partial top row and its aliasing with the grid put the reduced bubbling bed's
/// cells at 0.6037–0.6071 for 0.6 — and runs: the packing correction removes that excess like
/// any other. What is refused is sampling noise beyond the bound: about one parcel per bed cell,
/// where each parcel's jitter moves a tenth of a cell's εp (0.638 for 0.58).
pub fn refuse_overpacked_seed(max_solids_fraction: f64, packing_limit: f64) -> Result<()> {
    if max_solids_fraction > packing_limit + PACKING_TOLERANCE {
        return Err(Error::Input(format!(
            "the seeded bed overpacks a cell: solids fraction {max_solids_fraction:.4} above particles.packing_limit = {packing_limit} + {PACKING_TOLERANCE} (too few parcels per bed cell for the grid to see a uniform bed); lower bed.solids_fraction or use more parcels"
        )));
    }
    Ok(())
}
