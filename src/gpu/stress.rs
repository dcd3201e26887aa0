//! Pass 2, `stress` — the Rust half of `shaders/stress.wgsl` (CPU twins in `crate::cpu::stress`):
//! `stress_cells` (Θ, isotropic stress, εpμp, εpλp per cell, and the Δt reductions),
//! `stress_shear` (ktgf-stress only: per-cell shear divergence with Johnson–Jackson walls) and
//! `stress_faces` (a_int on every face).

use super::{shader_module, GpuBuffers, GpuContext, Kernel, CLOSURES_WGSL};
use crate::params::STRESS_KTGF_STRESS;

pub const STRESS_WGSL: &str = include_str!("../../shaders/stress.wgsl");

pub struct StressKernels {
    pub stress_cells: Kernel,
    pub stress_shear: Kernel,
    pub stress_faces: Kernel,
}

impl StressKernels {
    pub fn new(ctx: &GpuContext, b: &GpuBuffers) -> Result<StressKernels, String> {
        let m = shader_module(ctx, "stress.wgsl", &[CLOSURES_WGSL, STRESS_WGSL])?;
        let k = |entry, names: &[&str]| Kernel::new(ctx, &m, STRESS_WGSL, entry, b, names);
        Ok(StressKernels {
            stress_cells: k(
                "stress_cells",
                &[
                    "solids_fraction",
                    "solids_fraction_prev",
                    "solids_velocity",
                    "drag_coefficient",
                    "granular_temperature",
                    "isotropic_solid_stress",
                    "solids_shear_viscosity",
                    "solids_bulk_viscosity",
                    "step_stats",
                    "solids_viscous_stress",
                ],
            )?,
            stress_shear: k(
                "stress_shear",
                &[
                    "solids_fraction",
                    "solids_velocity",
                    "granular_temperature",
                    "solids_viscous_stress",
                    "shear_divergence",
                ],
            )?,
            stress_faces: k(
                "stress_faces",
                &[
                    "solids_fraction",
                    "isotropic_solid_stress",
                    "solids_viscous_stress",
                    "shear_divergence",
                    "stress_accel_x",
                    "stress_accel_y",
                ],
            )?,
        })
    }

    /// The whole pass; the shear stage is skipped unless the model has viscous stress.
    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, b: &GpuBuffers) {
        let p = &b.host_params;
        let cells = b.n_cells();
        self.stress_cells.dispatch(pass, cells);
        if p.stress_model == STRESS_KTGF_STRESS {
            self.stress_shear.dispatch(pass, cells);
        }
        let faces = (p.nx + 1) * p.ny + p.nx * (p.ny + 1);
        self.stress_faces.dispatch(pass, faces);
    }
}
