//! Pass 4a, `pressure_assemble` — the Rust half of `pressure_assemble.wgsl` (CPU twin
//! `crate::cpu::pressure_assemble`): right-hand side and diagonal of the pressure equation.

use crate::gpu::{compose, GpuBuffers, GpuContext, Kernel, Shader};

pub const PRESSURE_ASSEMBLE_WGSL: &str = include_str!("pressure_assemble.wgsl");

pub fn shader_source() -> String {
    compose(&[PRESSURE_ASSEMBLE_WGSL])
}

pub struct PressureAssembleKernels {
    pub pressure_assemble: Kernel,
}

impl PressureAssembleKernels {
    pub fn new(ctx: &GpuContext, b: &GpuBuffers) -> Result<PressureAssembleKernels, String> {
        let shader = Shader::new(ctx, "pressure_assemble.wgsl", &shader_source())?;
        Ok(PressureAssembleKernels {
            pressure_assemble: Kernel::new(ctx, &shader, "pressure_assemble", b)?,
        })
    }

    /// One invocation per cell.
    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, b: &GpuBuffers) {
        self.pressure_assemble.dispatch(pass, b.n_cells());
    }
}
