//! The wgpu backend: the device ([`device`]), the state buffers ([`buffers`]), one module per
//! pass, each the Rust half (`src/step/<pass>/gpu.rs`) of the pass's WGSL
//! (`src/step/<pass>/<pass>.wgsl`), and [`backend::GpuBackend`], which implements
//! [`crate::backend::Backend`] with them. Every WGSL entry point has a CPU twin of the same name
//! in `crate::cpu`.
//!
//! A shader is composed by plain string concatenation ([`compose`]): the generated
//! [`interface::prelude`] (structs and constants from their Rust definitions),
//! `shaders/common.wgsl`, then the include-only files of `shaders/` it needs and the pass files.
//! naga validates the result before wgpu sees it ([`Shader::new`]), and its reflection says
//! which bindings each entry point uses: a [`Kernel`] binds each of them by its WGSL name (= the
//! name of a buffer or texture of [`GpuBuffers`]), so a pass module never lists buffers and a
//! binding number cannot go out of sync. Group 0 binding 0 is the `params` uniform.
//!
//! Adding a pass: a folder `src/step/<pass>/` (listed in `src/step/mod.rs`) with its
//! `<pass>.wgsl`, its CPU twin `cpu.rs` and a `gpu.rs` with its `shader_source` and a
//! `<Pass>Kernels` struct (`new(ctx, buffers)`, `encode(pass, buffers)`), re-exported here and in
//! `crate::cpu`, a line in [`shader_sources`], and one field in [`backend::Kernels`].

pub mod backend;
pub mod buffers;
pub mod device;
pub mod interface;

use crate::backend::PassTraffic;

// Each pass's Rust half lives with its CPU twin and its WGSL in `src/step/<pass>/`; these keep
// the paths `crate::gpu::<pass>` every caller uses.
pub use crate::step::correct::gpu as correct;
pub use crate::step::gas_predictor::gpu as gas_predictor;
pub use crate::step::gather_advect::gpu as gather_advect;
pub use crate::step::packing_correction::gpu as packing_correction;
pub use crate::step::packing_correction::move_gpu as packing_move;
pub use crate::step::packing_projection::gpu as packing_projection;
pub use crate::step::pressure_assemble::gpu as pressure_assemble;
pub use crate::step::pressure_solve::gpu as pressure_solve;
pub use crate::step::scatter::gpu as scatter;
pub use crate::step::sort::gpu as sort;
pub use crate::step::statistics::gpu as statistics;
pub use crate::step::stress::gpu as stress;

pub use backend::GpuBackend;
pub use buffers::GpuBuffers;
pub use device::{gpu_context, list_adapters, require_gpu_or_skip, AdapterSummary, GpuContext};

/// Workgroup size of every 1D kernel (`WG` in the shaders).
pub const WORKGROUP_SIZE: u32 = 256;

/// Source of `shaders/common.wgsl`.
pub const COMMON_WGSL: &str = include_str!("../../shaders/common.wgsl");
/// Buffer substitutions of a kernel: (name in the shader, name of the buffer bound to it).
pub type Renames = &'static [(&'static str, &'static str)];

/// Source of `shaders/closures.wgsl` (WGSL twins of `crate::physics::closures`).
pub const CLOSURES_WGSL: &str = include_str!("../../shaders/closures.wgsl");

/// Source of `shaders/packing_face.wgsl` (the packing passes' face velocity at a parcel).
pub const PACKING_FACE_WGSL: &str = include_str!("../../shaders/packing_face.wgsl");

/// Source of `shaders/pressure_gradient.wgsl` (∂p/∂n at the faces, for the passes that bind
/// `pressure`).
pub const PRESSURE_GRADIENT_WGSL: &str = include_str!("../../shaders/pressure_gradient.wgsl");

/// The generated prelude, common.wgsl, then the given files.
pub fn compose(parts: &[&str]) -> String {
    let mut s = interface::prelude();
    s.push_str(COMMON_WGSL);
    for part in parts {
        if !s.ends_with('\n') {
            s.push('\n');
        }
        s.push_str(part);
    }
    s
}

/// Every shader the backend builds, as composed for `p` (both scatter variants), labelled:
/// what `tests/shader_interface.rs` validates without an adapter.
pub fn shader_sources(p: &crate::params::Params) -> Vec<(&'static str, String)> {
    let (wg, groups) = pressure_solve::cg_layout(wgpu::DeviceType::DiscreteGpu, p.nx, p.ny);
    vec![
        ("sort.wgsl", sort::shader_source()),
        ("scatter.wgsl (i32 sums)", scatter::shader_source(false)),
        ("scatter.wgsl (i64 pairs)", scatter::shader_source(true)),
        ("stress.wgsl", stress::shader_source(false)),
        ("stress.wgsl (all model terms)", stress::shader_source(true)),
        ("gas_predictor.wgsl", gas_predictor::shader_source()),
        ("pressure_assemble.wgsl", pressure_assemble::shader_source()),
        (
            "pressure_solve.wgsl + multigrid.wgsl",
            pressure_solve::shader_source(wg, wg * groups),
        ),
        ("correct.wgsl", correct::shader_source()),
        (
            "packing_correction.wgsl",
            packing_correction::shader_source(),
        ),
        (
            "scatter.wgsl + packing_move.wgsl (i32 sums)",
            packing_move::shader_source(false),
        ),
        (
            "scatter.wgsl + packing_move.wgsl (i64 pairs)",
            packing_move::shader_source(true),
        ),
        (
            "gather_advect.wgsl (i32 sums)",
            gather_advect::shader_source(false),
        ),
        (
            "gather_advect.wgsl (i64 pairs)",
            gather_advect::shader_source(true),
        ),
        (
            "packing_projection.wgsl (i32 sums)",
            packing_projection::shader_source(false),
        ),
        (
            "packing_projection.wgsl (i64 pairs)",
            packing_projection::shader_source(true),
        ),
        (
            "pressure_solve.wgsl + multigrid.wgsl + projection_parcels_cg.wgsl",
            pressure_solve::shader_source(wg, wg * groups)
                + "\n"
                + packing_projection::PROJECTION_PARCELS_CG_WGSL,
        ),
        ("statistics.wgsl", statistics::shader_source()),
    ]
}

/// Parse and validate WGSL with naga (every capability allowed; the adapter's own limits are
/// wgpu's to check). `Err` is naga's message with the offending line.
pub fn validate_wgsl(
    label: &str,
    source: &str,
) -> Result<(naga::Module, naga::valid::ModuleInfo), String> {
    let module = naga::front::wgsl::parse_str(source).map_err(|e| {
        format!(
            "shader {label}: {}",
            e.emit_to_string_with_path(source, label)
        )
    })?;
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .map_err(|e| {
        format!(
            "shader {label}: {}",
            e.emit_to_string_with_path(source, label)
        )
    })?;
    Ok((module, info))
}

/// What a binding of an entry point is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BindingKind {
    Uniform,
    Storage,
    Texture,
}

/// One group-0 binding an entry point uses: its number, WGSL name and kind.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Binding {
    pub binding: u32,
    pub name: String,
    pub kind: BindingKind,
}

/// The group-0 bindings `entry` of `module` uses (naga's reflection, the analysis wgpu's
/// automatic layouts are built from), in binding order.
pub fn entry_bindings(
    module: &naga::Module,
    info: &naga::valid::ModuleInfo,
    entry: &str,
) -> Result<Vec<Binding>, String> {
    let index = module
        .entry_points
        .iter()
        .position(|e| e.name == entry)
        .ok_or_else(|| format!("no entry point {entry}"))?;
    let uses = info.get_entry_point(index);
    let mut out = Vec::new();
    for (handle, var) in module.global_variables.iter() {
        let Some(rb) = &var.binding else { continue };
        if uses[handle].is_empty() {
            continue;
        }
        if rb.group != 0 {
            return Err(format!(
                "{entry}: binding group {} is not used by fluidbed",
                rb.group
            ));
        }
        let kind = match var.space {
            naga::AddressSpace::Uniform => BindingKind::Uniform,
            naga::AddressSpace::Storage { .. } => BindingKind::Storage,
            naga::AddressSpace::Handle => BindingKind::Texture,
            other => return Err(format!("{entry}: unexpected address space {other:?}")),
        };
        let name = var.name.clone().unwrap_or_default();
        out.push(Binding {
            binding: rb.binding,
            name,
            kind,
        });
    }
    out.sort_by_key(|b| b.binding);
    Ok(out)
}

/// A compiled shader and naga's view of it.
pub struct Shader {
    pub label: String,
    pub module: wgpu::ShaderModule,
    naga: naga::Module,
    info: naga::valid::ModuleInfo,
}

impl Shader {
    /// Validate `source` with naga (a clear message with the line on failure), then compile it.
    pub fn new(ctx: &GpuContext, label: &str, source: &str) -> Result<Shader, String> {
        let (naga_module, info) = validate_wgsl(label, source)?;
        let scope = ctx.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let module = ctx
            .device
            .create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(label),
                source: wgpu::ShaderSource::Wgsl(source.into()),
            });
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(format!("shader {label} does not compile: {e}"));
        }
        Ok(Shader {
            label: label.to_string(),
            module,
            naga: naga_module,
            info,
        })
    }

    /// The group-0 bindings `entry` uses.
    pub fn bindings(&self, entry: &str) -> Result<Vec<Binding>, String> {
        entry_bindings(&self.naga, &self.info, entry).map_err(|e| format!("{}: {e}", self.label))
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

thread_local! {
    /// The dispatches recorded on this thread and the bytes of storage they bind
    /// ([`Kernel::bound_bytes`]), summed: a per-pass traffic count for `bench throughput`
    /// (thread-local, so tests that record on other threads do not mix in).
    static DISPATCHED: std::cell::Cell<PassTraffic> =
        const { std::cell::Cell::new(PassTraffic { bytes: 0, dispatches: 0 }) };
}

/// [`DISPATCHED`] so far on this thread.
pub fn dispatched() -> PassTraffic {
    DISPATCHED.with(|c| c.get())
}

fn count_dispatch(bytes: u64) {
    DISPATCHED.with(|c| {
        let mut t = c.get();
        t += PassTraffic {
            bytes,
            dispatches: 1,
        };
        c.set(t)
    });
}

/// The multigrid buffers that hold every level back to back (`buffers::scratch_sizes`).
const LEVEL_CONCATENATED: [&str; 4] = [
    "cg_conductance",
    "cg_preconditioned",
    "mg_diagonal",
    "mg_cell",
];

/// One compute entry point bound to the state buffers.
pub struct Kernel {
    pub entry: &'static str,
    pipeline: wgpu::ComputePipeline,
    bind_group: wgpu::BindGroup,
    /// Kernels of the multigrid levels: one bind group per level, differing only in the slot of
    /// the `mg_level` uniform (empty otherwise).
    level_bind_groups: Vec<wgpu::BindGroup>,
    /// Bytes of the storage buffers and textures the entry point binds: what one dispatch moves
    /// if it streams each once (an upper bound for a dispatch over part of them, e.g. an
    /// indirect one), and per multigrid level the share of that level and the next.
    pub bound_bytes: u64,
    level_bytes: Vec<u64>,
    max_per_dim: u32,
}

impl Kernel {
    /// `entry` of `shader`, every binding it uses bound to the buffer or texture of that name in
    /// `state` (a texture's storage view is named with `_out`).
    pub fn new(
        ctx: &GpuContext,
        shader: &Shader,
        entry: &'static str,
        state: &GpuBuffers,
    ) -> Result<Kernel, String> {
        Self::renamed(ctx, shader, entry, state, &[])
    }

    /// As [`Kernel::new`], binding each `(shader name, buffer name)` of `renames` to the buffer
    /// of the second name: the same kernel on another system (the packing solve runs the
    /// pressure's CG on the `packing_*` buffers).
    pub fn renamed(
        ctx: &GpuContext,
        shader: &Shader,
        entry: &'static str,
        state: &GpuBuffers,
        renames: Renames,
    ) -> Result<Kernel, String> {
        let pipeline = compute_pipeline(ctx, &shader.module, entry)?;
        let bindings = shader.bindings(entry)?;
        let bind_group = Self::bind_group(ctx, &pipeline, entry, &bindings, state, None, renames)?;
        Ok(Kernel {
            entry,
            pipeline,
            bind_group,
            level_bind_groups: Vec::new(),
            bound_bytes: Self::bytes_bound(&bindings, state, None, renames),
            level_bytes: Vec::new(),
            max_per_dim: ctx.limits.max_compute_workgroups_per_dimension,
        })
    }

    /// For a multigrid entry point: one bind group per level, each with that level's slot of
    /// the `mg_level` uniform (see [`Kernel::dispatch_level`]).
    pub fn per_level(
        ctx: &GpuContext,
        shader: &Shader,
        entry: &'static str,
        state: &GpuBuffers,
    ) -> Result<Kernel, String> {
        Self::per_level_renamed(ctx, shader, entry, state, &[])
    }

    /// [`Kernel::per_level`] with [`Kernel::renamed`]'s buffer substitutions.
    pub fn per_level_renamed(
        ctx: &GpuContext,
        shader: &Shader,
        entry: &'static str,
        state: &GpuBuffers,
        renames: Renames,
    ) -> Result<Kernel, String> {
        let pipeline = compute_pipeline(ctx, &shader.module, entry)?;
        let bindings = shader.bindings(entry)?;
        let mut groups = Vec::new();
        let level_bytes = (0..state.levels.len())
            .map(|l| Self::bytes_bound(&bindings, state, Some(l), renames))
            .collect();
        for level in 0..state.levels.len() {
            groups.push(Self::bind_group(
                ctx,
                &pipeline,
                entry,
                &bindings,
                state,
                Some(level),
                renames,
            )?);
        }
        Ok(Kernel {
            entry,
            pipeline,
            bind_group: groups[0].clone(),
            level_bind_groups: groups,
            bound_bytes: Self::bytes_bound(&bindings, state, Some(0), renames),
            level_bytes,
            max_per_dim: ctx.limits.max_compute_workgroups_per_dimension,
        })
    }

    /// Storage bytes `bindings` bind (uniforms excluded). On multigrid level `level` a
    /// level-concatenated buffer counts that level's and the next's share of it, and the other
    /// buffers (level 0's vectors) count on level 0 only.
    fn bytes_bound(
        bindings: &[Binding],
        state: &GpuBuffers,
        level: Option<usize>,
        renames: Renames,
    ) -> u64 {
        let all: u64 = state.levels.iter().map(|l| l.cells as u64).sum();
        let share = level.map(|l| {
            let cells = |k: usize| state.levels.get(k).map_or(0, |v| v.cells as u64);
            (cells(l) + cells(l + 1)) as f64 / all.max(1) as f64
        });
        let mut bytes = 0u64;
        for b in bindings {
            let size = match b.kind {
                BindingKind::Uniform => continue,
                BindingKind::Texture => state.texture_by_name(&b.name).map_or(0, |t| {
                    let e = t.size();
                    e.width as u64
                        * e.height as u64
                        * t.format().block_copy_size(None).unwrap_or(4) as u64
                }),
                BindingKind::Storage => {
                    let name = renames
                        .iter()
                        .find(|(from, _)| *from == b.name)
                        .map_or(b.name.as_str(), |(_, to)| to);
                    state.by_name(name).map_or(0, |buf| buf.size())
                }
            };
            bytes += match share {
                None => size,
                Some(f) if LEVEL_CONCATENATED.contains(&b.name.as_str()) => {
                    (size as f64 * f) as u64
                }
                Some(_) if level == Some(0) => size,
                Some(_) => 0,
            };
        }
        bytes
    }

    /// The bind group of `entry`: every binding by name, and, for a level, the `mg_level`
    /// uniform slot of that level.
    fn bind_group(
        ctx: &GpuContext,
        pipeline: &wgpu::ComputePipeline,
        entry: &'static str,
        bindings: &[Binding],
        state: &GpuBuffers,
        level: Option<usize>,
        renames: Renames,
    ) -> Result<wgpu::BindGroup, String> {
        let layout = pipeline.get_bind_group_layout(0);
        // Texture views live until the bind group is created (it keeps what it needs).
        let mut views = Vec::new();
        for b in bindings {
            if b.kind == BindingKind::Texture {
                let texture = state.texture_by_name(&b.name).ok_or_else(|| {
                    format!("{entry} binds the texture `{}` (binding {}), which GpuBuffers does not have", b.name, b.binding)
                })?;
                views.push(texture.create_view(&Default::default()));
            }
        }
        let mut views = views.iter();
        let mut entries = Vec::with_capacity(bindings.len());
        for b in bindings {
            let resource = match (b.kind, b.name.as_str()) {
                (BindingKind::Texture, _) => {
                    wgpu::BindingResource::TextureView(views.next().expect("one view per texture"))
                }
                (_, "mg_level") => {
                    let level = level.ok_or_else(|| {
                        format!("{entry} reads mg_level: build it with Kernel::per_level")
                    })?;
                    wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                        buffer: &state.mg_level,
                        offset: level as u64 * buffers::MG_LEVEL_STRIDE,
                        size: wgpu::BufferSize::new(16),
                    })
                }
                (_, name) => state
                    .by_name(
                        renames
                            .iter()
                            .find(|(from, _)| *from == name)
                            .map_or(name, |(_, to)| to),
                    )
                    .ok_or_else(|| {
                        format!("{entry} binds `{name}` (binding {}), which no GPU buffer is called (src/gpu/buffers.rs)", b.binding)
                    })?
                    .as_entire_binding(),
            };
            entries.push(wgpu::BindGroupEntry {
                binding: b.binding,
                resource,
            });
        }
        let scope = ctx.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let bind_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(entry),
            layout: &layout,
            entries: &entries,
        });
        if let Some(e) = pollster::block_on(scope.pop()) {
            let names: Vec<&str> = bindings.iter().map(|b| b.name.as_str()).collect();
            return Err(format!("bind group of {entry} ({names:?}): {e}"));
        }
        Ok(bind_group)
    }

    /// Record a dispatch of `groups` workgroups on multigrid level `level`.
    pub fn dispatch_level(&self, pass: &mut wgpu::ComputePass<'_>, level: usize, groups: u32) {
        count_dispatch(self.level_bytes[level]);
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

    /// Record a dispatch whose workgroup counts (x, y, z: three u32) the device wrote into
    /// `args` at byte `offset`.
    pub fn dispatch_indirect(
        &self,
        pass: &mut wgpu::ComputePass<'_>,
        args: &wgpu::Buffer,
        offset: u64,
    ) {
        count_dispatch(self.bound_bytes);
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.bind_group, &[]);
        pass.dispatch_workgroups_indirect(args, offset);
    }

    /// Record a dispatch of x × y workgroups.
    pub fn dispatch_groups(&self, pass: &mut wgpu::ComputePass<'_>, x: u32, y: u32) {
        count_dispatch(self.bound_bytes);
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &self.bind_group, &[]);
        pass.dispatch_workgroups(x, y, 1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
