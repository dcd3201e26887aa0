//! Pass 6, `gather_advect` — the Rust half of `shaders/gather_advect.wgsl` (CPU twin
//! `crate::cpu::gather_advect::gather_advect`): `gather_prepare` packs the face values, then one
//! invocation per [`GATHER_RUN`] parcels.

use super::{shader_module, GpuBuffers, GpuContext, Kernel, CLOSURES_WGSL};

pub const GATHER_ADVECT_WGSL: &str = include_str!("../../shaders/gather_advect.wgsl");

/// Parcels per `gather_advect` invocation (prepended to gather_advect.wgsl as `GATHER_RUN`).
pub const GATHER_RUN: u32 = 16;

pub struct GatherAdvectKernels {
    pub gather_prepare: Kernel,
    pub gather_advect: Kernel,
}

impl GatherAdvectKernels {
    pub fn new(ctx: &GpuContext, b: &GpuBuffers) -> Result<GatherAdvectKernels, String> {
        // The run length is defined here once and prepended for the shader.
        let run = format!("const GATHER_RUN: u32 = {GATHER_RUN}u;\n");
        let m = shader_module(
            ctx,
            "gather_advect.wgsl",
            &[&run, CLOSURES_WGSL, GATHER_ADVECT_WGSL],
        )?;
        Ok(GatherAdvectKernels {
            gather_prepare: Kernel::new(
                ctx,
                &m,
                GATHER_ADVECT_WGSL,
                "gather_prepare",
                b,
                &[
                    "gas_velocity_x",
                    "gas_velocity_y",
                    "pressure",
                    "stress_accel_x",
                    "stress_accel_y",
                    "gather_face_x_out",
                    "gather_face_y_out",
                    "solids_fraction",
                    "gather_solids_pair_out",
                ],
            )?,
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
                    "gather_solids_pair",
                    "gather_face_x",
                    "gather_face_y",
                    "step_stats",
                ],
            )?,
        })
    }

    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, b: &GpuBuffers) {
        let p = &b.host_params;
        self.gather_prepare
            .dispatch(pass, (p.nx + 1) * p.ny + p.nx * (p.ny + 1) + p.nx * p.ny);
        // Workgroup w owns parcels [w WG RUN, (w+1) WG RUN): ceil(n/RUN) invocations cover all.
        self.gather_advect
            .dispatch(pass, b.n_parcels().div_ceil(GATHER_RUN));
    }
}
