//! The uniform parameter block shared by every pass, on both backends.
//!
//! Declared with [`crate::shared_struct!`]: only 4-byte scalars, size a multiple of 16 bytes,
//! and the WGSL `struct Params` every shader sees is generated from this declaration
//! (`crate::gpu::interface`).

use crate::case::{Case, StressModel};
use crate::grid::{Grid, CIC_ONE};
use bytemuck::{Pod, Zeroable};

/// Standard gravity (m/s²), acting in −y.
pub const GRAVITY: f32 = 9.81;

/// Stress model codes as stored in [`Params::stress_model`].
pub const STRESS_MPPIC: u32 = 0;
pub const STRESS_KTGF_PRESSURE: u32 = 1;
pub const STRESS_KTGF_STRESS: u32 = 2;

crate::shared_struct! {
#[derive(Clone, Copy, Debug, Pod, Zeroable, PartialEq)]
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
    pub _pad0: u32,
    pub _pad1: u32,
    pub _pad2: u32,
}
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
const ACCUMULATOR_LIMIT: f64 = (i32::MAX as f64) * 0.99;

/// Fewest εp counts one parcel may carry into a cell (ACCUMULATOR_LIMIT / parcels, since the
/// bound gives the whole range to the case's parcels). Each deposit rounds to ±½ count, so at
/// 128 counts a parcel's solids volume is resolved to better than 1 %; fewer would make the
/// scatter's rounding, not the physics, set εp.
pub const MIN_COUNTS_PER_PARCEL: f64 = 128.0;

/// Most parcels a case may have: above this the 32-bit fixed-point sums cannot resolve one
/// parcel to [`MIN_COUNTS_PER_PARCEL`] (16 609 443). Checked at case validation.
pub const MAX_PARCELS: usize = (ACCUMULATOR_LIMIT / MIN_COUNTS_PER_PARCEL) as usize;

impl FixedPointScales {
    pub fn for_case(case: &Case, grid: &Grid, max_drag_over_eps: f64) -> Self {
        let parcel_fraction =
            case.particle_volume() * case.real_particles_per_parcel() / grid.cell_volume() as f64;
        let total = parcel_fraction * case.bed.parcels as f64; // every parcel in one cell
        let vmax = case.numerics.max_parcel_speed;
        FixedPointScales {
            solids: ACCUMULATOR_LIMIT / total,
            momentum: ACCUMULATOR_LIMIT / (total * vmax),
            drag: ACCUMULATOR_LIMIT / (total * max_drag_over_eps),
            drag_momentum: ACCUMULATOR_LIMIT / (total * max_drag_over_eps * vmax),
        }
    }
}

/// The cap on β/εp: Gidaspow's Ergun branch at a solids fraction of twice εmax (capped at 0.9)
/// and a slip of twice the parcel speed cap. Real states stay far below it; it exists so the
/// drag sums have a proven range.
pub fn max_drag_over_eps(case: &Case) -> f64 {
    let ep = (2.0 * case.particles.packing_limit).min(0.9);
    let eg = 1.0 - ep;
    let d = case.particles.diameter;
    let slip = 2.0 * case.numerics.max_parcel_speed;
    150.0 * ep * case.gas.viscosity / (eg * d * d) + 1.75 * case.gas.density * slip / d
}

impl Params {
    pub fn from_case(case: &Case, grid: &Grid) -> Params {
        let drag_cap = max_drag_over_eps(case);
        let s = FixedPointScales::for_case(case, grid, drag_cap);
        let jet_c = case.jet_center();
        let half = 0.5 * case.gas.jet_width;
        let frac =
            case.particle_volume() * case.real_particles_per_parcel() / grid.cell_volume() as f64;
        let w2 = (CIC_ONE as f64) * (CIC_ONE as f64);
        Params {
            nx: grid.nx as u32,
            ny: grid.ny as u32,
            n_parcels: case.bed.parcels as u32,
            stress_model: match case.model.stress {
                StressModel::Mppic => STRESS_MPPIC,
                StressModel::KtgfPressure => STRESS_KTGF_PRESSURE,
                StressModel::KtgfStress => STRESS_KTGF_STRESS,
            },
            dx: grid.dx,
            dy: grid.dy,
            lz: grid.lz,
            dt: case.numerics.dt_max as f32,
            dt_prev: case.numerics.dt_max as f32,
            gas_density: case.gas.density as f32,
            gas_viscosity: case.gas.viscosity as f32,
            gravity_y: -GRAVITY,
            inlet_velocity: case.gas.inlet_velocity as f32,
            jet_velocity: case.gas.jet_velocity as f32,
            jet_left: (jet_c - half) as f32,
            jet_right: (jet_c + half) as f32,
            particle_density: case.particles.density as f32,
            particle_diameter: case.particles.diameter as f32,
            parcel_volume: (case.particle_volume() * case.real_particles_per_parcel()) as f32,
            restitution: case.particles.restitution as f32,
            wall_restitution: case.particles.wall_restitution as f32,
            wall_tangential: case.particles.wall_tangential as f32,
            specularity: case.particles.specularity as f32,
            packing_limit: case.particles.packing_limit as f32,
            mppic_pressure: case.model.mppic_pressure as f32,
            mppic_exponent: case.model.mppic_exponent as f32,
            mppic_epsilon: case.model.mppic_epsilon as f32,
            limiter_onset: (case.model.limiter_threshold * case.particles.packing_limit) as f32,
            theta_min: case.model.theta_min as f32,
            theta_max: case.model.theta_max as f32,
            g0_max: case.model.g0_max as f32,
            stress_min_solids_fraction: case.numerics.stress_min_solids_fraction as f32,
            max_parcel_speed: case.numerics.max_parcel_speed as f32,
            max_drag_over_eps: drag_cap as f32,
            inv_dx_fixed: (CIC_ONE as f64 / grid.dx as f64) as f32,
            inv_dy_fixed: (CIC_ONE as f64 / grid.dy as f64) as f32,
            solids_unit: (frac * s.solids / w2) as f32,
            momentum_unit: (frac * s.momentum / w2) as f32,
            drag_unit: (frac * s.drag / w2) as f32,
            drag_momentum_unit: (frac * s.drag_momentum / w2) as f32,
            solids_decode: (1.0 / s.solids) as f32,
            momentum_decode: (1.0 / s.momentum) as f32,
            drag_decode: (1.0 / s.drag) as f32,
            drag_momentum_decode: (1.0 / s.drag_momentum) as f32,
            max_stress_accel: f32::MAX,
            _pad0: 0,
            _pad1: 0,
            _pad2: 0,
        }
    }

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
    fn parcel_resolution_follows_the_parcel_count() {
        // One parcel wholly in one cell (weight product 2^30) carries ACCUMULATOR_LIMIT / N counts.
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/cases/hernandez_bubbling_4m.toml"
        );
        let case = crate::case::load_case(std::path::Path::new(path), &[]).unwrap();
        let p = Params::from_case(&case, &crate::solver::case_grid(&case));
        let counts = p.solids_unit as f64 * (1u64 << 30) as f64;
        let expected = ACCUMULATOR_LIMIT / case.bed.parcels as f64;
        assert!(
            (counts / expected - 1.0).abs() < 1e-5,
            "{counts} vs {expected}"
        );
        assert!(counts >= MIN_COUNTS_PER_PARCEL);
        // At the cap the resolution is exactly the minimum.
        assert!(ACCUMULATOR_LIMIT / MAX_PARCELS as f64 >= MIN_COUNTS_PER_PARCEL);
        assert!(ACCUMULATOR_LIMIT / (MAX_PARCELS + 1) as f64 <= MIN_COUNTS_PER_PARCEL + 1e-3);
    }

    #[test]
    fn params_is_a_multiple_of_16_bytes() {
        assert_eq!(std::mem::size_of::<Params>() % 16, 0);
    }
}
