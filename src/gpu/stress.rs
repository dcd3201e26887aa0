//! Pass 2, `stress` — the Rust half of `shaders/stress.wgsl` (CPU twins in `crate::cpu::stress`):
//! `stress_cells` (Θ, isotropic stress, εpμp, εpλp per cell, and the Δt reductions),
//! `stress_shear` (ktgf-stress only: per-cell shear divergence with Johnson–Jackson walls) and
//! `stress_faces` (a_int on every face).

use super::{compose, GpuBuffers, GpuContext, Kernel, Shader, CLOSURES_WGSL};
use crate::params::STRESS_KTGF_STRESS;

/// Words of the `stress_rows` scratch: rows (from the distributor) with a cell of nonzero εp or
/// β after the last scatter; rows the last stress pass needed; rows this pass covers.
pub const ROWS_OCCUPIED: u32 = 0;
pub const ROWS_NEEDED_LAST: u32 = 1;
pub const ROWS_STRESS: u32 = 2;
pub const ROWS_WORDS: u32 = 3;
/// Words of the `stress_dispatch` indirect arguments (x, y, z workgroups): cells (and the
/// shear), then faces.
pub const DISPATCH_CELLS: u32 = 0;
pub const DISPATCH_FACES: u32 = 3;
pub const DISPATCH_WORDS: u32 = 6;
/// WebGPU's guaranteed `max_compute_workgroups_per_dimension`, for the device-written counts.
pub const MAX_WORKGROUPS_PER_DIMENSION: u32 = 65535;

pub const STRESS_WGSL: &str = include_str!("../../shaders/stress.wgsl");

pub fn shader_source() -> String {
    compose(&[CLOSURES_WGSL, STRESS_WGSL])
}

pub struct StressKernels {
    pub stress_rows_bound: Kernel,
    pub stress_cells: Kernel,
    pub stress_shear: Kernel,
    pub stress_faces: Kernel,
}

impl StressKernels {
    pub fn new(ctx: &GpuContext, b: &GpuBuffers) -> Result<StressKernels, String> {
        let shader = Shader::new(ctx, "stress.wgsl", &shader_source())?;
        let k = |entry| Kernel::new(ctx, &shader, entry, b);
        Ok(StressKernels {
            stress_rows_bound: k("stress_rows_bound")?,
            stress_cells: k("stress_cells")?,
            stress_shear: k("stress_shear")?,
            stress_faces: k("stress_faces")?,
        })
    }

    /// The whole pass; the shear stage is skipped unless the model has viscous stress. With
    /// `skip_empty`, only the rows `stress_rows_bound` finds (the solids and one row above, and
    /// those the last pass needed), through indirect dispatches; without, the whole grid (and
    /// `ROWS_STRESS` must hold ny, see `GpuBackend::set_skip_empty`).
    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, b: &GpuBuffers, skip_empty: bool) {
        let p = &b.host_params;
        let viscous = p.stress_model == STRESS_KTGF_STRESS;
        if skip_empty {
            let args = b.buffer("stress_dispatch");
            let at = |word: u32| word as u64 * 4;
            self.stress_rows_bound.dispatch_groups(pass, 1, 1);
            self.stress_cells
                .dispatch_indirect(pass, args, at(DISPATCH_CELLS));
            if viscous {
                self.stress_shear
                    .dispatch_indirect(pass, args, at(DISPATCH_CELLS));
            }
            self.stress_faces
                .dispatch_indirect(pass, args, at(DISPATCH_FACES));
            return;
        }
        let cells = b.n_cells();
        self.stress_cells.dispatch(pass, cells);
        if viscous {
            self.stress_shear.dispatch(pass, cells);
        }
        let faces = (p.nx + 1) * p.ny + p.nx * (p.ny + 1);
        self.stress_faces.dispatch(pass, faces);
    }
}
