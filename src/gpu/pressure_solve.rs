//! Pass 4b, `pressure_solve` — the Rust half of `shaders/pressure_solve.wgsl` (CPU twin
//! `crate::cpu::cg::pressure_solve`): Jacobi-PCG with every dot product, α, β and the convergence
//! test on the device (replicated in every invocation, see the shader's header).
//!
//! The host writes the starting [`CgScalars`] (tolerance, iteration cap) into every slot, records
//! `cg_start`, `cg_start_scalars` and enough iterations (in batches of `check_interval`) to cover
//! the previous solve's count, then reads slot 0 (48 bytes); while the device has not stopped it
//! records one more batch and reads again. An iteration after the stop returns at once, so
//! running ahead costs near-empty dispatches, never a different answer.

use super::{shader_module, GpuBuffers, GpuContext, Kernel};
use bytemuck::{Pod, Zeroable};

pub const PRESSURE_SOLVE_WGSL: &str = include_str!("../../shaders/pressure_solve.wgsl");

/// Mirror of `struct CgScalars` in pressure_solve.wgsl (12 four-byte words), one per invocation.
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
        let source = format!(
            "const CG_WG: u32 = {wg}u;\nconst CG_PARTS: u32 = {parts}u;\n{PRESSURE_SOLVE_WGSL}"
        );
        let m = shader_module(ctx, "pressure_solve.wgsl", &[&source])?;
        let k = |entry, names: &[&str]| Kernel::new(ctx, &m, PRESSURE_SOLVE_WGSL, entry, b, names);
        Ok(PressureSolveKernels {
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
                    "cg_conductance",
                ],
            )?,
            cg_start_scalars: Kernel::with_exact_bindings(
                ctx,
                &m,
                PRESSURE_SOLVE_WGSL,
                "cg_start_scalars",
                b,
                &["cg_partials", "cg"],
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
                ],
            )?,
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
    ) {
        let s = CgScalars {
            tolerance,
            max_iterations,
            ..Default::default()
        };
        let slots = vec![s; self.parts as usize];
        ctx.queue
            .write_buffer(&b.cg, 0, bytemuck::cast_slice(&slots));
    }

    /// Iterations to record before the first read: `previous` (the last solve's count) rounded
    /// up to whole batches, at least one batch.
    pub fn first_batch(previous: u32, batch: u32) -> u32 {
        previous.div_ceil(batch.max(1)).max(1) * batch.max(1)
    }

    /// r = b − A p, d = z, the norms and the stopping threshold.
    pub fn encode_start(&self, pass: &mut wgpu::ComputePass<'_>) {
        self.cg_start.dispatch_groups(pass, self.groups, 1);
        self.cg_start_scalars.dispatch_groups(pass, self.groups, 1);
    }

    /// `iterations` CG iterations (no-ops once the device has stopped).
    pub fn encode_iterations(&self, pass: &mut wgpu::ComputePass<'_>, iterations: u32) {
        for _ in 0..iterations {
            self.cg_apply.dispatch_groups(pass, self.groups, 1);
            self.cg_update.dispatch_groups(pass, self.groups, 1);
            self.cg_direction_update
                .dispatch_groups(pass, self.groups, 1);
        }
    }
}
