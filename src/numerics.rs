//! The numerical-method choices the solver and both backends run with, each the value of a
//! `[numerics]` key of the case format (`crate::io::case` reads them under these names and
//! re-exports them), so a backend depends on the method, not on the case file.

use serde::{Deserialize, Serialize};

/// When a CG stops: the relative residual, the iteration cap, and how many iterations run between
/// convergence checks (each a host round trip on the GPU).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CgLimits {
    pub tolerance: f32,
    pub max_iterations: u32,
    pub check_interval: u32,
}

/// Preconditioner of the pressure CG (the `[numerics] cg_preconditioner` key).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Preconditioner {
    /// Diagonal scaling.
    Jacobi,
    /// One multigrid V-cycle (`crate::multigrid`).
    Multigrid,
}

/// How over-packing is prevented (the `[numerics] packing` key).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Packing {
    /// The packing stress (the MP-PIC τ for `mppic`, the limiter for the KTGF models) enters
    /// through an implicit grid solve for the solids fraction and a correction velocity (SPEC
    /// §3.3, after OpenFOAM's `PackingModels::Implicit`); Δt is free of its stiffness.
    Implicit,
    /// The packing stress is differentiated explicitly like the rest of the stress, bounded by
    /// the stress-wave and packing-approach limits on Δt and by `max_stress_acceleration`.
    Explicit,
}

/// The operator of the packing projection (the `[numerics] packing_projection_operator` key).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ProjectionOperator {
    /// −∇·(εp_f ∇φ) on the faces, the push interpolated linearly (`cpu::packing_projection`);
    /// the implicit correction runs beside it.
    Faces,
    /// K assembled from the parcels, consistent with the CIC scatter (`cpu::projection_parcels`,
    /// `src/step/packing_projection/projection_parcels.wgsl`); it holds εmax alone, so the
    /// implicit correction does not run.
    Parcels,
}

/// The `[numerics]` values the step reads each step (`solver::Solver`); the case maps its
/// `[numerics]` table onto them, so the step needs no case to run.
#[derive(Clone, Debug, PartialEq)]
pub struct StepNumerics {
    /// Largest time step (s).
    pub dt_max: f64,
    /// Courant number bounds of the gas, the parcels and the solid-stress wave.
    pub cfl_gas: f64,
    pub cfl_parcel: f64,
    pub cfl_stress: f64,
    /// Bound on Δt ν_max / h² of the explicit solids viscosity (ν = μp/ρp): 0.25 is forward
    /// Euler's limit for the five-point Laplacian in 2D.
    pub viscous_number: f64,
    /// The pressure solve: relative residual tolerance, iteration cap, residual read back
    /// every this many iterations, preconditioner (the packing solves share the last three).
    pub cg_tolerance: f64,
    pub cg_max_iterations: usize,
    pub cg_check_interval: usize,
    pub cg_preconditioner: Preconditioner,
    /// Parcels are reordered by cell every this many steps (0: never).
    pub sort_interval: usize,
    /// Bound on |a_int| (m/s²) with explicit packing.
    pub max_stress_acceleration: f64,
    /// Implicit packing: the correction's tolerance, its repeats at most in a step and the
    /// share of a repeat's u_c kept as velocity.
    pub packing_tolerance: f64,
    pub packing_repeats: usize,
    pub packing_repeat_velocity: f64,
    /// Most passes of the packing projection in a step.
    pub packing_projection_passes: usize,
}

/// The explicit solids viscosity's step bound (s): Δt ≤ `number` h² / ν, with ν = μp/ρp the
/// largest kinematic viscosity (m²/s) and h the smaller cell side (m); none where ν = 0 (no
/// viscous stress).
pub fn viscous_step_bound(number: f64, h: f64, nu: f64) -> f64 {
    if nu > 0.0 {
        number * h * h / nu
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::viscous_step_bound;

    /// 5 mm cells and ν = 0.025 m²/s: h²/ν = 1e-3 s, so the shipped 0.2 allows 2e-4 s.
    #[test]
    fn the_viscous_bound_scales_with_the_cell_area_over_the_viscosity() {
        assert!((viscous_step_bound(0.2, 5e-3, 0.025) - 2e-4).abs() < 1e-12);
        assert!((viscous_step_bound(0.4, 5e-3, 0.025) - 4e-4).abs() < 1e-12);
        assert_eq!(viscous_step_bound(0.2, 5e-3, 0.0), f64::INFINITY);
    }
}
