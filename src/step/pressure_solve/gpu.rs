//! Pass 4b, `pressure_solve` — the Rust half of `pressure_solve.wgsl` and
//! `multigrid.wgsl` (CPU twins `crate::cpu::pressure_solve::pressure_solve`,
//! `crate::cpu::multigrid`): PCG (Jacobi or one multigrid V-cycle) with every dot product, α, β
//! and the convergence test on the device (replicated in every invocation, see the shader's
//! header).
//!
//! The host writes the starting [`CgScalars`] (tolerance, iteration cap) into every slot, records
//! `cg_start`, `cg_start_scalars` and enough iterations (in batches of `check_interval`) to cover
//! the previous solve's count, then reads slot 0 (52 bytes); while the device has not stopped it
//! records one more batch and reads again. An iteration after the stop returns at once, so
//! running ahead costs near-empty dispatches, never a different answer.

use crate::gpu::{compose, GpuBuffers, GpuContext, Kernel, Shader};
use crate::numerics::Preconditioner;
use bytemuck::{Pod, Zeroable};

pub const PRESSURE_SOLVE_WGSL: &str = include_str!("pressure_solve.wgsl");
pub const MULTIGRID_WGSL: &str = include_str!("multigrid.wgsl");

/// `CgScalars::preconditioner` of a Jacobi solve (z = r / diag).
pub const PRECONDITIONER_JACOBI: u32 = 0;
/// `CgScalars::preconditioner` of a solve preconditioned by one multigrid V-cycle.
pub const PRECONDITIONER_MULTIGRID: u32 = 1;

/// `CgScalars::preconditioner` values (`PRECONDITIONER_*`, also in the generated prelude).
pub fn preconditioner_code(p: Preconditioner) -> u32 {
    match p {
        Preconditioner::Jacobi => PRECONDITIONER_JACOBI,
        Preconditioner::Multigrid => PRECONDITIONER_MULTIGRID,
    }
}

/// The planes of `cg_partials`, plane-major, `CG_PARTS` partial sums each: d·Ad, r·z, r·r, b·b
/// and ‖D p‖² (D the diagonal). [`PLANE_DP`] is the last (`buffers::CG_PLANES` counts them).
pub const PLANE_DAD: u32 = 0;
pub const PLANE_RZ: u32 = 1;
pub const PLANE_RR: u32 = 2;
pub const PLANE_BB: u32 = 3;
pub const PLANE_DP: u32 = 4;

crate::shared_struct! {
/// The CG's scalars, one slot per invocation of the device CG (all equal; the WGSL `struct
/// CgScalars` is generated from this one).
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable, PartialEq)]
pub struct CgScalars {
    pub tolerance: f32,
    pub max_iterations: u32,
    pub done: u32,
    pub iterations: u32,
    pub rz: f32,
    pub rr: f32,
    pub bb: f32,
    pub stop2: f32,
    pub beta: f32,
    pub dp2: f32,
    pub dad: f32,
    pub alpha: f32,
    pub preconditioner: u32,
}
}

/// Loop iterations one invocation may run on a CPU adapter: half of the 65 535 after which
/// lavapipe (gallivm's `LP_MAX_TGSI_LOOP_ITERATIONS`, one counter per invocation over all its
/// loops) silently ends every loop of the invocation.
pub const LAVAPIPE_LOOP_BUDGET: u64 = 32_768;

/// An upper bound on the loop iterations one of `parts` CG invocations runs in one kernel on an
/// `nx` × `ny` grid: the larger of ⌈blocks / parts⌉ blocks of four cells at up to five iterations
/// each (`start_cells`, `update_cells`) and the ⌈nx/2⌉⌈ny/2⌉ coarse cells of level 1 at up to
/// seven (`mg_coarsen`'s 2 × 2 loops), plus the partial sums every invocation adds up
/// (`sum_plane`, four planes of `parts` in `cg_start_scalars`).
pub fn cg_loop_iterations(nx: u32, ny: u32, parts: u32) -> u64 {
    let parts = parts as u64;
    let blocks = (nx as u64 * ny as u64).div_ceil(4);
    let coarse = nx.div_ceil(2) as u64 * ny.div_ceil(2) as u64;
    (5 * blocks.div_ceil(parts)).max(7 * coarse.div_ceil(parts)) + 4 * parts
}

/// (invocations per workgroup, workgroups) of the CG kernels for an `nx` × `ny` grid. On a CPU
/// adapter (lavapipe runs a workgroup on one thread, one SIMD vector of 8 lanes at a time): one
/// 8-wide workgroup per core, more where a grid is so large that an invocation's loops would run
/// past [`LAVAPIPE_LOOP_BUDGET`] (at most 64: past that `GpuBuffers::new` refuses the grid). On a
/// GPU: 256 invocations, so every invocation sums 256 partials per reduction.
pub fn cg_layout(device_type: wgpu::DeviceType, nx: u32, ny: u32) -> (u32, u32) {
    if device_type == wgpu::DeviceType::Cpu {
        let cores = std::thread::available_parallelism()
            .map(|n| n.get() as u32)
            .unwrap_or(2);
        let mut groups = cores.clamp(2, 64);
        while groups < 64 && cg_loop_iterations(nx, ny, 8 * groups) > LAVAPIPE_LOOP_BUDGET {
            groups *= 2;
        }
        (8, groups.min(64))
    } else {
        (64, 4)
    }
}

/// pressure_solve.wgsl + multigrid.wgsl for a layout of `parts` invocations, `wg` per
/// workgroup (`CG_WG`, `CG_PARTS` in the shader).
pub fn shader_source(wg: u32, parts: u32) -> String {
    let layout = crate::wgsl_consts![CG_WG = wg, CG_PARTS = parts];
    compose(&[&layout, PRESSURE_SOLVE_WGSL, MULTIGRID_WGSL])
}

pub struct PressureSolveKernels {
    pub cg_start: Kernel,
    pub cg_start_scalars: Kernel,
    pub cg_apply: Kernel,
    pub cg_update: Kernel,
    pub cg_direction_update: Kernel,
    pub mg_coarsen: Kernel,
    pub mg_restrict: Kernel,
    pub mg_prolong_smooth: Kernel,
    pub mg_coarse_cycle: Kernel,
    /// The first level `mg_coarse_cycle` covers.
    coarse_level: usize,
    /// Multigrid levels (level 0 = the grid).
    levels: usize,
    /// Invocations (= partial sums per dot product) and workgroups.
    pub parts: u32,
    groups: u32,
}

impl PressureSolveKernels {
    pub fn new(ctx: &GpuContext, b: &GpuBuffers) -> Result<PressureSolveKernels, String> {
        Self::renamed(ctx, b, &[])
    }

    /// The same CG on the system whose buffers `renames` names in place of `pressure`,
    /// `pressure_rhs`, `pressure_diag`, `pressure_coef_x` and `pressure_coef_y` (the scratch
    /// vectors, scalars and multigrid levels are shared: the solves run one after the other).
    pub fn renamed(
        ctx: &GpuContext,
        b: &GpuBuffers,
        renames: crate::gpu::Renames,
    ) -> Result<PressureSolveKernels, String> {
        Self::build(ctx, b, renames, None)
    }

    /// The same CG (Jacobi only) with another operator: `source`, composed after the pressure's
    /// files, defines the entry points `entries` = (start, apply) that replace `cg_start` and
    /// `cg_apply` (the projection's parcel operator, projection_parcels_cg.wgsl).
    pub fn with_operator(
        ctx: &GpuContext,
        b: &GpuBuffers,
        renames: crate::gpu::Renames,
        source: &str,
        entries: (&'static str, &'static str),
    ) -> Result<PressureSolveKernels, String> {
        Self::build(ctx, b, renames, Some((source, entries)))
    }

    fn build(
        ctx: &GpuContext,
        b: &GpuBuffers,
        renames: crate::gpu::Renames,
        operator: Option<(&str, (&'static str, &'static str))>,
    ) -> Result<PressureSolveKernels, String> {
        let (wg, groups) = cg_layout(
            ctx.adapter_info.device_type,
            b.host_params.nx,
            b.host_params.ny,
        );
        let parts = wg * groups;
        if b.cg_slots < parts {
            return Err(format!(
                "the cg buffer holds {} slots, the CG needs {parts}",
                b.cg_slots
            ));
        }
        let mut source = shader_source(wg, parts);
        let (start, apply) = match operator {
            Some((extra, entries)) => {
                source.push('\n');
                source.push_str(extra);
                entries
            }
            None => ("cg_start", "cg_apply"),
        };
        let shader = Shader::new(ctx, "pressure_solve.wgsl + multigrid.wgsl", &source)?;
        let k = |entry| Kernel::renamed(ctx, &shader, entry, b, renames);
        let mg = |entry| Kernel::per_level_renamed(ctx, &shader, entry, b, renames);
        Ok(PressureSolveKernels {
            cg_start: k(start)?,
            cg_start_scalars: k("cg_start_scalars")?,
            cg_apply: k(apply)?,
            cg_update: k("cg_update")?,
            cg_direction_update: k("cg_direction_update")?,
            mg_coarsen: mg("mg_coarsen")?,
            mg_restrict: mg("mg_restrict")?,
            mg_prolong_smooth: mg("mg_prolong_smooth")?,
            mg_coarse_cycle: mg("mg_coarse_cycle")?,
            coarse_level: crate::multigrid::coarse_cycle_level(&b.levels),
            levels: b.levels.len(),
            parts,
            groups,
        })
    }

    /// Workgroups of the wide CG kernels.
    pub fn groups(&self) -> u32 {
        self.groups
    }

    /// The first level `mg_coarse_cycle` covers.
    pub fn coarse_level(&self) -> usize {
        self.coarse_level
    }

    /// Queue the starting scalars in every slot (visible to the next submit).
    pub fn write_start(
        &self,
        ctx: &GpuContext,
        b: &GpuBuffers,
        tolerance: f32,
        max_iterations: u32,
        preconditioner: Preconditioner,
    ) {
        let s = CgScalars {
            tolerance,
            max_iterations,
            preconditioner: preconditioner_code(preconditioner),
            ..Default::default()
        };
        let slots = vec![s; self.parts as usize];
        ctx.queue
            .write_buffer(b.buffer("cg"), 0, bytemuck::cast_slice(&slots));
    }

    /// Iterations to record before the first read: one more than the last solve's count (a
    /// system's count moves by about one from step to step), none where the last one started
    /// converged, one batch before the first. Iterations recorded past the device's stop cost
    /// a dispatch each, on every device, and too few a readback and another batch
    /// (docs/benchmarks.md has the counts that chose the margin).
    pub fn first_batch(previous: Option<u32>, batch: u32) -> u32 {
        match previous {
            None => batch.max(1),
            Some(0) => 0,
            Some(n) => n + 1,
        }
    }

    /// r = b − A p, (multigrid: the coarse operators and z = M r), d = z, the norms and the
    /// stopping threshold.
    pub fn encode_start(&self, pass: &mut wgpu::ComputePass<'_>, p: Preconditioner) {
        self.cg_start.dispatch_groups(pass, self.groups, 1);
        if p == Preconditioner::Multigrid {
            for l in 0..self.levels - 1 {
                self.mg_coarsen.dispatch_level(pass, l, self.groups);
            }
            self.encode_v_cycle(pass);
        }
        self.cg_start_scalars.dispatch_groups(pass, self.groups, 1);
    }

    /// z = M r: restrict down to the coarsest level, solve there, prolong and smooth back up; the
    /// small levels from `coarse_level` down and back in one single-workgroup dispatch.
    fn encode_v_cycle(&self, pass: &mut wgpu::ComputePass<'_>) {
        let split = self.coarse_level;
        for l in 0..split {
            self.mg_restrict.dispatch_level(pass, l, self.groups);
        }
        self.mg_coarse_cycle.dispatch_level(pass, split, 1);
        for l in (0..split).rev() {
            self.mg_prolong_smooth.dispatch_level(pass, l, self.groups);
        }
    }

    /// `iterations` CG iterations (no-ops once the device has stopped).
    pub fn encode_iterations(
        &self,
        pass: &mut wgpu::ComputePass<'_>,
        iterations: u32,
        p: Preconditioner,
    ) {
        for _ in 0..iterations {
            self.cg_apply.dispatch_groups(pass, self.groups, 1);
            self.cg_update.dispatch_groups(pass, self.groups, 1);
            if p == Preconditioner::Multigrid {
                self.encode_v_cycle(pass);
            }
            self.cg_direction_update
                .dispatch_groups(pass, self.groups, 1);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::PressureSolveKernels;

    /// One batch before a system's first solve, none after a solve that started converged,
    /// and otherwise one past the last count.
    #[test]
    fn the_first_batch_follows_the_last_count_with_a_margin_of_one() {
        assert_eq!(PressureSolveKernels::first_batch(None, 4), 4);
        assert_eq!(PressureSolveKernels::first_batch(None, 0), 1);
        assert_eq!(PressureSolveKernels::first_batch(Some(0), 4), 0);
        assert_eq!(PressureSolveKernels::first_batch(Some(7), 4), 8);
    }
}
