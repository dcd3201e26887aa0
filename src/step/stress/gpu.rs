//! Pass 2, `stress` — the Rust half of `stress.wgsl` (CPU twins in `crate::cpu::stress`):
//! `stress_cells` (Θ, isotropic stress, εpμp, εpλp per cell, and the Δt reductions),
//! `stress_shear` (ktgf-stress only: σxy at every cell corner the faces read, Johnson–Jackson on
//! side walls) and `stress_faces` (a_int on every face).

use crate::gpu::{compose, GpuBuffers, GpuContext, Kernel, Shader, CLOSURES_WGSL};
use crate::params::STRESS_KTGF_STRESS;

/// Words of the `stress_rows` scratch: rows (from the distributor) with a cell of nonzero εp or
/// β after the last scatter; rows the last stress pass needed; rows this pass covers; y-face
/// rows the last `gather_prepare` covered (`gather_rows_bound`, src/step/gather_advect/gpu.rs).
pub const ROWS_OCCUPIED: u32 = 0;
pub const ROWS_NEEDED_LAST: u32 = 1;
pub const ROWS_STRESS: u32 = 2;
pub const ROWS_GATHER: u32 = 3;
pub const ROWS_WORDS: u32 = 4;
/// Words of the `stress_dispatch` indirect arguments (x, y, z workgroups): cells, then faces,
/// then `gather_prepare`, then the shear's cell corners.
pub const DISPATCH_CELLS: u32 = 0;
pub const DISPATCH_FACES: u32 = 3;
pub const DISPATCH_GATHER: u32 = 6;
pub const DISPATCH_CORNERS: u32 = 9;
pub const DISPATCH_WORDS: u32 = 12;
/// WebGPU's guaranteed `max_compute_workgroups_per_dimension`, for the device-written counts.
pub const MAX_WORKGROUPS_PER_DIMENSION: u32 = 65535;

pub const STRESS_WGSL: &str = include_str!("stress.wgsl");

/// The shader; with `all_terms` (`Skips::model_terms` off) the variant in which every model
/// computes what `ktgf-stress` does and writes what it does not use to `discarded_terms`.
pub fn shader_source(all_terms: bool) -> String {
    let terms = if all_terms {
        "const ALL_MODEL_TERMS: bool = true;\n\
         // Per face (x, then y) and per cell: the terms a model computes but does not use.\n\
         @group(0) @binding(16) var<storage, read_write> discarded_terms: array<f32>;\n\
         fn discard_term(k: u32, v: f32) { discarded_terms[k] = v; }\n"
    } else {
        "const ALL_MODEL_TERMS: bool = false;\nfn discard_term(k: u32, v: f32) {}\n"
    };
    compose(&[CLOSURES_WGSL, terms, STRESS_WGSL])
}

pub struct StressKernels {
    /// The `ALL_MODEL_TERMS` variant (see [`shader_source`]).
    pub all_terms: bool,
    pub stress_rows_bound: Kernel,
    pub stress_cells: Kernel,
    pub stress_shear: Kernel,
    pub stress_faces: Kernel,
}

impl StressKernels {
    pub fn new(ctx: &GpuContext, b: &GpuBuffers, all_terms: bool) -> Result<StressKernels, String> {
        let shader = Shader::new(ctx, "stress.wgsl", &shader_source(all_terms))?;
        let k = |entry| Kernel::new(ctx, &shader, entry, b);
        Ok(StressKernels {
            all_terms,
            stress_rows_bound: k("stress_rows_bound")?,
            stress_cells: k("stress_cells")?,
            stress_shear: k("stress_shear")?,
            stress_faces: k("stress_faces")?,
        })
    }

    /// The whole pass; the shear stage is skipped unless the model has viscous stress (or this
    /// is the all-terms variant). With `skip_rows`, only the rows `stress_rows_bound` finds
    /// (the solids and one row above, and those the last pass needed), through indirect
    /// dispatches; without, the whole grid (and `ROWS_STRESS` must hold ny, see
    /// `GpuBackend::set_skips`).
    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, b: &GpuBuffers, skip_rows: bool) {
        let p = &b.host_params;
        let viscous = p.stress_model == STRESS_KTGF_STRESS || self.all_terms;
        if skip_rows {
            let args = b.buffer("stress_dispatch");
            let at = |word: u32| word as u64 * 4;
            self.stress_rows_bound.dispatch_groups(pass, 1, 1);
            self.stress_cells
                .dispatch_indirect(pass, args, at(DISPATCH_CELLS));
            if viscous {
                self.stress_shear
                    .dispatch_indirect(pass, args, at(DISPATCH_CORNERS));
            }
            self.stress_faces
                .dispatch_indirect(pass, args, at(DISPATCH_FACES));
            return;
        }
        let cells = b.n_cells();
        self.stress_cells.dispatch(pass, cells);
        if viscous {
            self.stress_shear.dispatch(pass, (p.nx + 1) * (p.ny + 1));
        }
        let faces = (p.nx + 1) * p.ny + p.nx * (p.ny + 1);
        self.stress_faces.dispatch(pass, faces);
    }
}
