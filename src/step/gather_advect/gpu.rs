//! Pass 6, `gather_advect` — the Rust half of `gather_advect.wgsl` (CPU twin
//! `crate::cpu::gather_advect::gather_advect`): `gather_prepare` packs the face values, then one
//! invocation per [`SCATTER_RUN`] parcels, which also adds the moved parcels to the scatter's
//! sums for the next step (cleared first with `scatter_clear`).

use crate::gpu::scatter::{ScatterKernels, SCATTER_RUN};
use crate::gpu::stress::DISPATCH_GATHER;
use crate::gpu::{
    compose, GpuBuffers, GpuContext, Kernel, Shader, CLOSURES_WGSL, PRESSURE_GRADIENT_WGSL,
};

pub const GATHER_ADVECT_WGSL: &str = include_str!("gather_advect.wgsl");

/// gather_advect.wgsl after the closures, the face pressure gradients, the sums (i64 pairs
/// where `paired`) and scatter_run.wgsl.
pub fn shader_source(paired: bool) -> String {
    let [sums, run] = crate::gpu::scatter::sums_sources(paired);
    compose(&[
        CLOSURES_WGSL,
        PRESSURE_GRADIENT_WGSL,
        sums,
        run,
        GATHER_ADVECT_WGSL,
    ])
}

pub struct GatherAdvectKernels {
    pub gather_rows_bound: Kernel,
    pub gather_prepare: Kernel,
    pub gather_advect: Kernel,
}

impl GatherAdvectKernels {
    pub fn new(ctx: &GpuContext, b: &GpuBuffers) -> Result<GatherAdvectKernels, String> {
        let shader = Shader::new(
            ctx,
            "gather_advect.wgsl",
            &shader_source(b.paired_accumulators),
        )?;
        Ok(GatherAdvectKernels {
            gather_rows_bound: Kernel::new(ctx, &shader, "gather_rows_bound", b)?,
            gather_prepare: Kernel::new(ctx, &shader, "gather_prepare", b)?,
            gather_advect: Kernel::new(ctx, &shader, "gather_advect", b)?,
        })
    }

    /// `gather_prepare`, then the parcels. With `skip_rows`, `gather_prepare` covers only the
    /// rows `gather_rows_bound` finds (those a parcel's stencil can touch), through an indirect
    /// dispatch; without, the whole grid (and `ROWS_GATHER` must hold ny + 1, see
    /// `GpuBackend::set_skips`).
    pub fn encode(
        &self,
        pass: &mut wgpu::ComputePass<'_>,
        b: &GpuBuffers,
        skip_rows: bool,
        scatter: &ScatterKernels,
    ) {
        let p = &b.host_params;
        scatter.encode_clear(pass, b);
        if skip_rows {
            self.gather_rows_bound.dispatch_groups(pass, 1, 1);
            self.gather_prepare.dispatch_indirect(
                pass,
                b.buffer("stress_dispatch"),
                DISPATCH_GATHER as u64 * 4,
            );
        } else {
            self.gather_prepare
                .dispatch(pass, (p.nx + 1) * p.ny + p.nx * (p.ny + 1) + p.nx * p.ny);
        }
        self.gather_advect
            .dispatch(pass, b.n_parcels().div_ceil(SCATTER_RUN));
    }
}
