//! The simulation state as structure-of-arrays `f32` buffers, shared by both backends
//! (SPEC §3.4). Names and units are the contract between the CPU passes and the WGSL kernels.

use crate::grid::Grid;

/// Parcels. Index p is the same parcel in every buffer.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Parcels {
    /// Position (m).
    pub pos: Vec<[f32; 2]>,
    /// Velocity (m/s).
    pub vel: Vec<[f32; 2]>,
    /// β/εp at the parcel from the last gather (kg/m³/s); the next scatter sums it for the gas.
    pub drag: Vec<f32>,
    /// 1 while the parcel is in the domain, 0 once it left through the outlet.
    pub alive: Vec<u32>,
}

impl Parcels {
    pub fn len(&self) -> usize {
        self.pos.len()
    }
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }
    pub fn alive_count(&self) -> usize {
        self.alive.iter().filter(|&&a| a != 0).count()
    }
}

/// Planes of the fixed-point scatter accumulator buffer (one i32 plane of n_cells each).
pub const ACC_SOLIDS: usize = 0;
pub const ACC_MOMENTUM_X: usize = 1;
pub const ACC_MOMENTUM_Y: usize = 2;
pub const ACC_DRAG: usize = 3;
pub const ACC_DRAG_MOMENTUM_X: usize = 4;
pub const ACC_DRAG_MOMENTUM_Y: usize = 5;
pub const ACC_PLANES: usize = 6;

/// Grid fields. Cell fields have n_cells entries, x-face fields n_xfaces, y-face fields n_yfaces.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Fields {
    /// Fixed-point scatter sums, ACC_PLANES planes of n_cells.
    pub accumulators: Vec<i32>,
    // cell centres
    /// εp this step.
    pub solids_fraction: Vec<f32>,
    /// εp of the previous step (for ∂εg/∂t).
    pub solids_fraction_prev: Vec<f32>,
    /// Cell-averaged solids velocity v̄p (m/s).
    pub solids_velocity: Vec<[f32; 2]>,
    /// Interphase momentum-exchange coefficient β (kg/m³/s).
    pub drag_coefficient: Vec<f32>,
    /// Drag-weighted parcel velocity Σβv/Σβ (m/s): what the gas is dragged towards.
    pub drag_velocity: Vec<[f32; 2]>,
    /// Granular temperature Θ (m²/s²); zero for `mppic`.
    pub granular_temperature: Vec<f32>,
    /// Isotropic solid stress: KTGF p_p plus the packing limiter, or the MP-PIC τ (Pa).
    pub isotropic_solid_stress: Vec<f32>,
    /// εp μp (Pa s), zero unless `ktgf-stress`.
    pub solids_shear_viscosity: Vec<f32>,
    /// εp λp (Pa s), zero unless `ktgf-stress`.
    pub solids_bulk_viscosity: Vec<f32>,
    /// Gas pressure p (Pa), outlet at 0.
    pub pressure: Vec<f32>,
    /// Right-hand side of the pressure equation.
    pub pressure_rhs: Vec<f32>,
    /// Diagonal of the pressure matrix.
    pub pressure_diag: Vec<f32>,
    // x-faces
    /// Gas x-velocity (m/s).
    pub gas_velocity_x: Vec<f32>,
    /// Predicted gas x-velocity u* (m/s).
    pub gas_predicted_x: Vec<f32>,
    /// Pressure-equation coefficient εg² Δt_eff at x-faces (s m³/kg).
    pub pressure_coef_x: Vec<f32>,
    /// Solid-stress acceleration a_int,x at x-faces (m/s²).
    pub stress_accel_x: Vec<f32>,
    // y-faces
    pub gas_velocity_y: Vec<f32>,
    pub gas_predicted_y: Vec<f32>,
    pub pressure_coef_y: Vec<f32>,
    pub stress_accel_y: Vec<f32>,
}

impl Fields {
    pub fn new(g: &Grid) -> Fields {
        let (c, x, y) = (g.n_cells(), g.n_xfaces(), g.n_yfaces());
        Fields {
            accumulators: vec![0; ACC_PLANES * c],
            solids_fraction: vec![0.0; c],
            solids_fraction_prev: vec![0.0; c],
            solids_velocity: vec![[0.0; 2]; c],
            drag_coefficient: vec![0.0; c],
            drag_velocity: vec![[0.0; 2]; c],
            granular_temperature: vec![0.0; c],
            isotropic_solid_stress: vec![0.0; c],
            solids_shear_viscosity: vec![0.0; c],
            solids_bulk_viscosity: vec![0.0; c],
            pressure: vec![0.0; c],
            pressure_rhs: vec![0.0; c],
            pressure_diag: vec![0.0; c],
            gas_velocity_x: vec![0.0; x],
            gas_predicted_x: vec![0.0; x],
            pressure_coef_x: vec![0.0; x],
            stress_accel_x: vec![0.0; x],
            gas_velocity_y: vec![0.0; y],
            gas_predicted_y: vec![0.0; y],
            pressure_coef_y: vec![0.0; y],
            stress_accel_y: vec![0.0; y],
        }
    }
}

/// Per-step reductions every backend reports after a step (what the host needs for Δt and
/// bound checks; the GPU computes them with atomics so only these few numbers come back).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepStats {
    /// Largest cell εp after the scatter.
    pub max_solids_fraction: f32,
    /// Largest |ug| over faces after the correction (m/s).
    pub max_gas_speed: f32,
    /// Largest parcel speed after advection (m/s).
    pub max_parcel_speed: f32,
    /// Largest solid-stress wave speed √(∂P/∂εp / ρp) (m/s).
    pub max_stress_wave_speed: f32,
    /// Largest solids kinematic viscosity μp/ρp (m²/s).
    pub max_solids_viscosity: f32,
    /// Largest rate at which a cell approaches the packing limit, relative to its distance from
    /// it: max(0, Δεp/Δt) / (εmax − εp) over the last step (1/s). Bounds Δt so no cell can jump
    /// past εmax in one step.
    pub max_packing_rate: f32,
    /// Parcels removed through the outlet in this step.
    pub parcels_removed: u32,
    /// Parcels whose speed was capped at `max_parcel_speed` in this step.
    pub parcels_speed_capped: u32,
    /// 1 if a non-finite value was met.
    pub non_finite: u32,
}

/// Convergence of one pressure solve.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CgReport {
    pub iterations: u32,
    /// ‖r‖/‖b‖ at exit.
    pub relative_residual: f32,
    pub converged: bool,
}
