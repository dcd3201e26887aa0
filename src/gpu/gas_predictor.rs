//! Pass 3, `gas_predictor` — the Rust half of `shaders/gas_predictor.wgsl` (CPU twin
//! `crate::cpu::gas::gas_predictor`): u*, v* and K = εg² Δt_eff on every face.

use super::{shader_module, GpuBuffers, GpuContext, Kernel};

pub const GAS_PREDICTOR_WGSL: &str = include_str!("../../shaders/gas_predictor.wgsl");

pub struct GasPredictorKernels {
    pub gas_predictor: Kernel,
}

impl GasPredictorKernels {
    pub fn new(ctx: &GpuContext, b: &GpuBuffers) -> Result<GasPredictorKernels, String> {
        let m = shader_module(ctx, "gas_predictor.wgsl", &[GAS_PREDICTOR_WGSL])?;
        Ok(GasPredictorKernels {
            gas_predictor: Kernel::new(
                ctx,
                &m,
                GAS_PREDICTOR_WGSL,
                "gas_predictor",
                b,
                &[
                    "solids_fraction",
                    "drag_coefficient",
                    "drag_velocity",
                    "gas_velocity_x",
                    "gas_velocity_y",
                    "gas_predicted_x",
                    "gas_predicted_y",
                    "pressure_coef_x",
                    "pressure_coef_y",
                ],
            )?,
        })
    }

    /// One invocation per face (x-faces, then y-faces).
    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, b: &GpuBuffers) {
        let p = &b.host_params;
        self.gas_predictor
            .dispatch(pass, (p.nx + 1) * p.ny + p.nx * (p.ny + 1));
    }
}
