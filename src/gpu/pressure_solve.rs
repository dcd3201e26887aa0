//! Pass 4b, `pressure_solve` — the Rust half of `shaders/pressure_solve.wgsl`,
//! `shaders/multigrid.wgsl` and `shaders/pressure_solve_one_workgroup.wgsl` (CPU twins
//! `crate::cpu::cg::pressure_solve`, `crate::cpu::multigrid`): PCG (Jacobi or one multigrid
//! V-cycle) with every dot product, α, β and the convergence test on the device, in one of two
//! [`CgLayout`]s that compute the same bits; [`CgLayoutTimer`] picks the faster per solve.
//!
//! One workgroup: the host writes the starting [`CgScalars`], dispatches `pressure_solve` once and
//! reads slot 0. Wide: the host writes the starting [`CgScalars`] (tolerance, iteration cap) into every slot, records
//! `cg_start`, `cg_start_scalars` and enough iterations (in batches of `check_interval`) to cover
//! the previous solve's count, then reads slot 0 (52 bytes); while the device has not stopped it
//! records one more batch and reads again. An iteration after the stop returns at once, so
//! running ahead costs near-empty dispatches, never a different answer.

use super::{shader_module, GpuBuffers, GpuContext, Kernel};
use crate::case::Preconditioner;
use crate::multigrid::{COARSEST_SWEEPS, COARSE_CORRECTION_SCALE, SMOOTHING_WEIGHT};
use bytemuck::{Pod, Zeroable};

pub const PRESSURE_SOLVE_WGSL: &str = include_str!("../../shaders/pressure_solve.wgsl");
pub const MULTIGRID_WGSL: &str = include_str!("../../shaders/multigrid.wgsl");
pub const PRESSURE_SOLVE_ONE_WORKGROUP_WGSL: &str =
    include_str!("../../shaders/pressure_solve_one_workgroup.wgsl");

/// How the device runs the CG.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CgLayout {
    /// The whole solve in one dispatch of one workgroup (`pressure_solve` in
    /// pressure_solve_one_workgroup.wgsl); the host reads the result once.
    OneWorkgroup,
    /// One dispatch per step of an iteration over several workgroups (`cg_*`, `mg_*`); the host
    /// reads the scalars every `check_interval` iterations.
    Wide,
}

/// Chooses the [`CgLayout`] of each solve by timing both. They compute the same bits (the
/// one-workgroup kernel owns the same cells and adds the same partials in the same order as the
/// wide kernels; tested), so the choice changes the speed only, never the answer. Which is
/// faster depends on the adapter and, on lavapipe, on the machine's load: on this 2-core VM the
/// wide kernels win on a quiet machine (both cores work) and one workgroup wins once the cores
/// are contended (each of the wide CG's ~110 dispatches per solve waits for every lavapipe
/// thread; one workgroup runs on one thread and syncs once): `fluidbed bench throughput`.
#[derive(Clone, Debug, Default)]
pub struct CgLayoutTimer {
    /// Smoothed wall seconds per solve of [OneWorkgroup, Wide]; None until first timed.
    seconds: [Option<f64>; 2],
    /// Solves timed so far.
    solves: u64,
    /// Solves run with each layout.
    pub counts: [u64; 2],
}

impl CgLayoutTimer {
    /// Every this many solves the slower layout runs once, so a change of load (or of the
    /// system) can change the choice; costs at most one slower solve in this many.
    pub const REPROBE_EVERY: u64 = 16;
    /// Weight of the newest time in the smoothed time (recent load matters most).
    const WEIGHT: f64 = 0.5;

    fn index(l: CgLayout) -> usize {
        match l {
            CgLayout::OneWorkgroup => 0,
            CgLayout::Wide => 1,
        }
    }

    /// The layout for the next solve: each once, then the faster, the slower every
    /// [`Self::REPROBE_EVERY`]-th solve.
    pub fn pick(&self) -> CgLayout {
        match self.seconds {
            [None, _] => CgLayout::OneWorkgroup,
            [_, None] => CgLayout::Wide,
            [Some(one), Some(wide)] => {
                let (faster, slower) = if one <= wide {
                    (CgLayout::OneWorkgroup, CgLayout::Wide)
                } else {
                    (CgLayout::Wide, CgLayout::OneWorkgroup)
                };
                if (self.solves + 1).is_multiple_of(Self::REPROBE_EVERY) {
                    slower
                } else {
                    faster
                }
            }
        }
    }

    /// Record the wall time of a solve run with `layout`.
    pub fn record(&mut self, layout: CgLayout, seconds: f64) {
        let i = Self::index(layout);
        self.seconds[i] = Some(match self.seconds[i] {
            None => seconds,
            Some(old) => (1.0 - Self::WEIGHT) * old + Self::WEIGHT * seconds,
        });
        self.solves += 1;
        self.counts[i] += 1;
    }
}

/// `CgScalars::preconditioner` values (`PRECONDITIONER_*` in pressure_solve.wgsl).
pub fn preconditioner_code(p: Preconditioner) -> u32 {
    match p {
        Preconditioner::Jacobi => 0,
        Preconditioner::Multigrid => 1,
    }
}

/// Mirror of `struct CgScalars` in pressure_solve.wgsl (13 four-byte words), one per invocation.
#[repr(C)]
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

/// (invocations per workgroup, workgroups) of the CG kernels. On a CPU adapter (lavapipe runs a
/// workgroup on one thread, one SIMD vector of 8 lanes at a time): one 8-wide workgroup per
/// core. On a GPU: 256 invocations, so every invocation sums 256 partials per reduction.
pub fn cg_layout(device_type: wgpu::DeviceType) -> (u32, u32) {
    if device_type == wgpu::DeviceType::Cpu {
        let cores = std::thread::available_parallelism()
            .map(|n| n.get() as u32)
            .unwrap_or(2);
        (8, cores.clamp(2, 64))
    } else {
        (64, 4)
    }
}

pub struct PressureSolveKernels {
    pub cg_start: Kernel,
    pub cg_start_scalars: Kernel,
    pub cg_apply: Kernel,
    pub cg_update: Kernel,
    pub cg_direction_update: Kernel,
    pub mg_coarsen: Kernel,
    pub mg_restrict: Kernel,
    pub mg_coarsest: Kernel,
    pub mg_prolong_smooth: Kernel,
    /// The whole solve in one workgroup ([`CgLayout::OneWorkgroup`]).
    pub pressure_solve: Kernel,
    /// Multigrid levels (level 0 = the grid).
    levels: usize,
    /// Invocations (= partial sums per dot product) and workgroups.
    pub parts: u32,
    groups: u32,
}

impl PressureSolveKernels {
    pub fn new(ctx: &GpuContext, b: &GpuBuffers) -> Result<PressureSolveKernels, String> {
        let (wg, groups) = cg_layout(ctx.adapter_info.device_type);
        let parts = wg * groups;
        if b.cg_slots < parts {
            return Err(format!(
                "the cg buffer holds {} slots, the CG needs {parts}",
                b.cg_slots
            ));
        }
        // The multigrid constants come from crate::multigrid (one source for both backends);
        // {:?} prints an f32 with a decimal point, as WGSL needs.
        let source = format!(
            "const CG_WG: u32 = {wg}u;\nconst CG_PARTS: u32 = {parts}u;\n\
             const MG_OMEGA: f32 = {SMOOTHING_WEIGHT:?};\nconst MG_COARSEST_SWEEPS: u32 = {COARSEST_SWEEPS}u;\n\
             const MG_COARSE_SCALE: f32 = {COARSE_CORRECTION_SCALE:?};\n\
             {PRESSURE_SOLVE_WGSL}\n{MULTIGRID_WGSL}\n{PRESSURE_SOLVE_ONE_WORKGROUP_WGSL}"
        );
        let both =
            format!("{PRESSURE_SOLVE_WGSL}\n{MULTIGRID_WGSL}\n{PRESSURE_SOLVE_ONE_WORKGROUP_WGSL}");
        let m = shader_module(
            ctx,
            "pressure_solve.wgsl + multigrid.wgsl + pressure_solve_one_workgroup.wgsl",
            &[&source],
        )?;
        let k = |entry, names: &[&str]| Kernel::new(ctx, &m, &both, entry, b, names);
        let mg = |entry, names: &[&str]| Kernel::per_level(ctx, &m, &both, entry, b, names);
        Ok(PressureSolveKernels {
            pressure_solve: k(
                "pressure_solve",
                &[
                    "pressure_coef_x",
                    "pressure_coef_y",
                    "pressure_rhs",
                    "pressure_diag",
                    "pressure",
                    "cg_residual",
                    "cg_direction",
                    "cg_operator",
                    "cg",
                    "cg_conductance",
                    "mg_diagonal",
                    "cg_preconditioned",
                    "mg_levels",
                    "mg_cell",
                ],
            )?,
            cg_start: k(
                "cg_start",
                &[
                    "pressure_coef_x",
                    "pressure_coef_y",
                    "pressure_rhs",
                    "pressure_diag",
                    "pressure",
                    "cg_residual",
                    "cg_direction",
                    "cg_partials",
                    "cg",
                    "cg_conductance",
                    "mg_diagonal",
                    "mg_cell",
                ],
            )?,
            cg_start_scalars: k(
                "cg_start_scalars",
                &["cg_partials", "cg", "cg_direction", "cg_preconditioned"],
            )?,
            cg_apply: k(
                "cg_apply",
                &[
                    "cg_conductance",
                    "pressure_diag",
                    "cg_direction",
                    "cg_operator",
                    "cg_partials",
                    "cg",
                ],
            )?,
            cg_update: k(
                "cg_update",
                &[
                    "pressure_diag",
                    "pressure",
                    "cg_residual",
                    "cg_direction",
                    "cg_operator",
                    "cg_partials",
                    "cg",
                    "mg_cell",
                ],
            )?,
            cg_direction_update: k(
                "cg_direction_update",
                &[
                    "pressure_diag",
                    "cg_residual",
                    "cg_direction",
                    "cg_partials",
                    "cg",
                    "cg_preconditioned",
                ],
            )?,
            mg_coarsen: mg(
                "mg_coarsen",
                &["cg_conductance", "mg_diagonal", "mg_levels"],
            )?,
            mg_restrict: mg(
                "mg_restrict",
                &[
                    "cg",
                    "cg_partials",
                    "cg_conductance",
                    "mg_diagonal",
                    "mg_cell",
                    "mg_levels",
                ],
            )?,
            mg_coarsest: mg(
                "mg_coarsest",
                &[
                    "cg",
                    "cg_partials",
                    "cg_conductance",
                    "mg_cell",
                    "cg_preconditioned",
                    "mg_levels",
                ],
            )?,
            mg_prolong_smooth: mg(
                "mg_prolong_smooth",
                &[
                    "cg",
                    "cg_partials",
                    "cg_conductance",
                    "mg_cell",
                    "cg_preconditioned",
                    "mg_levels",
                ],
            )?,
            levels: b.levels.len(),
            parts,
            groups,
        })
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
            .write_buffer(&b.cg, 0, bytemuck::cast_slice(&slots));
    }

    /// Iterations to record before the first read: the last solve's count (consecutive solves
    /// need about as many), at least one batch when there was none. Iterations recorded past
    /// the device's stop cost a dispatch each, which on lavapipe is most of an iteration's time.
    pub fn first_batch(previous: u32, batch: u32) -> u32 {
        if previous == 0 {
            batch.max(1)
        } else {
            previous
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

    /// z = M r: restrict down to the coarsest level, solve there, prolong and smooth back up.
    fn encode_v_cycle(&self, pass: &mut wgpu::ComputePass<'_>) {
        let last = self.levels - 1;
        for l in 0..last {
            self.mg_restrict.dispatch_level(pass, l, self.groups);
        }
        self.mg_coarsest.dispatch_level(pass, last, self.groups);
        for l in (0..last).rev() {
            self.mg_prolong_smooth.dispatch_level(pass, l, self.groups);
        }
    }

    /// The whole solve as one workgroup ([`CgLayout::OneWorkgroup`]).
    pub fn encode_one_workgroup(&self, pass: &mut wgpu::ComputePass<'_>) {
        self.pressure_solve.dispatch_groups(pass, 1, 1);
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
    use super::*;

    /// The policy of the timed layout choice: each layout once, then the faster, the slower once
    /// every REPROBE_EVERY solves, and a switch once the re-probed layout has become faster.
    #[test]
    fn layout_timer_explores_then_keeps_the_faster_and_reprobes() {
        let mut t = CgLayoutTimer::default();
        assert_eq!(t.pick(), CgLayout::OneWorkgroup);
        t.record(CgLayout::OneWorkgroup, 0.020);
        assert_eq!(t.pick(), CgLayout::Wide);
        t.record(CgLayout::Wide, 0.010);
        let mut picks = Vec::new();
        for _ in 0..2 * CgLayoutTimer::REPROBE_EVERY {
            let l = t.pick();
            picks.push(l);
            // Each layout keeps its speed: the choice must not drift.
            t.record(l, if l == CgLayout::Wide { 0.010 } else { 0.020 });
        }
        let slower = picks
            .iter()
            .filter(|&&l| l == CgLayout::OneWorkgroup)
            .count();
        assert_eq!(
            slower,
            2,
            "one re-probe per {} solves: {picks:?}",
            CgLayoutTimer::REPROBE_EVERY
        );
        // The load changes: the wide layout now takes 50 ms. Its own next solves show it, and the
        // choice moves to one workgroup (smoothed time 20 ms) as soon as wide's exceeds that.
        for _ in 0..3 {
            let l = t.pick();
            t.record(l, if l == CgLayout::Wide { 0.050 } else { 0.020 });
        }
        assert_eq!(t.pick(), CgLayout::OneWorkgroup);
        assert_eq!(t.counts.iter().sum::<u64>(), t.solves);
    }
}
