//! The uniform parameter block shared by every pass, on both backends.
//!
//! Declared with [`crate::shared_struct!`]: only 4-byte scalars, size a multiple of 16 bytes,
//! and the WGSL `struct Params` every shader sees is generated from this declaration
//! (`crate::gpu::interface`).

use crate::grid::Grid;
use bytemuck::{Pod, Zeroable};

/// Standard gravity (m/s²), acting in −y, for the case's f64 arithmetic (Umf, terminal velocity,
/// bed weight). The one literal: the f32 below derives from it, because the f32 widened back to
/// f64 is not 9.81 and would shift every derived value in its last digits.
pub const GRAVITY_F64: f64 = 9.81;
/// Standard gravity (m/s²), acting in −y, as the solver's f32 passes use it.
pub const GRAVITY: f32 = GRAVITY_F64 as f32;

/// Stress model codes as stored in [`Params::stress_model`].
pub const STRESS_MPPIC: u32 = 0;
pub const STRESS_KTGF_PRESSURE: u32 = 1;
pub const STRESS_KTGF_STRESS: u32 = 2;

/// Gas momentum convection schemes as stored in [`Params::gas_convection`].
pub const CONVECTION_UPWIND: u32 = 0;
pub const CONVECTION_VAN_LEER: u32 = 1;

crate::shared_struct! {
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Params {
    // grid
    pub nx: u32,
    pub ny: u32,
    pub n_parcels: u32,
    pub stress_model: u32,
    /// m
    pub dx: f32,
    pub dy: f32,
    pub lz: f32,
    /// Current time step (s).
    pub dt: f32,
    /// Previous time step (s), for the ∂εg/∂t term.
    pub dt_prev: f32,
    // gas
    /// kg/m³
    pub gas_density: f32,
    /// Pa s
    pub gas_viscosity: f32,
    /// m/s² (negative: gravity points down)
    pub gravity_y: f32,
    /// Superficial inflow (m/s); 0 closes the bottom.
    pub inlet_velocity: f32,
    pub jet_velocity: f32,
    /// m
    pub jet_left: f32,
    pub jet_right: f32,
    // particles
    pub particle_density: f32,
    pub particle_diameter: f32,
    /// Solid volume of one parcel, n_p π dp³/6 (m³).
    pub parcel_volume: f32,
    pub restitution: f32,
    pub wall_restitution: f32,
    pub wall_tangential: f32,
    pub specularity: f32,
    /// εmax
    pub packing_limit: f32,
    // stress
    /// Pa
    pub mppic_pressure: f32,
    pub mppic_exponent: f32,
    pub mppic_epsilon: f32,
    /// Limiter switch-on solids fraction (absolute, = threshold · εmax).
    pub limiter_onset: f32,
    pub theta_min: f32,
    pub theta_max: f32,
    pub g0_max: f32,
    pub stress_min_solids_fraction: f32,
    // numerics
    pub max_parcel_speed: f32,
    /// Cap of the per-parcel β/εp (kg/m³/s), from the fixed-point range.
    pub max_drag_over_eps: f32,
    /// 2^CIC_BITS / dx and 2^CIC_BITS / dy: positions become fixed-point lattice coordinates
    /// with one multiply (correctly rounded on every backend), so CIC weights are integers.
    pub inv_dx_fixed: f32,
    pub inv_dy_fixed: f32,
    /// Counts added to the εp accumulator by one parcel per unit of integer weight product
    /// (wx·wy, 2^(2·CIC_BITS) for a parcel entirely in one cell): parcel fraction × scale / 2^30.
    pub solids_unit: f32,
    /// Same for εp v (times the velocity in m/s).
    pub momentum_unit: f32,
    /// Same for β (times the parcel's β/εp in kg/m³/s).
    pub drag_unit: f32,
    /// Same for β v.
    pub drag_momentum_unit: f32,
    /// Decoding: field value per accumulator count (1/scale).
    pub solids_decode: f32,
    pub momentum_decode: f32,
    pub drag_decode: f32,
    pub drag_momentum_decode: f32,
    /// Bound on |a_int| (m/s²) for this step: stress alone moves a parcel at most `cfl_parcel`
    /// cells per step (set by the host with Δt). Only bites where εp is pushed past the
    /// packing limit faster than the time-step limit anticipated.
    pub max_stress_accel: f32,
    /// 1: the packing stress is solved implicitly (`packing_correction`), not in a_int.
    pub packing_implicit: u32,
    /// Solids fraction below which the kinetic viscosity's mean free path would exceed the
    /// cell, dp / (6√2 min(dx, dy)); 0 leaves the viscosity unbounded.
    pub free_path_solids_fraction: f32,
    /// Scheme of the gas momentum convection in `gas_predictor`: [`CONVECTION_UPWIND`] or
    /// [`CONVECTION_VAN_LEER`]. Checkpoints written before it existed read as upwind.
    #[serde(default)]
    pub gas_convection: u32,
    /// Share of its u_c that `packing_move` adds to the parcels' velocity: 1 in a step's first
    /// correction, `numerics.packing_repeat_velocity` in its repeats (set by `Solver::step`).
    #[serde(default = "one")]
    pub packing_velocity_weight: f32,
    /// Padding to a multiple of 16 bytes (the uniform block's size).
    #[serde(default)]
    pub padding_0: u32,
    #[serde(default)]
    pub padding_1: u32,
    #[serde(default)]
    pub padding_2: u32,
}
}

/// Serde default of [`Params::packing_velocity_weight`] (checkpoints written before it).
fn one() -> f32 {
    1.0
}

/// Fixed-point scales, chosen so that no accumulator can overflow an i32 for any state of the case:
/// each bound is the sum of *all* parcels' largest possible contributions to one cell (every parcel
/// in the same cell, at the speed cap and the drag cap), so the bound holds whatever the flow does.
#[derive(Clone, Copy, Debug)]
pub struct FixedPointScales {
    pub solids: f64,
    pub momentum: f64,
    pub drag: f64,
    pub drag_momentum: f64,
}

/// Largest count we let a sum reach: a margin below i32::MAX absorbs the per-term rounding.
pub(crate) const ACCUMULATOR_LIMIT: f64 = (i32::MAX as f64) * 0.99;

/// Fewest εp counts one parcel may carry into a cell (ACCUMULATOR_LIMIT / parcels, since the
/// bound gives the whole range to the case's parcels). Each deposit rounds to ±½ count, so at
/// 128 counts a parcel's solids volume is resolved to better than 1 %; fewer would make the
/// scatter's rounding, not the physics, set εp.
pub const MIN_COUNTS_PER_PARCEL: f64 = 128.0;

/// Most parcels a case may have: above this the 32-bit fixed-point sums cannot resolve one
/// parcel to [`MIN_COUNTS_PER_PARCEL`] (16 609 443). Checked at case validation.
pub const MAX_PARCELS: usize = (ACCUMULATOR_LIMIT / MIN_COUNTS_PER_PARCEL) as usize;

impl Params {
    pub fn grid(&self) -> Grid {
        Grid {
            nx: self.nx as usize,
            ny: self.ny as usize,
            dx: self.dx,
            dy: self.dy,
            lz: self.lz,
        }
    }
    pub fn cell_volume(&self) -> f32 {
        self.dx * self.dy * self.lz
    }
    /// Superficial inflow through the bottom face centred at x (m/s).
    #[inline]
    pub fn inflow_at(&self, x_left: f32, x_right: f32) -> f32 {
        // Fraction of the face covered by the jet, so a jet narrower than a cell keeps its flow rate.
        let overlap = (x_right.min(self.jet_right) - x_left.max(self.jet_left)).max(0.0);
        let f = if self.jet_velocity > 0.0 {
            overlap / (x_right - x_left)
        } else {
            0.0
        };
        self.inlet_velocity * (1.0 - f) + self.jet_velocity * f
    }
    pub fn bottom_is_inlet(&self) -> bool {
        self.inlet_velocity > 0.0 || self.jet_velocity > 0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn params_is_a_multiple_of_16_bytes() {
        assert_eq!(std::mem::size_of::<Params>() % 16, 0);
    }
}
