//! Pass 1, `scatter` — the Rust half of `shaders/scatter.wgsl` (CPU twins in
//! `crate::cpu::scatter`): parcels → fixed-point cell sums (deterministic i32 atomics), then the
//! decode into εp, v̄p, β and the drag-weighted parcel velocity, with the max-εp reduction
//! folded into `step_stats`.
//!
//! Entry points: `scatter_clear` (one invocation per accumulator count), `scatter` (one per
//! parcel), `scatter_decode` (one per cell). [`encode_scatter`] records all three in order; the
//! CPU `scatter` (which clears first) corresponds to `scatter_clear` + `scatter`.

use super::{bind_group, compute_pipeline, dispatch_1d, shader_module, GpuBuffers, GpuContext};
use crate::state::ACC_PLANES;

/// Source of `shaders/scatter.wgsl` (composed with common.wgsl at pipeline creation).
pub const SCATTER_WGSL: &str = include_str!("../../shaders/scatter.wgsl");

pub struct ScatterPipelines {
    pub scatter_clear: wgpu::ComputePipeline,
    pub scatter: wgpu::ComputePipeline,
    pub scatter_decode: wgpu::ComputePipeline,
}

impl ScatterPipelines {
    pub fn new(ctx: &GpuContext) -> Result<ScatterPipelines, String> {
        let module = shader_module(ctx, "scatter.wgsl", SCATTER_WGSL)?;
        Ok(ScatterPipelines {
            scatter_clear: compute_pipeline(ctx, &module, "scatter_clear")?,
            scatter: compute_pipeline(ctx, &module, "scatter")?,
            scatter_decode: compute_pipeline(ctx, &module, "scatter_decode")?,
        })
    }
}

/// Bind groups of the three entry points; the binding numbers are those of scatter.wgsl.
pub struct ScatterBindGroups {
    pub scatter_clear: wgpu::BindGroup,
    pub scatter: wgpu::BindGroup,
    pub scatter_decode: wgpu::BindGroup,
}

impl ScatterBindGroups {
    pub fn new(ctx: &GpuContext, p: &ScatterPipelines, b: &GpuBuffers) -> ScatterBindGroups {
        ScatterBindGroups {
            scatter_clear: bind_group(
                ctx,
                &p.scatter_clear,
                "scatter_clear",
                &[(0, &b.params), (5, &b.accumulators)],
            ),
            scatter: bind_group(
                ctx,
                &p.scatter,
                "scatter",
                &[
                    (0, &b.params),
                    (1, &b.parcel_pos),
                    (2, &b.parcel_vel),
                    (3, &b.parcel_drag),
                    (4, &b.parcel_alive),
                    (5, &b.accumulators),
                ],
            ),
            scatter_decode: bind_group(
                ctx,
                &p.scatter_decode,
                "scatter_decode",
                &[
                    (0, &b.params),
                    (5, &b.accumulators),
                    (6, &b.solids_fraction),
                    (7, &b.solids_fraction_prev),
                    (8, &b.solids_velocity),
                    (9, &b.drag_coefficient),
                    (10, &b.drag_velocity),
                    (11, &b.step_stats),
                ],
            ),
        }
    }
}

fn max_per_dim(ctx: &GpuContext) -> u32 {
    ctx.limits.max_compute_workgroups_per_dimension
}

/// Zero the accumulators.
pub fn encode_scatter_clear(
    ctx: &GpuContext,
    pass: &mut wgpu::ComputePass<'_>,
    p: &ScatterPipelines,
    g: &ScatterBindGroups,
    b: &GpuBuffers,
) {
    dispatch_1d(
        pass,
        &p.scatter_clear,
        &g.scatter_clear,
        ACC_PLANES as u32 * b.n_cells(),
        max_per_dim(ctx),
    );
}

/// Add every live parcel into the accumulators (they must have been cleared).
pub fn encode_scatter_accumulate(
    ctx: &GpuContext,
    pass: &mut wgpu::ComputePass<'_>,
    p: &ScatterPipelines,
    g: &ScatterBindGroups,
    b: &GpuBuffers,
) {
    dispatch_1d(
        pass,
        &p.scatter,
        &g.scatter,
        b.n_parcels(),
        max_per_dim(ctx),
    );
}

/// Decode the sums into the cell fields (εp → εp_prev first) and fold max εp into step_stats.
pub fn encode_scatter_decode(
    ctx: &GpuContext,
    pass: &mut wgpu::ComputePass<'_>,
    p: &ScatterPipelines,
    g: &ScatterBindGroups,
    b: &GpuBuffers,
) {
    dispatch_1d(
        pass,
        &p.scatter_decode,
        &g.scatter_decode,
        b.n_cells(),
        max_per_dim(ctx),
    );
}

/// The whole pass: clear, scatter, decode (wgpu orders the dispatches' storage accesses).
pub fn encode_scatter(
    ctx: &GpuContext,
    pass: &mut wgpu::ComputePass<'_>,
    p: &ScatterPipelines,
    g: &ScatterBindGroups,
    b: &GpuBuffers,
) {
    encode_scatter_clear(ctx, pass, p, g, b);
    encode_scatter_accumulate(ctx, pass, p, g, b);
    encode_scatter_decode(ctx, pass, p, g, b);
}
