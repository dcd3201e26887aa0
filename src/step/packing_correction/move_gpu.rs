//! Pass 1c, `packing_move` — the Rust half of `packing_move.wgsl` (CPU twins
//! `crate::cpu::packing_correction::packing_move`, then `crate::cpu::scatter`): every parcel
//! moved by the packing correction's u_c and scattered again in one pass over the parcels, with
//! the scatter's own clear and decode around it.

use crate::gpu::scatter::{ScatterKernels, SCATTER_RUN};
use crate::gpu::{compose, GpuBuffers, GpuContext, Kernel, Shader};

pub const PACKING_MOVE_WGSL: &str = include_str!("packing_move.wgsl");

/// scatter.wgsl (with the i64-pair or the i32 sums), packing_face.wgsl and packing_move.wgsl.
pub fn shader_source(paired: bool) -> String {
    let [sums, run] = crate::gpu::scatter::sums_sources(paired);
    compose(&[
        sums,
        run,
        crate::gpu::scatter::SCATTER_WGSL,
        crate::gpu::PACKING_FACE_WGSL,
        PACKING_MOVE_WGSL,
    ])
}

pub struct PackingMoveKernels {
    pub packing_move: Kernel,
}

impl PackingMoveKernels {
    pub fn new(ctx: &GpuContext, b: &GpuBuffers) -> Result<PackingMoveKernels, String> {
        let shader = Shader::new(
            ctx,
            "scatter.wgsl + packing_move.wgsl",
            &shader_source(b.paired_accumulators),
        )?;
        Ok(PackingMoveKernels {
            packing_move: Kernel::new(ctx, &shader, "packing_move", b)?,
        })
    }

    /// The move and its sums: one invocation per [`SCATTER_RUN`] parcels.
    pub fn encode_move(&self, pass: &mut wgpu::ComputePass<'_>, b: &GpuBuffers) {
        self.packing_move
            .dispatch(pass, b.n_parcels().div_ceil(SCATTER_RUN));
    }

    /// The whole pass after `packing_velocity`: clear the sums, move and add every live parcel,
    /// decode (as `ScatterKernels::encode`, with the move in place of `scatter`).
    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, b: &GpuBuffers, s: &ScatterKernels) {
        s.encode_clear(pass, b);
        self.encode_move(pass, b);
        s.scatter_decode.dispatch(pass, b.n_cells());
    }
}
