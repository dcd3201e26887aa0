//! Pass 5, `correct` — the Rust half of `correct.wgsl` (CPU twin
//! `crate::cpu::correct`): face velocities from u* and the new pressure, max gas speed.

use crate::gpu::{compose, GpuBuffers, GpuContext, Kernel, Shader, PRESSURE_GRADIENT_WGSL};

pub const CORRECT_WGSL: &str = include_str!("correct.wgsl");

pub fn shader_source() -> String {
    compose(&[PRESSURE_GRADIENT_WGSL, CORRECT_WGSL])
}

pub struct CorrectKernels {
    pub correct: Kernel,
}

impl CorrectKernels {
    pub fn new(ctx: &GpuContext, b: &GpuBuffers) -> Result<CorrectKernels, String> {
        let shader = Shader::new(ctx, "correct.wgsl", &shader_source())?;
        Ok(CorrectKernels {
            correct: Kernel::new(ctx, &shader, "correct", b)?,
        })
    }

    /// One invocation per face (x-faces, then y-faces).
    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, b: &GpuBuffers) {
        let p = &b.host_params;
        self.correct
            .dispatch(pass, (p.nx + 1) * p.ny + p.nx * (p.ny + 1));
    }
}
