//! Pass 1, `scatter` — the Rust half of `shaders/scatter.wgsl` (CPU twins in
//! `crate::cpu::scatter`): parcels → fixed-point cell sums (deterministic i32 atomics), then the
//! decode into εp, v̄p, β and the drag-weighted parcel velocity, with the max-εp reduction
//! folded into `step_stats`.
//!
//! Entry points: `scatter_clear` (one invocation per accumulator count), `scatter` (one per
//! [`SCATTER_RUN`] consecutive parcels, summing runs of parcels with the same target cells
//! privately before the atomics), `scatter_decode` (one per cell). The CPU `scatter` (which clears first) corresponds to
//! `scatter_clear` + `scatter`.

use super::{shader_module, GpuBuffers, GpuContext, Kernel};
use crate::state::ACC_PLANES;

/// Source of `shaders/scatter.wgsl` (composed with common.wgsl at pipeline creation).
pub const SCATTER_WGSL: &str = include_str!("../../shaders/scatter.wgsl");

/// Parcels per `scatter` invocation (prepended to scatter.wgsl as `SCATTER_RUN`).
pub const SCATTER_RUN: u32 = 32;

pub struct ScatterKernels {
    pub scatter_clear: Kernel,
    pub scatter: Kernel,
    pub scatter_decode: Kernel,
}

impl ScatterKernels {
    pub fn new(ctx: &GpuContext, b: &GpuBuffers) -> Result<ScatterKernels, String> {
        // The run length is defined here once and prepended for the shader.
        let run = format!("const SCATTER_RUN: u32 = {SCATTER_RUN}u;\n");
        let m = shader_module(ctx, "scatter.wgsl", &[&run, SCATTER_WGSL])?;
        let k = |entry, names: &[&str]| Kernel::new(ctx, &m, SCATTER_WGSL, entry, b, names);
        Ok(ScatterKernels {
            scatter_clear: k("scatter_clear", &["accumulators"])?,
            scatter: k(
                "scatter",
                &[
                    "parcel_pos",
                    "parcel_vel",
                    "parcel_drag",
                    "parcel_alive",
                    "accumulators",
                ],
            )?,
            scatter_decode: k(
                "scatter_decode",
                &[
                    "accumulators",
                    "solids_fraction",
                    "solids_fraction_prev",
                    "solids_velocity",
                    "drag_coefficient",
                    "drag_velocity",
                    "step_stats",
                ],
            )?,
        })
    }

    /// Zero the accumulators and add every live parcel into them.
    pub fn encode_accumulate(&self, pass: &mut wgpu::ComputePass<'_>, b: &GpuBuffers) {
        self.scatter_clear
            .dispatch(pass, ACC_PLANES as u32 * b.n_cells());
        self.scatter
            .dispatch(pass, b.n_parcels().div_ceil(SCATTER_RUN));
    }

    /// The whole pass: clear, scatter, decode (wgpu orders the dispatches' storage accesses).
    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, b: &GpuBuffers) {
        self.encode_accumulate(pass, b);
        self.scatter_decode.dispatch(pass, b.n_cells());
    }
}
