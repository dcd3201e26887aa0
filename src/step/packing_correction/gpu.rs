//! Pass 1b/1c, `packing_correction` — the Rust half of `packing_correction.wgsl` (CPU
//! twins `crate::cpu::packing_correction`): `packing_assemble` (the system, per cell), the solve
//! (the pressure's CG kernels bound to the `packing_*` buffers) and `packing_velocity` (u_c per
//! face); the parcels' move is `crate::gpu::packing_move`.

use crate::gpu::pressure_solve::PressureSolveKernels;
use crate::gpu::{compose, GpuBuffers, GpuContext, Kernel, Renames, Shader, CLOSURES_WGSL};

pub const PACKING_CORRECTION_WGSL: &str = include_str!("packing_correction.wgsl");

/// The packing system in place of the pressure's, for the CG kernels.
pub const PACKING_SYSTEM: Renames = &[
    ("pressure", "packing_fraction"),
    ("pressure_rhs", "packing_rhs"),
    ("pressure_diag", "packing_diag"),
    ("pressure_coef_x", "packing_coef_x"),
    ("pressure_coef_y", "packing_coef_y"),
];

pub fn shader_source() -> String {
    compose(&[CLOSURES_WGSL, PACKING_CORRECTION_WGSL])
}

pub struct PackingCorrectionKernels {
    pub packing_assemble: Kernel,
    pub packing_velocity: Kernel,
    /// The CG on the packing system.
    pub solve: PressureSolveKernels,
}

impl PackingCorrectionKernels {
    pub fn new(ctx: &GpuContext, b: &GpuBuffers) -> Result<PackingCorrectionKernels, String> {
        let shader = Shader::new(ctx, "packing_correction.wgsl", &shader_source())?;
        Ok(PackingCorrectionKernels {
            packing_assemble: Kernel::new(ctx, &shader, "packing_assemble", b)?,
            packing_velocity: Kernel::new(ctx, &shader, "packing_velocity", b)?,
            solve: PressureSolveKernels::renamed(ctx, b, PACKING_SYSTEM)?,
        })
    }

    /// `packing_assemble`: one invocation per cell.
    pub fn encode_assemble(&self, pass: &mut wgpu::ComputePass<'_>, b: &GpuBuffers) {
        self.packing_assemble.dispatch(pass, b.n_cells());
    }

    /// `packing_velocity`: one invocation per face.
    pub fn encode_velocity(&self, pass: &mut wgpu::ComputePass<'_>, b: &GpuBuffers) {
        let p = &b.host_params;
        self.packing_velocity
            .dispatch(pass, (p.nx + 1) * p.ny + p.nx * (p.ny + 1));
    }
}
