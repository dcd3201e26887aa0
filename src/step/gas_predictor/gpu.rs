//! Pass 3, `gas_predictor` — the Rust half of `gas_predictor.wgsl` (CPU twin
//! `crate::cpu::gas_predictor`): u*, v* and K = εg² Δt_eff on every face.

use crate::gpu::{compose, GpuBuffers, GpuContext, Kernel, Shader};

pub const GAS_PREDICTOR_WGSL: &str = include_str!("gas_predictor.wgsl");

pub fn shader_source() -> String {
    compose(&[GAS_PREDICTOR_WGSL])
}

pub struct GasPredictorKernels {
    pub gas_predictor: Kernel,
}

impl GasPredictorKernels {
    pub fn new(ctx: &GpuContext, b: &GpuBuffers) -> Result<GasPredictorKernels, String> {
        let shader = Shader::new(ctx, "gas_predictor.wgsl", &shader_source())?;
        Ok(GasPredictorKernels {
            gas_predictor: Kernel::new(ctx, &shader, "gas_predictor", b)?,
        })
    }

    /// One invocation per face (x-faces, then y-faces).
    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, b: &GpuBuffers) {
        let p = &b.host_params;
        self.gas_predictor
            .dispatch(pass, (p.nx + 1) * p.ny + p.nx * (p.ny + 1));
    }
}
