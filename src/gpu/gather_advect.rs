//! Pass 6, `gather_advect` — the Rust half of `shaders/gather_advect.wgsl` (CPU twin
//! `crate::cpu::gather_advect::gather_advect`): one invocation per parcel.

use super::{shader_module, GpuBuffers, GpuContext, Kernel, CLOSURES_WGSL};

pub const GATHER_ADVECT_WGSL: &str = include_str!("../../shaders/gather_advect.wgsl");

pub struct GatherAdvectKernels {
    pub gather_advect: Kernel,
}

impl GatherAdvectKernels {
    pub fn new(ctx: &GpuContext, b: &GpuBuffers) -> Result<GatherAdvectKernels, String> {
        let m = shader_module(
            ctx,
            "gather_advect.wgsl",
            &[CLOSURES_WGSL, GATHER_ADVECT_WGSL],
        )?;
        Ok(GatherAdvectKernels {
            gather_advect: Kernel::new(
                ctx,
                &m,
                GATHER_ADVECT_WGSL,
                "gather_advect",
                b,
                &[
                    "parcel_pos",
                    "parcel_vel",
                    "parcel_drag",
                    "parcel_alive",
                    "solids_fraction",
                    "gas_velocity_x",
                    "gas_velocity_y",
                    "pressure",
                    "stress_accel_x",
                    "stress_accel_y",
                    "step_stats",
                ],
            )?,
        })
    }

    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, b: &GpuBuffers) {
        self.gather_advect.dispatch(pass, b.n_parcels());
    }
}
