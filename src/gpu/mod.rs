//! The wgpu backend: the device ([`device`]), the state buffers ([`buffers`]), one module per
//! pass, each the Rust half of a `shaders/<pass>.wgsl` file, and [`backend::GpuBackend`], which
//! implements [`crate::backend::Backend`] with them. Every WGSL entry point has a CPU twin of the
//! same name in `crate::cpu`.
//!
//! Shaders are composed by plain string concatenation: `shaders/common.wgsl` (the `Params`
//! mirror, constants, CIC kernel, index helpers), optionally `shaders/closures.wgsl` (the
//! physics), then the pass file. WGSL error messages therefore count lines from the top of
//! common.wgsl; [`shader_module`] says by how much.
//!
//! Pipelines use wgpu's automatic layouts (derived from each entry point's bindings), so every
//! entry point gets its own bind group listing exactly the buffers it uses. A [`Kernel`] is one
//! entry point with its pipeline and bind group: the pass module lists the buffers by name (the
//! WGSL variable names are the [`GpuBuffers`] field names) and the binding numbers are read
//! from the `@binding(N) var<...> name` declarations of the pass file, so a renumbered binding
//! cannot go out of sync. Group 0 binding 0 is always the `params` uniform.
//!
//! Adding a pass: a `shaders/<pass>.wgsl`, a `src/gpu/<pass>.rs` with a `<Pass>Kernels` struct
//! (`new(ctx, buffers)`, `encode(pass, buffers)`), and one field in [`backend::Kernels`].

pub mod backend;
pub mod buffers;
pub mod correct;
pub mod device;
pub mod gas_predictor;
pub mod gather_advect;
pub mod kernel_bench;
pub mod pressure_assemble;
pub mod pressure_solve;
pub mod scatter;
pub mod sort;
pub mod stress;

pub use backend::GpuBackend;
pub use buffers::GpuBuffers;
pub use device::{gpu_context, list_adapters, require_gpu_or_skip, AdapterSummary, GpuContext};

/// Workgroup size of every 1D kernel (`WG` in common.wgsl).
pub const WORKGROUP_SIZE: u32 = 256;

/// Source of `shaders/common.wgsl`.
pub const COMMON_WGSL: &str = include_str!("../../shaders/common.wgsl");
/// Source of `shaders/closures.wgsl` (WGSL twins of `crate::closures`).
pub const CLOSURES_WGSL: &str = include_str!("../../shaders/closures.wgsl");

/// common.wgsl followed by the given files.
pub fn compose(parts: &[&str]) -> String {
    let mut s = String::from(COMMON_WGSL);
    for part in parts {
        if !s.ends_with('\n') {
            s.push('\n');
        }
        s.push_str(part);
    }
    s
}

/// Compile common.wgsl + `parts`; `Err` carries the compiler's message.
pub fn shader_module(
    ctx: &GpuContext,
    label: &str,
    parts: &[&str],
) -> Result<wgpu::ShaderModule, String> {
    let scope = ctx.device.push_error_scope(wgpu::ErrorFilter::Validation);
    let desc = wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(compose(parts).into()),
    };
    let module = ctx.device.create_shader_module(desc);
    match pollster::block_on(scope.pop()) {
        None => Ok(module),
        Some(e) => {
            let prefix: usize = parts[..parts.len() - 1]
                .iter()
                .map(|p| p.lines().count())
                .sum::<usize>()
                + COMMON_WGSL.lines().count();
            Err(format!(
                "shader {label} does not compile (line numbers include the {prefix} lines composed in front of it): {e}"
            ))
        }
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

/// The binding number of `var<...> name` (a buffer) or `var name` (a texture) in group 0 of a
/// WGSL source (`None` if not declared).
pub fn binding_number(source: &str, name: &str) -> Option<u32> {
    source.lines().find_map(|line| {
        let l = line.trim();
        if !l.starts_with("@group(0) @binding(") {
            return None;
        }
        let rest = &l["@group(0) @binding(".len()..];
        let close = rest.find(')')?;
        let number: u32 = rest[..close].parse().ok()?;
        let var = rest[close..].split_once("var")?.1.trim_start();
        // `var<storage, …> name: …` (a buffer) or `var name: texture_…` (a texture).
        let after = match var.strip_prefix('<') {
            Some(r) => r.split_once('>')?.1,
            None => var,
        };
        let declared = after.trim_start().split(':').next()?.trim();
        (declared == name).then_some(number)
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

/// One compute entry point bound to the state buffers.
pub struct Kernel {
    pub entry: &'static str,
    pipeline: wgpu::ComputePipeline,
    bind_group: wgpu::BindGroup,
    /// Kernels of the multigrid levels: one bind group per level, differing only in the slot of
    /// the `mg_level` uniform (empty otherwise).
    level_bind_groups: Vec<wgpu::BindGroup>,
    max_per_dim: u32,
}

impl Kernel {
    /// `buffers`: every buffer or texture the entry point uses besides `params` (always bound),
    /// by its WGSL name (= [`GpuBuffers`] field name; a texture's storage view adds `_out`); the
    /// binding numbers come from `source` (the pass file).
    pub fn new(
        ctx: &GpuContext,
        module: &wgpu::ShaderModule,
        source: &str,
        entry: &'static str,
        state: &GpuBuffers,
        buffers: &[&str],
    ) -> Result<Kernel, String> {
        let mut all = vec!["params"];
        all.extend_from_slice(buffers);
        Self::with_exact_bindings(ctx, module, source, entry, state, &all)
    }

    /// As [`Kernel::new`] for an entry point that does not read `params`: `buffers` is the
    /// complete list.
    pub fn with_exact_bindings(
        ctx: &GpuContext,
        module: &wgpu::ShaderModule,
        source: &str,
        entry: &'static str,
        state: &GpuBuffers,
        buffers: &[&str],
    ) -> Result<Kernel, String> {
        let pipeline = compute_pipeline(ctx, module, entry)?;
        let bind_group = Self::bind_group(ctx, &pipeline, source, entry, state, buffers, None)?;
        Ok(Kernel {
            entry,
            pipeline,
            bind_group,
            level_bind_groups: Vec::new(),
            max_per_dim: ctx.limits.max_compute_workgroups_per_dimension,
        })
    }

    /// For a multigrid entry point (which does not read `params`): `buffers` and the
    /// `mg_level` uniform, one bind group per level (see [`Kernel::dispatch_level`]).
    pub fn per_level(
        ctx: &GpuContext,
        module: &wgpu::ShaderModule,
        source: &str,
        entry: &'static str,
        state: &GpuBuffers,
        buffers: &[&str],
    ) -> Result<Kernel, String> {
        let pipeline = compute_pipeline(ctx, module, entry)?;
        let mut groups = Vec::new();
        for level in 0..state.levels.len() {
            groups.push(Self::bind_group(
                ctx,
                &pipeline,
                source,
                entry,
                state,
                buffers,
                Some(level),
            )?);
        }
        Ok(Kernel {
            entry,
            pipeline,
            bind_group: groups[0].clone(),
            level_bind_groups: groups,
            max_per_dim: ctx.limits.max_compute_workgroups_per_dimension,
        })
    }

    /// The bind group of `entry`: every buffer or texture by name at the binding number its
    /// shader gives it, and, for a level, the `mg_level` uniform slot of that level.
    fn bind_group(
        ctx: &GpuContext,
        pipeline: &wgpu::ComputePipeline,
        source: &str,
        entry: &'static str,
        state: &GpuBuffers,
        buffers: &[&str],
        level: Option<usize>,
    ) -> Result<wgpu::BindGroup, String> {
        let layout = pipeline.get_bind_group_layout(0);
        let binding_of = |name: &str| {
            binding_number(source, name)
                .ok_or_else(|| format!("{entry}: no `@binding(N) var ... {name}` in its shader"))
        };
        // Texture views live until the bind group is created (it keeps what it needs).
        let views: Vec<Option<wgpu::TextureView>> = buffers
            .iter()
            .map(|name| {
                state
                    .texture_by_name(name)
                    .map(|t| t.create_view(&Default::default()))
            })
            .collect();
        let mut entries = Vec::with_capacity(buffers.len() + 1);
        for (name, view) in buffers.iter().zip(&views) {
            let binding = if *name == "params" {
                0
            } else {
                binding_of(name)?
            };
            let resource = match (state.by_name(name), view) {
                (Some(buffer), _) => buffer.as_entire_binding(),
                (None, Some(view)) => wgpu::BindingResource::TextureView(view),
                (None, None) => {
                    return Err(format!("{entry}: no GPU buffer or texture named {name}"))
                }
            };
            entries.push(wgpu::BindGroupEntry { binding, resource });
        }
        if let Some(level) = level {
            entries.push(wgpu::BindGroupEntry {
                binding: binding_of("mg_level")?,
                resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                    buffer: &state.mg_level,
                    offset: level as u64 * buffers::MG_LEVEL_STRIDE,
                    size: wgpu::BufferSize::new(16),
                }),
            });
        }
        let scope = ctx.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let bind_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(entry),
            layout: &layout,
            entries: &entries,
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(format!("bind group of {entry} ({buffers:?}): {e}"));
        }
        Ok(bind_group)
    }

    /// Record a dispatch of `groups` workgroups on multigrid level `level`.
    pub fn dispatch_level(&self, pass: &mut wgpu::ComputePass<'_>, level: usize, groups: u32) {
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.level_bind_groups[level], &[]);
        pass.dispatch_workgroups(groups, 1, 1);
    }

    /// Record a 1D dispatch of `n` invocations (nothing for n = 0).
    pub fn dispatch(&self, pass: &mut wgpu::ComputePass<'_>, n: u32) {
        if n == 0 {
            return;
        }
        let (x, y) = workgroups_1d(n, self.max_per_dim);
        self.dispatch_groups(pass, x, y);
    }

    /// Record a dispatch of x × y workgroups.
    pub fn dispatch_groups(&self, pass: &mut wgpu::ComputePass<'_>, x: u32, y: u32) {
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.bind_group, &[]);
        pass.dispatch_workgroups(x, y, 1);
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
    fn binding_numbers_of_buffers_and_textures() {
        let src = "@group(0) @binding(3) var<storage, read_write> parcel_pos: array<vec2<f32>>;\n\
                   @group(0) @binding(12) var gather_face_x: texture_2d<f32>;\n\
                   @group(0) @binding(15) var gather_face_x_out: texture_storage_2d<rgba32float, write>;\n";
        assert_eq!(binding_number(src, "parcel_pos"), Some(3));
        assert_eq!(binding_number(src, "gather_face_x"), Some(12));
        assert_eq!(binding_number(src, "gather_face_x_out"), Some(15));
        assert_eq!(binding_number(src, "gather_face"), None);
        assert_eq!(binding_number(src, "pressure"), None);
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
