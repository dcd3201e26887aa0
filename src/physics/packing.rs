//! The implicit packing correction's rules (SPEC §3.3), shared by both backends: the stiffness
//! of a cell, the coefficient and the correction velocity of a face, and which faces carry no
//! flux, with the constants they use. The passes are `crate::cpu::packing_correction`, which
//! calls these, and `src/step/packing_correction/packing_correction.wgsl`, whose twins read the
//! constants from the generated prelude (`crate::gpu::interface`).

use crate::params::Params;
use crate::physics::closures::{implicit_packing_stress, packing_stress_stiffness};

/// τ′/ρp of a cell (m²/s²): zero where the cell exerts no stress.
#[inline]
pub fn packing_stiffness_over_density(p: &Params, eps: f32) -> f32 {
    if eps <= p.stress_min_solids_fraction {
        0.0
    } else {
        packing_stress_stiffness(p, eps) / p.particle_density
    }
}

/// Below this difference of the two cells' εp a face uses the tangent stiffness; above it the
/// secant (a difference of two f32 stresses over so small a Δεp would be mostly rounding).
pub const SECANT_MIN_DIFFERENCE: f32 = 1e-3;

/// The face coefficient Δt D_f (m²) between cells of solids fraction a and b: Δt²/ρp times the
/// secant (τ(b) − τ(a))/(b − a) of the implicit packing stress (`closures::implicit_packing_stress`), so D_f (b − a) = Δt² (τ(b) − τ(a))/ρp and
/// the correction's force sums, face by face, to the stress's values at the boundary, as
/// ∇τ does (an averaged tangent stiffness does not telescope: a dense spot would push the bed
/// off the distributor); the tangent at the mean where b ≈ a. Zero on the free surface of a
/// packed layer: [`packing_face_coefficient_between`].
#[inline]
pub fn packing_face_coefficient(p: &Params, eps_a: f32, eps_b: f32) -> f32 {
    if eps_a.max(eps_b) <= p.stress_min_solids_fraction {
        return 0.0;
    }
    let dt2 = p.dt * p.dt;
    let d = eps_b - eps_a;
    let slope = if d.abs() > SECANT_MIN_DIFFERENCE {
        (implicit_packing_stress(p, eps_b) - implicit_packing_stress(p, eps_a)) / d
    } else {
        packing_stress_stiffness(p, 0.5 * (eps_a + eps_b))
    };
    dt2 * slope.max(0.0) / p.particle_density
}

/// A free surface's empty side holds less than this fraction of the dense side's εp.
pub const FREE_SURFACE_EMPTY: f32 = 0.05;
/// A dense cell is part of a layer when the cell beyond it (across it from the free surface)
/// holds at least this fraction of its εp; a wall beyond counts as a layer.
pub const LAYER_FRACTION: f32 = 0.5;

/// The velocity projection's dense region (`cpu::packing_projection`) holds every cell within
/// this of εmax, besides those its flux would pack past εmax: the cells of a settled column sit
/// at εmax within the scatter's parcel noise, and each must be in the region for the column's
/// support to pass through it.
pub const PROJECTION_DENSE_MARGIN: f32 = 0.01;
/// The excess over εmax the projection leaves alone (solids fraction): εp* is a scatter of
/// moved parcels, whose counts round by ±½ per parcel and target, so a packed plug moving as one
/// body shows εp* a few counts past εmax without compressing. The floor is the larger of
/// [`PROJECTION_EXCESS_FLOOR`] (1/100 of the dense margin, 1/200 of the 0.02 every output is
/// held to) and [`PROJECTION_EXCESS_COUNTS`] counts (`projection_excess_floor`); what it leaves
/// is the implicit correction's.
pub const PROJECTION_EXCESS_FLOOR: f32 = 1e-4;
/// Counts of the εp sums (rounding noise of a few parcels) below which an excess is not one.
pub const PROJECTION_EXCESS_COUNTS: f32 = 4.0;

/// The projection's floor on εp* − εmax for sums decoded by `solids_decode` (εp per count).
pub fn projection_excess_floor(solids_decode: f32) -> f32 {
    PROJECTION_EXCESS_FLOOR.max(PROJECTION_EXCESS_COUNTS * solids_decode)
}

/// The floor of pass `pass` (0 the first): the first removes every excess past
/// [`projection_excess_floor`]; a later one runs only where a cell is still more than
/// [`PROJECTION_REPEAT_EXCESS`] past εmax (a pass with nothing to do stops the passes), and
/// leaves it there, for the next step's first pass.
pub fn projection_floor(solids_decode: f32, pass: u32) -> f32 {
    let floor = projection_excess_floor(solids_decode);
    if pass == 0 {
        floor
    } else {
        floor.max(PROJECTION_REPEAT_EXCESS)
    }
}

/// Rounds of the parcel operator's active set in one pass (a cell the push fills past εmax
/// joins D, and the solve runs again; `cpu::projection_parcels`).
pub const PROJECTION_ACTIVE_SET_ROUNDS: usize = 6;

/// Planes of the parcel operator's block moments: per block the parcel count N, Σ wx,
/// Σ wx²/2^15, Σ wy and Σ wy²/2^15, w a parcel's CIC weight toward the block's upper cell on that
/// axis (in 1/2^15). K is a quadratic in the weights, so these five integers per block are all
/// of it, and integer sums are the same in any order on either backend. An i32 plane holds
/// 65 536 parcels per block.
pub const PROJECTION_MOMENT_PLANES: usize = 5;

/// The excess past εmax (solids fraction) that makes the projection pass again in a step: a
/// quarter of the 0.02 every output is held to, as the correction's repeats
/// (`solver::PACKING_OVERSHOOT`).
pub const PROJECTION_REPEAT_EXCESS: f32 = 0.005;

/// Relative residual at which the projection's CG stops, and its iteration cap.
pub const PROJECTION_TOLERANCE: f32 = 1e-5;
pub const PROJECTION_MAX_ITERATIONS: usize = 2000;

/// Whether the correction carries no flux through a face: `dense` is past εmax, `empty` holds
/// less than [`FREE_SURFACE_EMPTY`] of it, and `beyond` (the cell across the dense one from
/// the face; the dense value itself at a wall) at least [`LAYER_FRACTION`] of it, so the face is
/// the free surface of a packed layer, whose excess then leaves through the layer's other
/// faces. The parcels cannot realize a flux into the empty cell: `packing_move` interpolates
/// u_c linearly between a cell's faces, so the large u_c of the free face also moves the
/// parcels near the cell's far face toward its centre, which the CIC grid reads as compaction
/// (docs/decisions/0007 has the numbers). An isolated clump (no layer beyond) keeps every
/// face: closed on all sides it could not be emptied. Only cells past εmax see it, so a bed
/// below εmax is unchanged.
#[inline]
pub fn packed_layer_free_surface(p: &Params, dense: f32, empty: f32, beyond: f32) -> bool {
    dense > p.packing_limit
        && empty < FREE_SURFACE_EMPTY * dense
        && beyond >= LAYER_FRACTION * dense
}

/// The face coefficient between cells a and b (`a_beyond`, `b_beyond`: the cells across a and
/// b from the face, `None` at a wall): [`packing_face_coefficient`], zero on the free surface of
/// a packed layer ([`packed_layer_free_surface`]).
#[inline]
pub fn packing_face_coefficient_between(
    p: &Params,
    a_beyond: Option<f32>,
    eps_a: f32,
    eps_b: f32,
    b_beyond: Option<f32>,
) -> f32 {
    let free = if eps_a > eps_b {
        packed_layer_free_surface(p, eps_a, eps_b, a_beyond.unwrap_or(eps_a))
    } else {
        packed_layer_free_surface(p, eps_b, eps_a, b_beyond.unwrap_or(eps_b))
    };
    if free {
        0.0
    } else {
        packing_face_coefficient(p, eps_a, eps_b)
    }
}

/// The correction velocity at one face (m/s): u_c = −D (εp*_b − εp*_a)/h / εp*_f with
/// D = coef/Δt, from cell a to cell b; zero where the face holds almost no solids.
#[inline]
pub fn packing_face_velocity(p: &Params, coef: f32, eps_a: f32, eps_b: f32, h: f32) -> f32 {
    let eps_face = 0.5 * (eps_a + eps_b);
    if coef == 0.0 || eps_face <= p.stress_min_solids_fraction {
        return 0.0;
    }
    -coef * ((eps_b - eps_a) / h) / (p.dt * eps_face)
}

/// The correction velocity parcels see on a distributor face (m/s): the first interior face's
/// u_c where it points away from the wall (`away` = +1 along the face normal), zero where it
/// points into it. The solve's flux through the distributor is zero, but it carries the bed's
/// stress: zero there, the parcels in the half cell above it felt no support, fell onto it and
/// bounced at up to √(g h) (0.3–0.4 m/s in a bed at rest). A wall pushes, never pulls, and a
/// push into it would come back as a bounce, so only the supporting part is kept. Side walls
/// keep zero: gravity does not load them, and their push moves the parcels beside a wall into
/// the next cell, a flux the solve does not hold (the 8 m/s blown-out bed packed to 0.627).
#[inline]
pub fn packing_wall_velocity(u_interior: f32, away: f32) -> f32 {
    if u_interior * away > 0.0 {
        u_interior
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn no_correction_flux_through_the_free_surface_of_a_packed_layer() {
        let mut p = Params {
            packing_limit: 0.6,
            stress_min_solids_fraction: 1e-6,
            particle_density: 2500.0,
            mppic_pressure: 100.0,
            mppic_exponent: 3.0,
            mppic_epsilon: 0.01,
            limiter_onset: 0.57,
            stress_model: crate::params::STRESS_KTGF_STRESS,
            dt: 1e-3,
            dx: 0.5 / 30.0,
            dy: 0.7 / 42.0,
            ..bytemuck::Zeroable::zeroed()
        };
        let coef = |p: &Params, ab, a, b, bb| packing_face_coefficient_between(p, ab, a, b, bb);
        // A layer's top row past εmax (0.54 below it, 0.01 above), either way round, and one
        // against a wall: no flux.
        assert_eq!(coef(&p, Some(0.54), 0.64, 0.01, Some(0.0)), 0.0);
        assert_eq!(coef(&p, Some(0.0), 0.01, 0.64, Some(0.54)), 0.0);
        assert_eq!(coef(&p, None, 0.64, 0.01, Some(0.0)), 0.0);
        let secant = packing_face_coefficient(&p, 0.64, 0.01);
        assert!(secant > 0.0);
        // An isolated clump (0.2 beyond it), a neighbour that is not empty (0.04 > 0.05 × 0.64)
        // and a surface below εmax keep the secant.
        assert_eq!(coef(&p, Some(0.2), 0.64, 0.01, Some(0.0)), secant);
        assert_eq!(
            coef(&p, Some(0.54), 0.64, 0.04, Some(0.0)),
            packing_face_coefficient(&p, 0.64, 0.04)
        );
        p.stress_model = crate::params::STRESS_MPPIC;
        assert!(!packed_layer_free_surface(&p, 0.59, 0.0, 0.59));
        assert_eq!(
            coef(&p, Some(0.59), 0.59, 0.0, None),
            packing_face_coefficient(&p, 0.59, 0.0)
        );
    }

    #[test]
    fn a_wall_pushes_and_never_pulls() {
        // Away = +1 (the distributor, or a west wall) and −1 (an east wall).
        assert_eq!(packing_wall_velocity(0.003, 1.0), 0.003);
        assert_eq!(packing_wall_velocity(-0.003, 1.0), 0.0);
        assert_eq!(packing_wall_velocity(-0.003, -1.0), -0.003);
        assert_eq!(packing_wall_velocity(0.003, -1.0), 0.0);
    }
}
