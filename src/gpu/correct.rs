//! Pass 5, `correct` — the Rust half of `shaders/correct.wgsl` (CPU twin
//! `crate::cpu::gas::correct`): face velocities from u* and the new pressure, max gas speed.

use super::{shader_module, GpuBuffers, GpuContext, Kernel};

pub const CORRECT_WGSL: &str = include_str!("../../shaders/correct.wgsl");

pub struct CorrectKernels {
    pub correct: Kernel,
}

impl CorrectKernels {
    pub fn new(ctx: &GpuContext, b: &GpuBuffers) -> Result<CorrectKernels, String> {
        let m = shader_module(ctx, "correct.wgsl", &[CORRECT_WGSL])?;
        Ok(CorrectKernels {
            correct: Kernel::new(
                ctx,
                &m,
                CORRECT_WGSL,
                "correct",
                b,
                &[
                    "solids_fraction",
                    "gas_predicted_x",
                    "gas_predicted_y",
                    "pressure_coef_x",
                    "pressure_coef_y",
                    "pressure",
                    "gas_velocity_x",
                    "gas_velocity_y",
                    "step_stats",
                ],
            )?,
        })
    }

    /// One invocation per face (x-faces, then y-faces).
    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, b: &GpuBuffers) {
        let p = &b.host_params;
        self.correct
            .dispatch(pass, (p.nx + 1) * p.ny + p.nx * (p.ny + 1));
    }
}
