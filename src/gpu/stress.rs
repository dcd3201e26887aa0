//! Pass 2, `stress` — the Rust half of `shaders/stress.wgsl` (CPU twins in `crate::cpu::stress`):
//! `stress_cells` (Θ, isotropic stress, εpμp, εpλp per cell, and the Δt reductions),
//! `stress_shear` (ktgf-stress only: per-cell shear divergence with Johnson–Jackson walls) and
//! `stress_faces` (a_int on every face).

use super::{compose, GpuBuffers, GpuContext, Kernel, Shader, CLOSURES_WGSL};
use crate::params::STRESS_KTGF_STRESS;

pub const STRESS_WGSL: &str = include_str!("../../shaders/stress.wgsl");

pub fn shader_source() -> String {
    compose(&[CLOSURES_WGSL, STRESS_WGSL])
}

pub struct StressKernels {
    pub stress_cells: Kernel,
    pub stress_shear: Kernel,
    pub stress_faces: Kernel,
}

impl StressKernels {
    pub fn new(ctx: &GpuContext, b: &GpuBuffers) -> Result<StressKernels, String> {
        let shader = Shader::new(ctx, "stress.wgsl", &shader_source())?;
        let k = |entry| Kernel::new(ctx, &shader, entry, b);
        Ok(StressKernels {
            stress_cells: k("stress_cells")?,
            stress_shear: k("stress_shear")?,
            stress_faces: k("stress_faces")?,
        })
    }

    /// The whole pass; the shear stage is skipped unless the model has viscous stress.
    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, b: &GpuBuffers) {
        let p = &b.host_params;
        let cells = b.n_cells();
        self.stress_cells.dispatch(pass, cells);
        if p.stress_model == STRESS_KTGF_STRESS {
            self.stress_shear.dispatch(pass, cells);
        }
        let faces = (p.nx + 1) * p.ny + p.nx * (p.ny + 1);
        self.stress_faces.dispatch(pass, faces);
    }
}
