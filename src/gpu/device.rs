//! Headless wgpu device creation: adapter listing (for `fluidbed info`), adapter choice, and the
//! [`GpuContext`] every GPU pass runs on.
//!
//! Adapter preference: a discrete GPU, then an integrated or virtual GPU, then anything else,
//! then a CPU adapter (Mesa lavapipe); among equals, a native API (Vulkan, Metal, DX12) before
//! OpenGL, then enumeration order. Adapters without compute shaders are never picked.
//! `FLUIDBED_ADAPTER=<text>` restricts the choice to adapters whose name contains the text
//! (case-insensitive); wgpu's own `WGPU_BACKEND` (e.g. `vulkan`) restricts the backends.
//!
//! The device is created with the adapter's own limits for what the solver needs (storage
//! buffers per stage, storage binding size, buffer size, compute workgroup limits), because
//! wgpu's defaults (8 storage buffers, 128 MiB bindings, 256 MiB buffers) are lower than what
//! real adapters offer. `TIMESTAMP_QUERY` and the 64-bit integer features are enabled when the
//! adapter has them and are never required.

use std::time::Duration;

/// Upper bound on any single wait for the device (a stuck or lost device becomes an error, not a
/// hang). Generous: a 100 M-parcel pass on lavapipe takes about a second.
pub const WAIT_TIMEOUT: Duration = Duration::from_secs(120);

/// Optional features fluidbed enables when the adapter offers them.
pub fn optional_features() -> wgpu::Features {
    wgpu::Features::TIMESTAMP_QUERY
        | wgpu::Features::SHADER_INT64
        | wgpu::Features::SHADER_INT64_ATOMIC_MIN_MAX
        | wgpu::Features::SHADER_INT64_ATOMIC_ALL_OPS
}

/// The device, its queue and what it was created with.
pub struct GpuContext {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub adapter_info: wgpu::AdapterInfo,
    /// Limits the device was created with (what validation enforces).
    pub limits: wgpu::Limits,
    /// Features the device was created with.
    pub features: wgpu::Features,
}

impl GpuContext {
    /// "name (backend, device type)".
    pub fn describe(&self) -> String {
        format!(
            "{} ({}, {})",
            self.adapter_info.name,
            self.adapter_info.backend,
            device_type_str(self.adapter_info.device_type)
        )
    }

    pub fn has_timestamps(&self) -> bool {
        self.features.contains(wgpu::Features::TIMESTAMP_QUERY)
    }

    /// Block until `submission` (or, with `None`, everything submitted so far) has finished, at
    /// most [`WAIT_TIMEOUT`]; map callbacks run inside.
    pub fn wait(&self, submission: Option<wgpu::SubmissionIndex>) -> Result<(), String> {
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: submission,
                timeout: Some(WAIT_TIMEOUT),
            })
            .map(|_| ())
            .map_err(|e| format!("waiting for the GPU ({}): {e}", self.adapter_info.name))
    }
}

/// One adapter as `fluidbed info` shows it.
#[derive(Clone, Debug, PartialEq)]
pub struct AdapterSummary {
    pub name: String,
    /// "vulkan", "metal", "dx12", "gl", ...
    pub backend: String,
    /// "discrete", "integrated", "virtual", "cpu", "other".
    pub device_type: String,
    pub driver: String,
    pub driver_info: String,
    /// Can run compute shaders (adapters that cannot are never picked).
    pub compute: bool,
    pub max_storage_buffers_per_shader_stage: u32,
    pub max_storage_buffer_binding_size: u64,
    pub max_buffer_size: u64,
    pub max_compute_invocations_per_workgroup: u32,
    pub max_compute_workgroups_per_dimension: u32,
    pub timestamp_query: bool,
    pub shader_int64: bool,
    pub int64_atomics: bool,
    pub float32_atomics: bool,
    pub subgroups: bool,
    /// The adapter `gpu_context` (and `--backend auto`) would pick.
    pub preferred: bool,
}

impl std::fmt::Display for AdapterSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mib = |b: u64| b as f64 / (1024.0 * 1024.0);
        let mut feats = Vec::new();
        for (on, n) in [
            (self.timestamp_query, "timestamp-query"),
            (self.shader_int64, "int64"),
            (self.int64_atomics, "int64-atomics"),
            (self.float32_atomics, "f32-atomics"),
            (self.subgroups, "subgroups"),
        ] {
            if on {
                feats.push(n);
            }
        }
        write!(
            f,
            "{}{} [{}, {}] driver {} {}; storage buffers/stage {}, storage binding {:.0} MiB, buffer {:.0} MiB, \
             invocations/workgroup {}, workgroups/dim {}; features: {}{}",
            if self.preferred { "* " } else { "  " },
            self.name,
            self.backend,
            self.device_type,
            self.driver,
            self.driver_info,
            self.max_storage_buffers_per_shader_stage,
            mib(self.max_storage_buffer_binding_size),
            mib(self.max_buffer_size),
            self.max_compute_invocations_per_workgroup,
            self.max_compute_workgroups_per_dimension,
            if feats.is_empty() { "none".to_string() } else { feats.join(", ") },
            if self.compute { "" } else { " (no compute shaders: unusable)" },
        )
    }
}

pub fn device_type_str(t: wgpu::DeviceType) -> &'static str {
    match t {
        wgpu::DeviceType::DiscreteGpu => "discrete",
        wgpu::DeviceType::IntegratedGpu => "integrated",
        wgpu::DeviceType::VirtualGpu => "virtual",
        wgpu::DeviceType::Cpu => "cpu",
        wgpu::DeviceType::Other => "other",
    }
}

/// Rank of an adapter (lower is better): device type first, then native API over GL.
pub fn adapter_rank(info: &wgpu::AdapterInfo) -> u32 {
    let ty = match info.device_type {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu | wgpu::DeviceType::VirtualGpu => 1,
        wgpu::DeviceType::Other => 2,
        wgpu::DeviceType::Cpu => 3,
    };
    let api = match info.backend {
        wgpu::Backend::Vulkan | wgpu::Backend::Metal | wgpu::Backend::Dx12 => 0,
        _ => 1,
    };
    ty * 2 + api
}

fn can_compute(a: &wgpu::Adapter) -> bool {
    a.get_downlevel_capabilities()
        .flags
        .contains(wgpu::DownlevelFlags::COMPUTE_SHADERS)
}

fn name_filter() -> Option<String> {
    std::env::var("FLUIDBED_ADAPTER")
        .ok()
        .map(|s| s.trim().to_lowercase())
        .filter(|s| !s.is_empty())
}

/// Index of the adapter to use, by the preference order above (stable: the first of equals).
pub fn pick_adapter(adapters: &[wgpu::Adapter]) -> Option<usize> {
    let filter = name_filter();
    adapters
        .iter()
        .enumerate()
        .filter(|(_, a)| can_compute(a))
        .filter(|(_, a)| match &filter {
            Some(f) => a.get_info().name.to_lowercase().contains(f),
            None => true,
        })
        .min_by_key(|(i, a)| (adapter_rank(&a.get_info()), *i))
        .map(|(i, _)| i)
}

/// The adapters of the native APIs (Vulkan, Metal, DX12); OpenGL only where none of them has an
/// adapter, or where `WGPU_BACKEND` asks for it. (Probing OpenGL makes Mesa's EGL print to stderr on
/// a headless machine, which would break the one-line error contract of the CLI.)
fn instance_and_adapters() -> (wgpu::Backends, Vec<wgpu::Adapter>) {
    let from_env = std::env::var_os("WGPU_BACKEND").is_some();
    let enumerate = |backends: Option<wgpu::Backends>| {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        if let Some(b) = backends {
            desc.backends = b;
        }
        let chosen = desc.backends;
        let instance = wgpu::Instance::new(desc);
        let adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
        (chosen, adapters)
    };
    if from_env {
        return enumerate(None);
    }
    let (chosen, adapters) = enumerate(Some(wgpu::Backends::PRIMARY));
    if !adapters.is_empty() {
        return (chosen, adapters);
    }
    enumerate(Some(wgpu::Backends::all()))
}

fn summarize(a: &wgpu::Adapter, preferred: bool) -> AdapterSummary {
    let info = a.get_info();
    let l = a.limits();
    let f = a.features();
    AdapterSummary {
        name: info.name.clone(),
        backend: info.backend.to_str().to_string(),
        device_type: device_type_str(info.device_type).to_string(),
        driver: info.driver.clone(),
        driver_info: info.driver_info.clone(),
        compute: can_compute(a),
        max_storage_buffers_per_shader_stage: l.max_storage_buffers_per_shader_stage,
        max_storage_buffer_binding_size: l.max_storage_buffer_binding_size,
        max_buffer_size: l.max_buffer_size,
        max_compute_invocations_per_workgroup: l.max_compute_invocations_per_workgroup,
        max_compute_workgroups_per_dimension: l.max_compute_workgroups_per_dimension,
        timestamp_query: f.contains(wgpu::Features::TIMESTAMP_QUERY),
        shader_int64: f.contains(wgpu::Features::SHADER_INT64),
        int64_atomics: f.contains(wgpu::Features::SHADER_INT64_ATOMIC_ALL_OPS),
        float32_atomics: f.contains(wgpu::Features::SHADER_FLOAT32_ATOMIC),
        subgroups: f.contains(wgpu::Features::SUBGROUP),
        preferred,
    }
}

/// Every adapter [`instance_and_adapters`] finds (honouring `WGPU_BACKEND`), the preferred one marked.
pub fn list_adapters() -> Vec<AdapterSummary> {
    let (_, adapters) = instance_and_adapters();
    let pick = pick_adapter(&adapters);
    adapters
        .iter()
        .enumerate()
        .map(|(i, a)| summarize(a, Some(i) == pick))
        .collect()
}

/// The limits requested from `adapter`: wgpu's defaults (lowered where the adapter is weaker),
/// raised to the adapter's own values for everything a compute solver sizes by.
pub fn requested_limits(adapter: &wgpu::Limits) -> wgpu::Limits {
    let mut l = wgpu::Limits::defaults().or_worse_values_from(adapter);
    l.max_storage_buffers_per_shader_stage = adapter.max_storage_buffers_per_shader_stage;
    l.max_storage_buffer_binding_size = adapter.max_storage_buffer_binding_size;
    l.max_buffer_size = adapter.max_buffer_size;
    l.max_uniform_buffer_binding_size = adapter.max_uniform_buffer_binding_size;
    l.max_bindings_per_bind_group = adapter.max_bindings_per_bind_group;
    l.max_compute_workgroup_storage_size = adapter.max_compute_workgroup_storage_size;
    l.max_compute_invocations_per_workgroup = adapter.max_compute_invocations_per_workgroup;
    l.max_compute_workgroup_size_x = adapter.max_compute_workgroup_size_x;
    l.max_compute_workgroup_size_y = adapter.max_compute_workgroup_size_y;
    l.max_compute_workgroup_size_z = adapter.max_compute_workgroup_size_z;
    l.max_compute_workgroups_per_dimension = adapter.max_compute_workgroups_per_dimension;
    // The textures are sized by the grid (src/gpu/buffers.rs texture_sizes).
    l.max_texture_dimension_2d = adapter.max_texture_dimension_2d;
    l
}

/// Create the device on the preferred adapter. `Err` is one line saying why there is none.
pub fn gpu_context() -> crate::Result<GpuContext> {
    context_on_preferred_adapter().map_err(crate::Error::Gpu)
}

fn context_on_preferred_adapter() -> Result<GpuContext, String> {
    let (backends, adapters) = instance_and_adapters();
    let Some(index) = pick_adapter(&adapters) else {
        let seen: Vec<String> = adapters
            .iter()
            .map(|a| {
                let i = a.get_info();
                format!("{} [{}]", i.name, i.backend)
            })
            .collect();
        return Err(if adapters.is_empty() {
            format!("no adapter found for backends {backends:?} (install a GPU driver or Mesa lavapipe: mesa-vulkan-drivers)")
        } else if let Some(f) = name_filter() {
            format!(
                "no compute-capable adapter matches FLUIDBED_ADAPTER={f:?}; found: {}",
                seen.join(", ")
            )
        } else {
            format!(
                "no adapter can run compute shaders; found: {}",
                seen.join(", ")
            )
        });
    };
    let adapter = &adapters[index];
    let adapter_info = adapter.get_info();
    let limits = requested_limits(&adapter.limits());
    let features = adapter.features() & optional_features();
    let desc = wgpu::DeviceDescriptor {
        label: Some("fluidbed"),
        required_features: features,
        required_limits: limits.clone(),
        experimental_features: wgpu::ExperimentalFeatures::disabled(),
        memory_hints: wgpu::MemoryHints::Performance,
        trace: wgpu::Trace::Off,
    };
    let (device, queue) = pollster::block_on(adapter.request_device(&desc)).map_err(|e| {
        format!(
            "creating a device on {} ({}): {e}",
            adapter_info.name, adapter_info.backend
        )
    })?;
    Ok(GpuContext {
        limits: device.limits(),
        features: device.features(),
        device,
        queue,
        adapter_info,
    })
}

/// For tests: the context, or `None` after printing "skipping <test>: no GPU adapter (<reason>)".
/// With `FLUIDBED_REQUIRE_GPU=1` a missing adapter panics instead (CI must not skip silently).
pub fn require_gpu_or_skip(test_name: &str) -> Option<GpuContext> {
    match gpu_context() {
        Ok(ctx) => Some(ctx),
        Err(reason) => {
            let required = std::env::var("FLUIDBED_REQUIRE_GPU")
                .map(|v| v.trim() == "1")
                .unwrap_or(false);
            if required {
                panic!(
                    "{test_name}: FLUIDBED_REQUIRE_GPU=1 but there is no GPU adapter ({reason})"
                );
            }
            println!("skipping {test_name}: no GPU adapter ({reason})");
            None
        }
    }
}
