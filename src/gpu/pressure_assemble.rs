//! Pass 4a, `pressure_assemble` — the Rust half of `shaders/pressure_assemble.wgsl` (CPU twin
//! `crate::cpu::gas::pressure_assemble`): right-hand side and diagonal of the pressure equation.

use super::{shader_module, GpuBuffers, GpuContext, Kernel};

pub const PRESSURE_ASSEMBLE_WGSL: &str = include_str!("../../shaders/pressure_assemble.wgsl");

pub struct PressureAssembleKernels {
    pub pressure_assemble: Kernel,
}

impl PressureAssembleKernels {
    pub fn new(ctx: &GpuContext, b: &GpuBuffers) -> Result<PressureAssembleKernels, String> {
        let m = shader_module(ctx, "pressure_assemble.wgsl", &[PRESSURE_ASSEMBLE_WGSL])?;
        Ok(PressureAssembleKernels {
            pressure_assemble: Kernel::new(
                ctx,
                &m,
                PRESSURE_ASSEMBLE_WGSL,
                "pressure_assemble",
                b,
                &[
                    "solids_fraction",
                    "solids_fraction_prev",
                    "gas_predicted_x",
                    "gas_predicted_y",
                    "pressure_coef_x",
                    "pressure_coef_y",
                    "pressure_rhs",
                    "pressure_diag",
                ],
            )?,
        })
    }

    /// One invocation per cell.
    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, b: &GpuBuffers) {
        self.pressure_assemble.dispatch(pass, b.n_cells());
    }
}
