//! From a case to what the step runs with: [`Params::from_case`] and the fixed-point scales of
//! the scatter sums, the grid, the solver's settings and the bed to seed. It lives with the
//! case, not in `params`, `solver` or `init`, so none of them depends on the case schema: the
//! dependency runs one way, case -> step.

use super::{Case, Convection, StressModel};
use crate::grid::{Grid, CIC_ONE};
use crate::init::BedRegion;
use crate::numerics::StepNumerics;
use crate::params::{
    FixedPointScales, Params, ACCUMULATOR_LIMIT, CONVECTION_UPWIND, CONVECTION_VAN_LEER, GRAVITY,
    STRESS_KTGF_PRESSURE, STRESS_KTGF_STRESS, STRESS_MPPIC,
};
use crate::solver::SolverSettings;

impl From<&Case> for Grid {
    fn from(case: &Case) -> Grid {
        let d = &case.domain;
        Grid::new(d.nx, d.ny, d.width as f32, d.height as f32, d.depth as f32)
    }
}

impl From<&Case> for StepNumerics {
    fn from(case: &Case) -> StepNumerics {
        let n = &case.numerics;
        StepNumerics {
            dt_max: n.dt_max,
            cfl_gas: n.cfl_gas,
            cfl_parcel: n.cfl_parcel,
            cfl_stress: n.cfl_stress,
            viscous_number: n.viscous_number,
            cg_tolerance: n.cg_tolerance,
            cg_max_iterations: n.cg_max_iterations,
            cg_check_interval: n.cg_check_interval,
            cg_preconditioner: n.cg_preconditioner,
            sort_interval: n.sort_interval,
            max_stress_acceleration: n.max_stress_acceleration,
            packing_tolerance: n.packing_tolerance,
            packing_repeats: n.packing_repeats,
            packing_repeat_velocity: n.packing_repeat_velocity,
            packing_projection_passes: n.packing_projection_passes,
        }
    }
}

impl From<&Case> for SolverSettings {
    fn from(case: &Case) -> SolverSettings {
        SolverSettings {
            params: Params::from_case(case, &Grid::from(case)),
            numerics: StepNumerics::from(case),
            inflow_ramp_time: case.gas.inflow_ramp_time,
            jet_start_time: case.gas.jet_start_time,
            jet_ramp_time: case.gas.jet_ramp_time(),
        }
    }
}

impl From<&Case> for BedRegion {
    fn from(case: &Case) -> BedRegion {
        BedRegion {
            parcels: case.bed.parcels,
            width: case.domain.width,
            height: case.bed.height,
            bottom: case.bed.bottom,
            seed: case.bed.seed,
        }
    }
}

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
            packing_implicit: (case.numerics.packing == crate::io::case::Packing::Implicit) as u32,
            free_path_solids_fraction: if case.model.free_path_limit {
                (case.particles.diameter
                    / (6.0 * std::f64::consts::SQRT_2 * grid.dx.min(grid.dy) as f64))
                    as f32
            } else {
                0.0
            },
            gas_convection: match case.numerics.convection {
                Convection::Upwind => CONVECTION_UPWIND,
                Convection::VanLeer => CONVECTION_VAN_LEER,
            },
            packing_velocity_weight: if case.numerics.packing_projection
                && case.model.stress != StressModel::Mppic
            {
                0.0
            } else {
                1.0
            },
            background_ramp: 1.0,
            jet_ramp: 1.0,
            // `mppic`'s own stress is its guard (SPEC §2.4), carried by the correction's u_c.
            packing_projection: (case.numerics.packing_projection
                && case.model.stress != StressModel::Mppic) as u32,
            projection_floor: crate::physics::packing::projection_floor((1.0 / s.solids) as f32, 0),
            projection_operator: match case.numerics.packing_projection_operator {
                crate::io::case::ProjectionOperator::Faces => 0,
                crate::io::case::ProjectionOperator::Parcels => {
                    crate::params::PROJECTION_OPERATOR_PARCELS
                }
            },
            friction_coefficient: if case.model.friction {
                case.model.friction_coefficient as f32
            } else {
                0.0
            },
            friction_exponent: case.model.friction_exponent as f32,
            friction_gap_exponent: case.model.friction_gap_exponent as f32,
            friction_onset: case.model.friction_onset as f32,
            padding_2: 0.0,
            padding_3: 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{MAX_PARCELS, MIN_COUNTS_PER_PARCEL};

    #[test]
    fn only_the_face_operator_needs_the_implicit_correction() {
        // The parcel operator holds εmax alone, so explicit packing (mppic's explicit stress, or
        // a KTGF model's explicit limiter) may run beside it; the face operator leaves the
        // scatter's noise to the implicit correction and is refused without it.
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/cases/hernandez_bubbling.toml");
        let load = |operator: &str| {
            let sets = [
                "numerics.packing=explicit".to_string(),
                "numerics.packing_projection=true".to_string(),
                format!("numerics.packing_projection_operator={operator}"),
            ];
            crate::io::case::load_case(std::path::Path::new(path), &sets)
        };
        assert!(load("parcels").is_ok());
        let e = load("faces").unwrap_err().to_string();
        assert!(e.contains("implicit") && e.contains("faces"), "{e}");
    }

    #[test]
    fn the_packing_projection_binds_the_ktgf_models_only() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/cases/hernandez_bubbling.toml");
        let at = |model: &str, on: bool| {
            let operator = if on { "parcels" } else { "faces" };
            let sets = [
                format!("model.stress={model}"),
                format!("numerics.packing_projection={on}"),
                format!("numerics.packing_projection_operator={operator}"),
            ];
            let case = crate::io::case::load_case(std::path::Path::new(path), &sets).unwrap();
            let p = Params::from_case(&case, &crate::solver::case_grid(&case));
            (p.packing_projection, p.packing_velocity_weight)
        };
        // With it the correction keeps none of its u_c; mppic's correction is its stress, so
        // mppic keeps all of it and is not projected.
        assert_eq!(at("ktgf-stress", true), (1, 0.0));
        assert_eq!(at("ktgf-pressure", true), (1, 0.0));
        assert_eq!(at("mppic", true), (0, 1.0));
        assert_eq!(at("ktgf-stress", false), (0, 1.0));
    }

    #[test]
    fn parcel_resolution_follows_the_parcel_count() {
        // One parcel wholly in one cell (weight product 2^30) carries ACCUMULATOR_LIMIT / N counts.
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/cases/hernandez_bubbling_4m.toml"
        );
        let case = crate::io::case::load_case(std::path::Path::new(path), &[]).unwrap();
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
}
