//! Pass 6b, `packing_projection` — the Rust half of `shaders/packing_projection.wgsl` (CPU twin
//! `crate::cpu::packing_projection`): εp*, the excess and the system per cell and face,
//! the solve (the pressure's CG kernels bound to the `projection_*` buffers), then w per face and
//! the move, which adds the moved parcels to the next step's sums.

use super::pressure_solve::PressureSolveKernels;
use super::scatter::{ScatterKernels, SCATTER_RUN};
use super::{compose, GpuBuffers, GpuContext, Kernel, Renames, Shader};

pub const PACKING_PROJECTION_WGSL: &str = include_str!("../../shaders/packing_projection.wgsl");

/// The projection's system in place of the pressure's, for the CG kernels.
pub const PROJECTION_SYSTEM: Renames = &[
    ("pressure", "projection_potential"),
    ("pressure_rhs", "projection_rhs"),
    ("pressure_diag", "projection_diag"),
    ("pressure_coef_x", "projection_coef_x"),
    ("pressure_coef_y", "projection_coef_y"),
];

/// packing_projection.wgsl after the sums (i64 pairs where `paired`), scatter_run.wgsl and
/// packing_face.wgsl.
pub fn shader_source(paired: bool) -> String {
    let [sums, run] = super::scatter::sums_sources(paired);
    compose(&[sums, run, super::PACKING_FACE_WGSL, PACKING_PROJECTION_WGSL])
}

pub struct PackingProjectionKernels {
    pub projection_excess: Kernel,
    pub projection_assemble: Kernel,
    pub projection_velocity: Kernel,
    pub projection_apply: Kernel,
    pub projection_move: Kernel,
    /// The CG on the projection's system.
    pub solve: PressureSolveKernels,
}

impl PackingProjectionKernels {
    pub fn new(ctx: &GpuContext, b: &GpuBuffers) -> Result<PackingProjectionKernels, String> {
        let shader = Shader::new(
            ctx,
            "packing_projection.wgsl",
            &shader_source(b.paired_accumulators),
        )?;
        let kernel = |entry| Kernel::new(ctx, &shader, entry, b);
        Ok(PackingProjectionKernels {
            projection_excess: kernel("projection_excess")?,
            projection_assemble: kernel("projection_assemble")?,
            projection_velocity: kernel("projection_velocity")?,
            projection_apply: kernel("projection_apply")?,
            projection_move: kernel("projection_move")?,
            solve: PressureSolveKernels::renamed(ctx, b, PROJECTION_SYSTEM)?,
        })
    }

    /// Before the solve: εp* and the excess from the sums `gather_advect` left, the system.
    pub fn encode_assemble(&self, pass: &mut wgpu::ComputePass<'_>, b: &GpuBuffers) {
        let p = &b.host_params;
        let faces = (p.nx + 1) * p.ny + p.nx * (p.ny + 1);
        self.projection_excess.dispatch(pass, b.n_cells());
        self.projection_assemble.dispatch(pass, faces + b.n_cells());
    }

    /// After a solve: w per face.
    pub fn encode_velocity(&self, pass: &mut wgpu::ComputePass<'_>, b: &GpuBuffers) {
        let p = &b.host_params;
        self.projection_velocity
            .dispatch(pass, (p.nx + 1) * p.ny + p.nx * (p.ny + 1));
    }

    /// Between passes: the sums cleared, w added to every velocity and the parcels added where
    /// the move would leave them.
    pub fn encode_apply(
        &self,
        pass: &mut wgpu::ComputePass<'_>,
        b: &GpuBuffers,
        scatter: &ScatterKernels,
    ) {
        scatter.encode_clear(pass, b);
        self.projection_apply
            .dispatch(pass, b.n_parcels().div_ceil(SCATTER_RUN));
    }

    /// After the last pass: the sums cleared, every parcel moved and added again.
    pub fn encode_move(
        &self,
        pass: &mut wgpu::ComputePass<'_>,
        b: &GpuBuffers,
        scatter: &ScatterKernels,
    ) {
        scatter.encode_clear(pass, b);
        self.projection_move
            .dispatch(pass, b.n_parcels().div_ceil(SCATTER_RUN));
    }
}
