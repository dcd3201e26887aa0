//! Pass 6b, `packing_projection` — the Rust half of `packing_projection.wgsl` (CPU twin
//! `crate::cpu::packing_projection`): εp*, the excess and the system per cell and face,
//! the solve (the pressure's CG kernels bound to the `projection_*` buffers), then w per face and
//! the move, which adds the moved parcels to the next step's sums. With the parcel operator
//! (`projection_parcels.wgsl`, CPU twin `crate::cpu::projection_parcels`) K from the
//! parcels' block moments, the pressure's CG with K's rows (`projection_parcels_cg.wgsl`), the
//! active set's joins and the move, after the faces' w in the velocities.

use crate::gpu::pressure_solve::PressureSolveKernels;
use crate::gpu::scatter::{ScatterKernels, SCATTER_RUN};
use crate::gpu::{compose, GpuBuffers, GpuContext, Kernel, Renames, Shader};
use crate::params::PROJECTION_OPERATOR_PARCELS;

pub const PACKING_PROJECTION_WGSL: &str = include_str!("packing_projection.wgsl");
pub const PROJECTION_PARCELS_WGSL: &str = include_str!("projection_parcels.wgsl");
pub const PROJECTION_PARCELS_CG_WGSL: &str = include_str!("projection_parcels_cg.wgsl");

/// The projection's system in place of the pressure's, for the CG kernels.
pub const PROJECTION_SYSTEM: Renames = &[
    ("pressure", "projection_potential"),
    ("pressure_rhs", "projection_rhs"),
    ("pressure_diag", "projection_diag"),
    ("pressure_coef_x", "projection_coef_x"),
    ("pressure_coef_y", "projection_coef_y"),
];

/// The parcel operator's system for the CG: λ in place of the pressure.
pub const PARCEL_SYSTEM: Renames = &[
    ("pressure", "projection_lambda"),
    ("pressure_rhs", "projection_rhs"),
    ("pressure_diag", "projection_diag"),
    ("pressure_coef_x", "projection_coef_x"),
    ("pressure_coef_y", "projection_coef_y"),
];

/// packing_projection.wgsl after the sums (i64 pairs where `paired`), scatter_run.wgsl and
/// packing_face.wgsl, then projection_parcels.wgsl.
pub fn shader_source(paired: bool) -> String {
    let [sums, run] = crate::gpu::scatter::sums_sources(paired);
    compose(&[
        sums,
        run,
        crate::gpu::PACKING_FACE_WGSL,
        PACKING_PROJECTION_WGSL,
        PROJECTION_PARCELS_WGSL,
    ])
}

/// The parcel operator's kernels (built with the first pass on it).
pub struct ParcelKernels {
    pub parcel_start: Kernel,
    pub parcel_apply: Kernel,
    pub parcel_moments_clear: Kernel,
    pub parcel_moments: Kernel,
    pub parcel_assemble_first: Kernel,
    pub parcel_assemble_later: Kernel,
    pub parcel_faces: Kernel,
    pub parcel_join: Kernel,
    pub parcel_keep_first: Kernel,
    pub parcel_move: Kernel,
    /// The pressure's CG with K's start and operator, preconditioned by a V-cycle of
    /// `parcel_faces`' five-point system.
    pub solve: PressureSolveKernels,
}

pub struct PackingProjectionKernels {
    pub projection_excess: Kernel,
    pub projection_assemble: Kernel,
    pub projection_velocity: Kernel,
    pub projection_apply: Kernel,
    pub projection_move: Kernel,
    /// The CG on the projection's system.
    pub solve: PressureSolveKernels,
    /// Built when the parameters ask for the parcel operator.
    pub parcels: Option<ParcelKernels>,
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
            parcels: if b.host_params.projection_operator == PROJECTION_OPERATOR_PARCELS {
                Some(ParcelKernels {
                    parcel_start: kernel("parcel_start")?,
                    parcel_apply: kernel("parcel_apply")?,
                    parcel_moments_clear: kernel("parcel_moments_clear")?,
                    parcel_moments: kernel("parcel_moments")?,
                    parcel_assemble_first: kernel("parcel_assemble_first")?,
                    parcel_assemble_later: kernel("parcel_assemble_later")?,
                    parcel_faces: kernel("parcel_faces")?,
                    parcel_join: kernel("parcel_join")?,
                    parcel_keep_first: kernel("parcel_keep_first")?,
                    parcel_move: kernel("parcel_move")?,
                    solve: PressureSolveKernels::with_operator(
                        ctx,
                        b,
                        PARCEL_SYSTEM,
                        PROJECTION_PARCELS_CG_WGSL,
                        ("parcel_cg_start", "parcel_cg_apply"),
                    )?,
                })
            } else {
                None
            },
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

impl ParcelKernels {
    /// A pass up to the solve: the start velocities (first pass) or the last push added and the
    /// sums refilled (later), the moments, εp* and the excess, K, D and λ's start.
    pub fn encode_assemble(
        &self,
        pass: &mut wgpu::ComputePass<'_>,
        b: &GpuBuffers,
        scatter: &ScatterKernels,
        excess: &Kernel,
        first: bool,
    ) {
        let p = &b.host_params;
        let runs = b.n_parcels().div_ceil(SCATTER_RUN);
        if first {
            self.parcel_start.dispatch(pass, b.n_parcels());
        } else {
            scatter.encode_clear(pass, b);
            self.parcel_apply.dispatch(pass, runs);
        }
        let blocks = (p.nx + 1) * (p.ny + 1);
        self.parcel_moments_clear.dispatch(
            pass,
            crate::physics::packing::PROJECTION_MOMENT_PLANES as u32 * blocks,
        );
        self.parcel_moments.dispatch(pass, runs);
        excess.dispatch(pass, b.n_cells());
        let assemble = if first {
            &self.parcel_assemble_first
        } else {
            &self.parcel_assemble_later
        };
        assemble.dispatch(pass, b.n_cells());
        self.encode_faces(pass, b);
    }

    /// The preconditioner's five-point system on D (after the assembly and after joins).
    pub fn encode_faces(&self, pass: &mut wgpu::ComputePass<'_>, b: &GpuBuffers) {
        let p = &b.host_params;
        let faces = (p.nx + 1) * p.ny + p.nx * (p.ny + 1);
        self.parcel_faces.dispatch(pass, faces + b.n_cells());
    }

    /// After a round's solve: the joins (the host clears and reads `projection_joined`).
    pub fn encode_join(&self, pass: &mut wgpu::ComputePass<'_>, b: &GpuBuffers) {
        self.parcel_join.dispatch(pass, b.n_cells());
    }

    /// After the first pass's rounds: its λ, the next step's start.
    pub fn encode_keep_first(&self, pass: &mut wgpu::ComputePass<'_>, b: &GpuBuffers) {
        self.parcel_keep_first.dispatch(pass, b.n_cells());
    }

    /// After the last pass: the sums cleared, every parcel moved and added again.
    pub fn encode_move(
        &self,
        pass: &mut wgpu::ComputePass<'_>,
        b: &GpuBuffers,
        scatter: &ScatterKernels,
    ) {
        scatter.encode_clear(pass, b);
        self.parcel_move
            .dispatch(pass, b.n_parcels().div_ceil(SCATTER_RUN));
    }
}
