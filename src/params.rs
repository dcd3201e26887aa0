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

/// The bound every output is held to: a cell solids fraction above εmax by more than this,
/// after the start-up, is reported as a warning (SPEC §2.4: never above εmax + a small
/// tolerance in steady operation), and a seeded bed above it is refused.
pub const PACKING_TOLERANCE: f64 = 0.02;

/// [`Params::projection_operator`]: K assembled from the parcels (`numerics.packing_projection_operator = "parcels"`).
pub const PROJECTION_OPERATOR_PARCELS: u32 = 1;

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
    /// Share (0 to 1) of the background inflow `inlet_velocity` switched on at this step
    /// ([`inflow_ramps`], set by `Solver::step`). Checkpoints written before it read as 1.
    #[serde(default = "one")]
    pub background_ramp: f32,
    /// Share (0 to 1) of the jet's excess over the background, `jet_velocity −
    /// inlet_velocity`, switched on at this step ([`inflow_ramps`]). Read as 1 when absent.
    #[serde(default = "one")]
    pub jet_ramp: f32,
    /// 1: the parcels' new velocities are projected at εmax before they move
    /// (`numerics.packing_projection`, pass 6b). Checkpoints written before it read 0.
    #[serde(default)]
    pub packing_projection: u32,
    /// The excess over εmax a projection pass leaves alone (solids fraction; set by
    /// `Solver::step` for each pass: `packing::projection_excess_floor` in the first, at least
    /// `solver::PACKING_OVERSHOOT` in the others).
    #[serde(default)]
    pub projection_floor: f32,
    /// The projection's operator: 0 the faces' (`cpu::packing_projection`),
    /// [`PROJECTION_OPERATOR_PARCELS`] the parcels' (`cpu::projection_parcels`).
    #[serde(default)]
    pub projection_operator: u32,
    /// Johnson–Jackson frictional pressure (`model.friction`, both KTGF models): its coefficient
    /// Fr (Pa; 0: off, as checkpoints written before it read), exponents n and p and onset εmin
    /// (`physics::closures::frictional_pressure`).
    #[serde(default)]
    pub friction_coefficient: f32,
    #[serde(default)]
    pub friction_exponent: f32,
    #[serde(default)]
    pub friction_gap_exponent: f32,
    #[serde(default)]
    pub friction_onset: f32,
    #[serde(default)]
    pub padding_2: f32,
    #[serde(default)]
    pub padding_3: f32,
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
    /// Superficial inflow through the bottom face spanning [x_left, x_right] (m/s): the
    /// background `inlet_velocity · background_ramp` everywhere, plus on the jet's share of the
    /// face the jet's excess `(jet_velocity − inlet_velocity) · jet_ramp`. With the jet off
    /// (jet_ramp 0) its faces carry the background, so the whole distributor fluidizes the bed;
    /// with equal ramps this is the ramped `inlet (1 − f) + jet f`.
    #[inline]
    pub fn inflow_at(&self, x_left: f32, x_right: f32) -> f32 {
        // Fraction of the face covered by the jet, so a jet narrower than a cell keeps its flow rate.
        let overlap = (x_right.min(self.jet_right) - x_left.max(self.jet_left)).max(0.0);
        let f = if self.jet_velocity > 0.0 {
            overlap / (x_right - x_left)
        } else {
            0.0
        };
        self.inlet_velocity * self.background_ramp
            + (self.jet_velocity - self.inlet_velocity) * self.jet_ramp * f
    }
    pub fn bottom_is_inlet(&self) -> bool {
        self.inlet_velocity > 0.0 || self.jet_velocity > 0.0
    }
}

/// Shares (0 to 1) of the background and of the jet switched on at time `t` (s): the
/// background ramps linearly from 0 at t = 0 to 1 at `background_ramp_time`; the jet is off
/// until `jet_start_time`, then ramps linearly to 1 over `jet_ramp_time` (0: it opens at once,
/// as a valve). Ramp times of 0 switch their ramp off.
pub fn inflow_ramps(
    t: f64,
    background_ramp_time: f64,
    jet_start_time: f64,
    jet_ramp_time: f64,
) -> (f32, f32) {
    let ramp = |elapsed: f64, over: f64| -> f32 {
        if elapsed < 0.0 {
            0.0
        } else if over > 0.0 {
            (elapsed / over).min(1.0) as f32
        } else {
            1.0
        }
    };
    (
        ramp(t, background_ramp_time),
        ramp(t - jet_start_time, jet_ramp_time),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn params_is_a_multiple_of_16_bytes() {
        assert_eq!(std::mem::size_of::<Params>() % 16, 0);
    }

    #[test]
    fn jet_waits_for_its_start_then_ramps() {
        // Background ramp 0.2 s; jet opens at 0.3 s and ramps over 0.05 s.
        assert_eq!(inflow_ramps(0.1, 0.2, 0.3, 0.05), (0.5, 0.0));
        assert_eq!(inflow_ramps(0.299, 0.2, 0.3, 0.05), (1.0, 0.0));
        let (b, j) = inflow_ramps(0.325, 0.2, 0.3, 0.05);
        assert_eq!(b, 1.0);
        assert!((j - 0.5).abs() < 1e-6, "{j}");
        assert_eq!(inflow_ramps(0.4, 0.2, 0.3, 0.05), (1.0, 1.0));
        // A jet ramp of 0 opens it at once; start 0 with equal ramps is the joint ramp.
        assert_eq!(inflow_ramps(0.3, 0.2, 0.3, 0.0), (1.0, 1.0));
        assert_eq!(inflow_ramps(0.05, 0.2, 0.0, 0.2), (0.25, 0.25));
        assert_eq!(inflow_ramps(0.05, 0.0, 0.0, 0.0), (1.0, 1.0));
    }

    #[test]
    fn inflow_is_background_until_the_jet_opens() {
        let mut p: Params = bytemuck::Zeroable::zeroed();
        (p.inlet_velocity, p.jet_velocity) = (0.3, 10.0);
        (p.jet_left, p.jet_right) = (1.0, 1.5);
        (p.background_ramp, p.jet_ramp) = (1.0, 0.0);
        // A face half covered by the jet carries only the background while the jet is off.
        assert_eq!(p.inflow_at(1.25, 1.75), 0.3);
        p.jet_ramp = 1.0;
        assert!((p.inflow_at(1.25, 1.75) - (0.3 * 0.5 + 10.0 * 0.5)).abs() < 1e-6);
        assert_eq!(p.inflow_at(2.0, 2.5), 0.3);
        // Equal ramps scale the whole inflow, as the joint ramp did.
        (p.background_ramp, p.jet_ramp) = (0.5, 0.5);
        assert!((p.inflow_at(1.0, 1.5) - 5.0).abs() < 1e-6);
        assert!((p.inflow_at(2.0, 2.5) - 0.15).abs() < 1e-6);
    }
}
