//! The wgpu backend's building blocks: the device ([`device`]), the state buffers ([`buffers`])
//! and one module per pass, each the Rust half of a `shaders/<pass>.wgsl` file (bindings,
//! pipelines, dispatch). Every WGSL entry point has a CPU twin of the same name in `crate::cpu`.
//!
//! Shaders are composed by plain string concatenation: `shaders/common.wgsl` (the `Params`
//! mirror, constants, CIC kernel, index helpers) followed by the pass file. WGSL error messages
//! therefore count lines from the top of common.wgsl; [`shader_module`] says by how much.
//!
//! Pipelines use wgpu's automatic layouts (derived from each entry point's bindings), so every
//! entry point gets its own bind group listing exactly the bindings it uses; group 0 binding 0
//! is always the `params` uniform.
//!
//! Adding a pass (stress, gas_predictor, pressure_assemble, cg, correct, gather_advect) follows
//! `scatter.rs`: a `shaders/<pass>.wgsl`, a `src/gpu/<pass>.rs` with a `<Pass>Pipelines`
//! (`new(ctx)`), a `<Pass>BindGroups` (`new(ctx, &pipelines, &buffers)`) and `encode_*`
//! functions, then one field in [`Pipelines`] and one in [`BindGroups`].

pub mod buffers;
pub mod device;
pub mod scatter;

pub use buffers::GpuBuffers;
pub use device::{gpu_context, list_adapters, require_gpu_or_skip, AdapterSummary, GpuContext};

/// Workgroup size of every 1D kernel (`WG` in common.wgsl).
pub const WORKGROUP_SIZE: u32 = 256;

/// Source of `shaders/common.wgsl`.
pub const COMMON_WGSL: &str = include_str!("../../shaders/common.wgsl");

/// common.wgsl followed by a pass file.
pub fn compose(pass_source: &str) -> String {
    let mut s = String::with_capacity(COMMON_WGSL.len() + pass_source.len() + 1);
    s.push_str(COMMON_WGSL);
    if !s.ends_with('\n') {
        s.push('\n');
    }
    s.push_str(pass_source);
    s
}

/// Lines of common.wgsl in front of every pass file (to translate shader error line numbers).
pub fn common_lines() -> usize {
    COMMON_WGSL.lines().count()
}

/// Compile common.wgsl + `pass_source`; `Err` carries the compiler's message.
pub fn shader_module(
    ctx: &GpuContext,
    label: &str,
    pass_source: &str,
) -> Result<wgpu::ShaderModule, String> {
    let scope = ctx.device.push_error_scope(wgpu::ErrorFilter::Validation);
    let module = ctx
        .device
        .create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(label),
            source: wgpu::ShaderSource::Wgsl(compose(pass_source).into()),
        });
    match pollster::block_on(scope.pop()) {
        None => Ok(module),
        Some(e) => Err(format!(
            "shader {label} does not compile (line numbers include the {} lines of common.wgsl): {e}",
            common_lines()
        )),
    }
}

/// A compute pipeline for `entry` of `module` with an automatic layout.
pub fn compute_pipeline(
    ctx: &GpuContext,
    module: &wgpu::ShaderModule,
    entry: &str,
) -> Result<wgpu::ComputePipeline, String> {
    let scope = ctx.device.push_error_scope(wgpu::ErrorFilter::Validation);
    let pipeline = ctx
        .device
        .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some(entry),
            layout: None,
            module,
            entry_point: Some(entry),
            compilation_options: wgpu::PipelineCompilationOptions::default(),
            cache: None,
        });
    match pollster::block_on(scope.pop()) {
        None => Ok(pipeline),
        Some(e) => Err(format!("pipeline {entry}: {e}")),
    }
}

/// Bind group 0 of `pipeline`: whole buffers at the given binding numbers (exactly the bindings
/// the entry point uses).
pub fn bind_group(
    ctx: &GpuContext,
    pipeline: &wgpu::ComputePipeline,
    label: &str,
    entries: &[(u32, &wgpu::Buffer)],
) -> wgpu::BindGroup {
    let layout = pipeline.get_bind_group_layout(0);
    let entries: Vec<wgpu::BindGroupEntry> = entries
        .iter()
        .map(|(binding, buffer)| wgpu::BindGroupEntry {
            binding: *binding,
            resource: buffer.as_entire_binding(),
        })
        .collect();
    ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout: &layout,
        entries: &entries,
    })
}

/// Workgroup grid (x, y) covering `n` invocations of [`WORKGROUP_SIZE`] with at most
/// `max_per_dim` workgroups per dimension (65535 on most adapters): rows of `x` workgroups,
/// `y` rows. Kernels recover the flat index with `linear_index` (common.wgsl) and bound-check it.
pub fn workgroups_1d(n: u32, max_per_dim: u32) -> (u32, u32) {
    let groups = n.div_ceil(WORKGROUP_SIZE).max(1);
    let max = max_per_dim.max(1);
    if groups <= max {
        (groups, 1)
    } else {
        let y = groups.div_ceil(max);
        (groups.div_ceil(y), y)
    }
}

/// Record a 1D dispatch of `n` invocations.
pub fn dispatch_1d(
    pass: &mut wgpu::ComputePass<'_>,
    pipeline: &wgpu::ComputePipeline,
    bind_group: &wgpu::BindGroup,
    n: u32,
    max_per_dim: u32,
) {
    if n == 0 {
        return;
    }
    let (x, y) = workgroups_1d(n, max_per_dim);
    pass.set_pipeline(pipeline);
    pass.set_bind_group(0, bind_group, &[]);
    pass.dispatch_workgroups(x, y, 1);
}

/// Every compute pipeline of the GPU backend, one field per pass.
pub struct Pipelines {
    pub scatter: scatter::ScatterPipelines,
    // stress, gas_predictor, pressure_assemble, cg, correct, gather_advect: added the same way.
}

impl Pipelines {
    pub fn new(ctx: &GpuContext) -> Result<Pipelines, String> {
        Ok(Pipelines {
            scatter: scatter::ScatterPipelines::new(ctx)?,
        })
    }
}

/// Every bind group (they tie pipelines to one [`GpuBuffers`]; rebuild when the buffers change).
pub struct BindGroups {
    pub scatter: scatter::ScatterBindGroups,
}

impl BindGroups {
    pub fn new(ctx: &GpuContext, pipelines: &Pipelines, buffers: &GpuBuffers) -> BindGroups {
        BindGroups {
            scatter: scatter::ScatterBindGroups::new(ctx, &pipelines.scatter, buffers),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Value of `const NAME: type = value;` in common.wgsl (integer constants).
    fn wgsl_const(name: &str) -> i64 {
        let pat = format!("const {name}:");
        let line = COMMON_WGSL
            .lines()
            .find(|l| l.trim_start().starts_with(&pat))
            .unwrap_or_else(|| panic!("common.wgsl has no `const {name}`"));
        let v = line
            .split('=')
            .nth(1)
            .unwrap()
            .trim()
            .trim_end_matches(';')
            .trim();
        v.trim_end_matches('u')
            .trim_end_matches('i')
            .parse()
            .unwrap_or_else(|_| panic!("const {name} = {v} is not a plain integer"))
    }

    #[test]
    fn wgsl_constants_match_rust() {
        use crate::grid::*;
        use crate::params::*;
        use crate::state::*;
        let pairs: &[(&str, i64)] = &[
            ("WG", WORKGROUP_SIZE as i64),
            ("CIC_BITS", CIC_BITS as i64),
            ("CIC_ONE", CIC_ONE as i64),
            ("CENTRE_OFFSET", CENTRE_OFFSET as i64),
            ("FACE_OFFSET", FACE_OFFSET as i64),
            ("ACC_SOLIDS", ACC_SOLIDS as i64),
            ("ACC_MOMENTUM_X", ACC_MOMENTUM_X as i64),
            ("ACC_MOMENTUM_Y", ACC_MOMENTUM_Y as i64),
            ("ACC_DRAG", ACC_DRAG as i64),
            ("ACC_DRAG_MOMENTUM_X", ACC_DRAG_MOMENTUM_X as i64),
            ("ACC_DRAG_MOMENTUM_Y", ACC_DRAG_MOMENTUM_Y as i64),
            ("ACC_PLANES", ACC_PLANES as i64),
            ("STRESS_MPPIC", STRESS_MPPIC as i64),
            ("STRESS_KTGF_PRESSURE", STRESS_KTGF_PRESSURE as i64),
            ("STRESS_KTGF_STRESS", STRESS_KTGF_STRESS as i64),
            (
                "STAT_MAX_SOLIDS_FRACTION",
                buffers::STAT_MAX_SOLIDS_FRACTION as i64,
            ),
            ("STAT_MAX_GAS_SPEED", buffers::STAT_MAX_GAS_SPEED as i64),
            (
                "STAT_MAX_PARCEL_SPEED",
                buffers::STAT_MAX_PARCEL_SPEED as i64,
            ),
            (
                "STAT_MAX_STRESS_WAVE_SPEED",
                buffers::STAT_MAX_STRESS_WAVE_SPEED as i64,
            ),
            (
                "STAT_MAX_SOLIDS_VISCOSITY",
                buffers::STAT_MAX_SOLIDS_VISCOSITY as i64,
            ),
            (
                "STAT_MAX_PACKING_RATE",
                buffers::STAT_MAX_PACKING_RATE as i64,
            ),
            ("STAT_PARCELS_REMOVED", buffers::STAT_PARCELS_REMOVED as i64),
            (
                "STAT_PARCELS_SPEED_CAPPED",
                buffers::STAT_PARCELS_SPEED_CAPPED as i64,
            ),
            ("STAT_NON_FINITE", buffers::STAT_NON_FINITE as i64),
            ("STAT_SLOTS", buffers::STAT_SLOTS as i64),
        ];
        for (name, rust) in pairs {
            assert_eq!(
                wgsl_const(name),
                *rust,
                "common.wgsl const {name} differs from the Rust constant"
            );
        }
    }

    #[test]
    fn workgroup_grid_covers_and_respects_the_limit() {
        for &(n, max) in &[
            (0u32, 65535u32),
            (1, 65535),
            (256, 65535),
            (257, 65535),
            (20_000, 65535),
            (100_000_000, 65535),
            (1 << 31, 65535),
            (10_000, 7),
        ] {
            let (x, y) = workgroups_1d(n, max);
            assert!(x <= max && y <= max, "n = {n}: ({x}, {y}) exceeds {max}");
            assert!(
                x as u64 * y as u64 * WORKGROUP_SIZE as u64 >= n as u64,
                "n = {n}: ({x}, {y}) does not cover"
            );
        }
    }
}
