//! Every GPU buffer and texture of the simulation state (SPEC §3.4), from one table
//! ([`buffer_sizes`]): the members of [`Parcels`] and [`Fields`] (named, sized and uploaded from
//! their `MEMBERS`, so `Fields::solids_fraction` is the buffer `solids_fraction` and
//! `Parcels::pos` is `parcel_pos`), then the GPU-only scratch below; plus the `params` uniform
//! and the per-level `mg_level` uniform. Shaders bind them by these names (`super::Kernel`).
//! Each buffer is checked against the device's storage-binding and buffer-size limits before
//! anything is allocated.
//!
//! Upload writes the host state with `Queue::write_buffer`; download copies into staging
//! buffers, maps them and reads (tests and output only — never inside the time loop).
//!
//! To add a GPU-only buffer: a line in [`scratch_sizes`] (and the WGSL declaration). A new
//! `Fields` member needs nothing here.

use super::device::GpuContext;
use super::interface::STAT_SLOTS;
use crate::params::Params;
use crate::state::{pod_vec, Fields, Location, Member, Parcels, StepStats};

/// The step's reductions from the raw `step_stats` words (one word per `StepStats` field).
pub fn step_stats_from_words(bytes: &[u8]) -> StepStats {
    bytemuck::pod_read_unaligned(&bytes[..std::mem::size_of::<StepStats>()])
}

/// Smallest buffer we create (a zero-sized storage binding is invalid).
const MIN_BUFFER_BYTES: u64 = 16;

/// Slots of the `cg` buffer and partial sums per CG plane: the most CG invocations any adapter
/// layout uses (`pressure_solve::cg_layout`: at most 64 × 8 on a CPU adapter, 64 × 4 on a GPU).
pub const CG_MAX_PARTS: u64 = 512;
/// Bytes between the per-level slots of `mg_level` (wgpu's default
/// min_uniform_buffer_offset_alignment, the largest any adapter asks for).
pub const MG_LEVEL_STRIDE: u64 = 256;
/// Planes of CG partial sums: one per `pressure_solve::PLANE_*`, the last being `PLANE_DP`.
pub const CG_PLANES: u64 = super::pressure_solve::PLANE_DP as u64 + 1;

/// Bytes of the GPU buffer that mirrors `m`. Cell buffers are padded to whole blocks of four
/// cells, because the CG reads and writes them four cells at a time (vec4 blocks,
/// pressure_solve.wgsl); the padding stays zero.
fn member_bytes(m: &Member, p: &Params) -> u64 {
    let grid = p.grid();
    let mut count = m.location.count(&grid, p.n_parcels as usize) as u64;
    if m.location == Location::Cell {
        count = count.div_ceil(4) * 4;
    }
    m.planes as u64 * count * m.element_bytes as u64
}

/// GPU-only scratch buffers: name and bytes.
fn scratch_sizes(p: &Params) -> Vec<(&'static str, u64)> {
    let (nx, ny) = (p.nx as u64, p.ny as u64);
    let np = p.n_parcels as u64;
    let cells = nx * ny;
    let (f, v2, u) = (4u64, 8u64, 4u64);
    // Cells of every multigrid level (level 0 first) for the level-concatenated CG buffers.
    let levels = crate::multigrid::levels(p.nx, p.ny);
    let all_levels = crate::multigrid::total_cells(&levels) as u64;
    let blocks = cells.div_ceil(4) * 4;
    vec![
        ("step_stats", STAT_SLOTS as u64 * 4),
        (
            "statistics",
            std::mem::size_of::<crate::state::Statistics>() as u64,
        ),
        // the stress pass's shear stress at cell corners and normal viscous stresses per cell
        ("corner_shear_stress", (nx + 1) * (ny + 1) * f),
        ("solids_viscous_stress", cells * 16),
        // the stress pass's row bounds and its indirect workgroup counts
        ("stress_rows", super::stress::ROWS_WORDS as u64 * u),
        ("stress_dispatch", super::stress::DISPATCH_WORDS as u64 * u),
        // what a model computes but does not use, with `Skips::model_terms` off (stress.wgsl)
        (
            "discarded_terms",
            ((nx + 1) * ny + nx * (ny + 1) + cells) * f,
        ),
        // CG vectors (level 0, blocks of four) and the level-concatenated multigrid data
        ("cg_residual", blocks * f),
        ("cg_direction", blocks * f),
        ("cg_operator", blocks * f),
        ("cg_conductance", all_levels * 16),
        ("cg_preconditioned", all_levels * f),
        ("mg_diagonal", all_levels * f),
        ("mg_cell", all_levels * 16),
        ("mg_levels", levels.len() as u64 * 16),
        ("cg_partials", CG_PLANES * CG_MAX_PARTS * f),
        (
            "cg",
            CG_MAX_PARTS * std::mem::size_of::<super::pressure_solve::CgScalars>() as u64,
        ),
        // the projection's parcel operator (projection_parcels.wgsl): the pass's λ (blocks of
        // four, the CG's unknown), D, the block moments, the velocities before the first pass,
        // the join count
        ("projection_lambda", blocks * f),
        ("projection_on_d", cells * u),
        (
            "projection_moments",
            crate::physics::packing::PROJECTION_MOMENT_PLANES as u64 * (nx + 1) * (ny + 1) * u,
        ),
        ("projection_start_velocity", np * v2),
        ("projection_joined", 4 * u),
        // counting sort: key per parcel, n_cells + 1 bins, sorted copies of the parcel arrays
        ("parcel_key", np * u),
        ("sort_counts", (cells + 1) * u),
        ("parcel_pos_sorted", np * v2),
        ("parcel_vel_sorted", np * v2),
        ("parcel_drag_sorted", np * f),
        ("parcel_alive_sorted", np * u),
    ]
}

/// Byte size of every storage buffer for these parameters: the state members, then the
/// scratch.
pub fn buffer_sizes(p: &Params) -> Vec<(&'static str, u64)> {
    let members = Parcels::MEMBERS.iter().chain(Fields::MEMBERS);
    members
        .map(|m| (m.name, member_bytes(m, p)))
        .chain(scratch_sizes(p))
        .collect()
}

/// The GPU-only textures (`gather_advect.wgsl` says why textures): name, width, height, format.
/// Per face what `gather_advect` interpolates (velocity, ∂p/∂n, a_int, 0); per cell εp of the
/// cell and of its east neighbour (itself on the east wall).
/// Per face the packing correction velocity u_c (packing_correction.wgsl, packing_move).
/// And level 0 of the CG's conductances (pressure_solve.wgsl `cg_conductance_fine`), cell c at
/// texel (c mod [`CONDUCTANCE_TEXTURE_WIDTH`], c / width).
pub fn texture_sizes(p: &Params) -> [(&'static str, u32, u32, wgpu::TextureFormat); 6] {
    use wgpu::TextureFormat::Rgba32Float;
    let w = CONDUCTANCE_TEXTURE_WIDTH;
    [
        ("gather_face_x", p.nx + 1, p.ny, Rgba32Float),
        ("gather_face_y", p.nx, p.ny + 1, Rgba32Float),
        // rgba, not rg: rg32float has no storage-image format on GL/GLES backends.
        ("gather_solids_pair", p.nx, p.ny, Rgba32Float),
        // The packing correction's u_c per face (in .x), for packing_move's fetches.
        ("packing_face_x", p.nx + 1, p.ny, Rgba32Float),
        ("packing_face_y", p.nx, p.ny + 1, Rgba32Float),
        (
            "cg_conductance_fine",
            w,
            (p.nx * p.ny).div_ceil(w).max(1),
            Rgba32Float,
        ),
    ]
}

/// Row length of the `cg_conductance_fine` texture: a power of two, so `fine_texel`'s `%` and
/// `/` by this constant compile to a mask and a shift; 1024 keeps grids of up to 1024 ×
/// max_texture_dimension_2d cells (8.4 M at the WebGPU default of 8192) inside the texture.
pub const CONDUCTANCE_TEXTURE_WIDTH: u32 = 1024;

/// Bytes of the textures of [`texture_sizes`].
fn texture_bytes(p: &Params) -> u64 {
    texture_sizes(p)
        .iter()
        .map(|(_, w, h, f)| *w as u64 * *h as u64 * f.block_copy_size(None).unwrap_or(16) as u64)
        .sum()
}

/// `Ok` when no invocation of a kernel would run more loop iterations than a CPU adapter allows
/// (`pressure_solve::LAVAPIPE_LOOP_BUDGET`): the CG at its widest layout, and the sort's
/// single-workgroup scan (⌈bins / WG⌉ twice, plus WG for its first invocation).
pub fn check_loop_budget(p: &Params, adapter: &str) -> Result<(), String> {
    use super::pressure_solve::{cg_loop_iterations, LAVAPIPE_LOOP_BUDGET};
    let cells = p.nx * p.ny;
    let wg = super::WORKGROUP_SIZE as u64;
    let checks = [
        (
            "pressure_solve",
            cg_loop_iterations(p.nx, p.ny, CG_MAX_PARTS as u32),
        ),
        ("sort_scan", 2 * (cells as u64 + 1).div_ceil(wg) + wg),
    ];
    for (kernel, iterations) in checks {
        if iterations > LAVAPIPE_LOOP_BUDGET {
            return Err(format!(
                "a grid of {} x {} = {cells} cells needs {iterations} loop iterations per invocation in {kernel}, \
                 more than {adapter} runs correctly ({LAVAPIPE_LOOP_BUDGET}: lavapipe ends every loop of an invocation \
                 after 65 535); use a coarser grid (domain.nx, domain.ny) or a hardware GPU",
                p.nx, p.ny
            ));
        }
    }
    Ok(())
}

/// `Ok` when every buffer and texture fits the device's limits; otherwise the first that does
/// not, by name.
pub fn check_sizes(p: &Params, limits: &wgpu::Limits, adapter: &str) -> Result<(), String> {
    let binding = limits.max_storage_buffer_binding_size;
    let buffer = limits.max_buffer_size;
    for (name, bytes) in buffer_sizes(p) {
        if bytes > binding {
            return Err(format!(
                "GPU buffer {name} needs {bytes} bytes, above the adapter's max_storage_buffer_binding_size of {binding} bytes \
                 ({adapter}; nx = {}, ny = {}, parcels = {})",
                p.nx, p.ny, p.n_parcels
            ));
        }
        if bytes > buffer {
            return Err(format!(
                "GPU buffer {name} needs {bytes} bytes, above the adapter's max_buffer_size of {buffer} bytes \
                 ({adapter}; nx = {}, ny = {}, parcels = {})",
                p.nx, p.ny, p.n_parcels
            ));
        }
    }
    let side = limits.max_texture_dimension_2d;
    for (name, w, h, _) in texture_sizes(p) {
        if w.max(h) > side {
            return Err(format!(
                "GPU texture {name} needs {w} x {h} texels, above the adapter's max_texture_dimension_2d of {side} \
                 ({adapter}; nx = {}, ny = {})",
                p.nx, p.ny
            ));
        }
    }
    Ok(())
}

/// All GPU buffers and textures of the state.
pub struct GpuBuffers {
    /// Host copy of what `params` holds.
    pub host_params: Params,
    /// The uniform `Params` block (group 0, binding 0 of every pass).
    pub params: wgpu::Buffer,
    /// The same `Params` as a storage buffer (`storage_params` in common.wgsl), which the
    /// branches on parameters alone read: lavapipe recompiles, at every dispatch, a kernel whose
    /// branch reads only uniforms, and keeps each copy (docs/decisions/0025).
    pub storage_params: wgpu::Buffer,
    /// Every storage buffer of [`buffer_sizes`], by name.
    storage: Vec<(&'static str, wgpu::Buffer)>,
    /// Every texture of [`texture_sizes`], by name.
    textures: Vec<(&'static str, wgpu::Texture)>,
    /// One 256-byte storage slot per level holding its index (`mg_level` in multigrid.wgsl);
    /// each level's bind group points at its slot. Storage, not uniform, for the reason of
    /// `storage_params`.
    pub mg_level: wgpu::Buffer,
    pub levels: Vec<crate::multigrid::MgLevel>,
    /// Slots of the `cg` buffer (one `pressure_solve::CgScalars` per CG invocation).
    pub cg_slots: u32,
    /// Whether `accumulators` holds the planes in pairs of one 64-bit atomic per cell
    /// (`scatter_sums_i64.wgsl`, where the adapter has 64-bit atomics) instead of one i32 plane
    /// per sum (`scatter_sums_i32.wgsl`); see `super::scatter::pack_accumulators`.
    pub paired_accumulators: bool,
    /// Total bytes of all buffers and textures.
    pub total_bytes: u64,
}

impl GpuBuffers {
    /// Allocate every buffer for `p` (zero-filled) and upload `p`.
    pub fn new(ctx: &GpuContext, p: &Params) -> Result<GpuBuffers, String> {
        check_sizes(p, &ctx.limits, &ctx.adapter_info.name)?;
        if ctx.adapter_info.device_type == wgpu::DeviceType::Cpu {
            check_loop_budget(p, &ctx.adapter_info.name)?;
        }
        let validation = ctx.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let oom = ctx.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let sizes = buffer_sizes(p);
        let storage = sizes
            .iter()
            .map(|&(name, bytes)| {
                let buffer = ctx.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some(name),
                    size: bytes.max(MIN_BUFFER_BYTES),
                    usage: wgpu::BufferUsages::STORAGE
                        | wgpu::BufferUsages::COPY_SRC
                        | wgpu::BufferUsages::COPY_DST
                        | if name == "stress_dispatch" {
                            wgpu::BufferUsages::INDIRECT
                        } else {
                            wgpu::BufferUsages::empty()
                        },
                    mapped_at_creation: false,
                });
                (name, buffer)
            })
            .collect();
        let textures = texture_sizes(p)
            .iter()
            .map(|&(name, width, height, format)| {
                let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
                    label: Some(name),
                    size: wgpu::Extent3d {
                        width,
                        height,
                        depth_or_array_layers: 1,
                    },
                    mip_level_count: 1,
                    sample_count: 1,
                    dimension: wgpu::TextureDimension::D2,
                    format,
                    usage: wgpu::TextureUsages::TEXTURE_BINDING
                        | wgpu::TextureUsages::STORAGE_BINDING,
                    view_formats: &[],
                });
                (name, texture)
            })
            .collect();
        let small = |label, size, usage| {
            ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: usage | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let params_bytes = std::mem::size_of::<Params>() as u64;
        let params = small("params", params_bytes, wgpu::BufferUsages::UNIFORM);
        let storage_params = small("storage_params", params_bytes, wgpu::BufferUsages::STORAGE);
        let levels = crate::multigrid::levels(p.nx, p.ny);
        let mg_level = small(
            "mg_level",
            MG_LEVEL_STRIDE * levels.len() as u64,
            wgpu::BufferUsages::STORAGE,
        );
        let buffers = GpuBuffers {
            host_params: *p,
            params,
            storage_params,
            storage,
            textures,
            mg_level,
            levels,
            cg_slots: CG_MAX_PARTS as u32,
            paired_accumulators: super::scatter::paired_accumulators(ctx),
            total_bytes: sizes.iter().map(|(_, b)| *b).sum::<u64>() + texture_bytes(p),
        };
        let total = buffers.total_bytes;
        if let Some(e) = pollster::block_on(oom.pop()) {
            return Err(format!(
                "out of GPU memory allocating {total} bytes of state buffers on {}: {e}",
                ctx.adapter_info.name
            ));
        }
        if let Some(e) = pollster::block_on(validation.pop()) {
            return Err(format!(
                "creating the state buffers on {}: {e}",
                ctx.adapter_info.name
            ));
        }
        buffers.write_params_bytes(ctx, p);
        for l in 0..buffers.levels.len() {
            ctx.queue.write_buffer(
                &buffers.mg_level,
                l as u64 * MG_LEVEL_STRIDE,
                bytemuck::bytes_of(&(l as u32)),
            );
        }
        ctx.queue.write_buffer(
            buffers.buffer("mg_levels"),
            0,
            bytemuck::cast_slice(&buffers.levels),
        );
        Ok(buffers)
    }

    /// The storage buffer (or, for `params`, the uniform) whose WGSL variable name is `name`.
    pub fn by_name(&self, name: &str) -> Option<&wgpu::Buffer> {
        match name {
            "params" => return Some(&self.params),
            "storage_params" => return Some(&self.storage_params),
            _ => {}
        }
        self.storage
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, b)| b)
    }

    /// The buffer `name` of [`buffer_sizes`]; a name that is not there is a bug in the caller.
    pub fn buffer(&self, name: &str) -> &wgpu::Buffer {
        self.by_name(name)
            .unwrap_or_else(|| panic!("no GPU buffer named {name} (src/gpu/buffers.rs)"))
    }

    /// The texture whose WGSL variable name is `name`: the sampled view (`gather_face_x`) or the
    /// storage view that writes it (`gather_face_x_out`).
    pub fn texture_by_name(&self, name: &str) -> Option<&wgpu::Texture> {
        let name = name.strip_suffix("_out").unwrap_or(name);
        self.textures
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, t)| t)
    }

    pub fn n_parcels(&self) -> u32 {
        self.host_params.n_parcels
    }
    pub fn n_cells(&self) -> u32 {
        self.host_params.nx * self.host_params.ny
    }

    /// Replace the uniform parameters (Δt changes every step). The grid and parcel count fix the
    /// buffer sizes, so they must not change.
    pub fn write_params(&mut self, ctx: &GpuContext, p: &Params) -> Result<(), String> {
        let h = &self.host_params;
        if (p.nx, p.ny, p.n_parcels) != (h.nx, h.ny, h.n_parcels) {
            return Err(format!(
                "Params changed the buffer sizes (nx, ny, n_parcels) from ({}, {}, {}) to ({}, {}, {}): create new GpuBuffers",
                h.nx, h.ny, h.n_parcels, p.nx, p.ny, p.n_parcels
            ));
        }
        self.host_params = *p;
        self.write_params_bytes(ctx, p);
        Ok(())
    }

    /// Queue `p` into both copies: `params` (uniform) and `storage_params` (storage).
    fn write_params_bytes(&self, ctx: &GpuContext, p: &Params) {
        ctx.queue
            .write_buffer(&self.params, 0, bytemuck::bytes_of(p));
        ctx.queue
            .write_buffer(&self.storage_params, 0, bytemuck::bytes_of(p));
    }

    /// Write the whole host state into the GPU buffers (queued; visible to the next submit).
    pub fn upload(
        &self,
        ctx: &GpuContext,
        parcels: &Parcels,
        fields: &Fields,
    ) -> Result<(), String> {
        let p = &self.host_params;
        let (grid, np) = (p.grid(), p.n_parcels as usize);
        let members = Parcels::MEMBERS.iter().chain(Fields::MEMBERS);
        let lens = parcels
            .member_lens()
            .into_iter()
            .chain(fields.member_lens());
        let bytes = parcels
            .member_bytes()
            .into_iter()
            .chain(fields.member_bytes());
        for ((m, len), bytes) in members.zip(lens).zip(bytes) {
            let want = m.len(&grid, np);
            if len != want {
                return Err(format!(
                    "upload: {} has {len} entries, the GPU buffers were sized for {want}",
                    m.name
                ));
            }
            if bytes.is_empty() {
                continue;
            }
            let buffer = self.buffer(m.name);
            if m.name == "accumulators" {
                let words = self.device_accumulators(&fields.accumulators);
                ctx.queue
                    .write_buffer(buffer, 0, bytemuck::cast_slice(&words));
            } else {
                ctx.queue.write_buffer(buffer, 0, bytes);
            }
        }
        Ok(())
    }

    /// Read the whole state back (one submit, one wait).
    pub fn download(
        &self,
        ctx: &GpuContext,
        parcels: &mut Parcels,
        fields: &mut Fields,
    ) -> Result<(), String> {
        let p = &self.host_params;
        let (grid, np) = (p.grid(), p.n_parcels as usize);
        let list: Vec<(&wgpu::Buffer, u64)> = Parcels::MEMBERS
            .iter()
            .chain(Fields::MEMBERS)
            .map(|m| {
                let bytes = (m.len(&grid, np) * m.element_bytes) as u64;
                (self.buffer(m.name), bytes)
            })
            .collect();
        let mut data = read_buffers(ctx, &list)?;
        let fields_data = data.split_off(Parcels::MEMBERS.len());
        *parcels = Parcels::from_member_bytes(&data);
        *fields = Fields::from_member_bytes(&fields_data);
        fields.accumulators = self.host_accumulators(std::mem::take(&mut fields.accumulators));
        Ok(())
    }

    /// The grid fields alone, as [`Self::download`] reads them.
    pub fn download_fields(&self, ctx: &GpuContext, fields: &mut Fields) -> Result<(), String> {
        let grid = self.host_params.grid();
        let list: Vec<(&wgpu::Buffer, u64)> = Fields::MEMBERS
            .iter()
            .map(|m| {
                let bytes = (m.len(&grid, 0) * m.element_bytes) as u64;
                (self.buffer(m.name), bytes)
            })
            .collect();
        *fields = Fields::from_member_bytes(&read_buffers(ctx, &list)?);
        fields.accumulators = self.host_accumulators(std::mem::take(&mut fields.accumulators));
        Ok(())
    }

    /// The fixed-point sums (ACC_PLANES × n_cells, the CPU's plane layout).
    pub fn read_accumulators(&self, ctx: &GpuContext) -> Result<Vec<i32>, String> {
        let words = read_vec(
            ctx,
            self.buffer("accumulators"),
            crate::state::ACC_PLANES * self.n_cells() as usize,
        )?;
        Ok(self.host_accumulators(words))
    }

    /// Plane-layout sums in the device's layout.
    fn device_accumulators(&self, planes: &[i32]) -> Vec<i32> {
        if self.paired_accumulators {
            super::scatter::pack_accumulators(planes, self.n_cells() as usize)
        } else {
            planes.to_vec()
        }
    }

    /// The device's words in the plane layout.
    fn host_accumulators(&self, words: Vec<i32>) -> Vec<i32> {
        if self.paired_accumulators {
            super::scatter::unpack_accumulators(&words, self.n_cells() as usize)
        } else {
            words
        }
    }

    /// The step's reductions, then zero them for the next step (both in one submit).
    pub fn read_step_stats(&self, ctx: &GpuContext) -> Result<StepStats, String> {
        let words: Vec<u32> = read_vec(ctx, self.buffer("step_stats"), STAT_SLOTS)?;
        let mut enc = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("clear step_stats"),
            });
        self.clear_step_stats(&mut enc);
        ctx.queue.submit([enc.finish()]);
        Ok(step_stats_from_words(bytemuck::cast_slice(&words)))
    }

    /// Record a reset of the step statistics.
    pub fn clear_step_stats(&self, encoder: &mut wgpu::CommandEncoder) {
        encoder.clear_buffer(self.buffer("step_stats"), 0, None);
    }
}

/// Read the first `count` elements of `buffer`.
pub fn read_vec<T: bytemuck::Pod>(
    ctx: &GpuContext,
    buffer: &wgpu::Buffer,
    count: usize,
) -> Result<Vec<T>, String> {
    let bytes = (count * std::mem::size_of::<T>()) as u64;
    Ok(pod_vec(&read_buffers(ctx, &[(buffer, bytes)])?[0]))
}

/// Copy the first `bytes` of each buffer into a staging buffer, map them all and return their
/// contents: one submit and one (time-limited) wait for the whole list.
pub fn read_buffers(
    ctx: &GpuContext,
    list: &[(&wgpu::Buffer, u64)],
) -> Result<Vec<Vec<u8>>, String> {
    let mut encoder = ctx
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("download"),
        });
    let mut staging = Vec::with_capacity(list.len());
    for (src, bytes) in list {
        let bytes = *bytes;
        if bytes == 0 {
            staging.push(None);
            continue;
        }
        assert!(
            bytes % wgpu::COPY_BUFFER_ALIGNMENT == 0,
            "download size {bytes} is not a multiple of 4"
        );
        let dst = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("staging"),
            size: bytes,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        encoder.copy_buffer_to_buffer(src, 0, &dst, 0, bytes);
        staging.push(Some(dst));
    }
    let submission = ctx.queue.submit([encoder.finish()]);
    let (tx, rx) = std::sync::mpsc::channel();
    let mut pending = 0;
    for (k, s) in staging.iter().enumerate() {
        if let Some(b) = s {
            let tx = tx.clone();
            b.map_async(wgpu::MapMode::Read, .., move |r| {
                let _ = tx.send((k, r));
            });
            pending += 1;
        }
    }
    drop(tx);
    ctx.wait(Some(submission))?;
    let mut polled_again = false;
    while pending > 0 {
        match rx.try_recv() {
            Ok((_, Ok(()))) => pending -= 1,
            Ok((k, Err(e))) => return Err(format!("mapping download buffer {k}: {e}")),
            Err(_) if !polled_again => {
                // Map callbacks run inside poll; one more full wait delivers any stragglers.
                ctx.wait(None)?;
                polled_again = true;
            }
            Err(_) => return Err("download: the GPU finished but a buffer was not mapped".into()),
        }
    }
    let mut out = Vec::with_capacity(staging.len());
    for s in &staging {
        match s {
            None => out.push(Vec::new()),
            Some(b) => {
                let view = b
                    .get_mapped_range(..)
                    .map_err(|e| format!("reading a download buffer: {e}"))?;
                out.push(view.to_vec());
                drop(view);
                b.unmap();
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buffer_size_check_names_the_buffer() {
        let mut p: Params = bytemuck::Zeroable::zeroed();
        p.nx = 10;
        p.ny = 10;
        p.n_parcels = 1_000_000;
        let limits = wgpu::Limits {
            max_storage_buffer_binding_size: 4_000_000,
            ..wgpu::Limits::defaults()
        };
        let e = check_sizes(&p, &limits, "test adapter").unwrap_err();
        assert!(
            e.contains("parcel_pos") && e.contains("8000000") && e.contains("4000000"),
            "{e}"
        );
        p.n_parcels = 1000;
        assert!(check_sizes(&p, &limits, "test adapter").is_ok());
        // A grid whose buffers fit but whose x-face texture is wider than the adapter allows.
        p.nx = 8192;
        p.ny = 2;
        let e = check_sizes(&p, &wgpu::Limits::defaults(), "test adapter").unwrap_err();
        assert!(
            e.contains("gather_face_x") && e.contains("8193 x 2") && e.contains("8192"),
            "{e}"
        );
    }

    /// lavapipe ends an invocation's loops after 65 535 iterations: the CG widens its layout to
    /// stay inside the budget, and a grid too large even at the widest is refused by name.
    #[test]
    fn loop_budget_widens_the_cg_then_refuses_the_grid() {
        use crate::gpu::pressure_solve::{cg_layout, cg_loop_iterations, LAVAPIPE_LOOP_BUDGET};
        let cpu = wgpu::DeviceType::Cpu;
        let (wg, groups) = cg_layout(cpu, 90, 140);
        assert!(cg_loop_iterations(90, 140, wg * groups) <= LAVAPIPE_LOOP_BUDGET);
        // 1 M cells would pass the budget with two 8-wide workgroups; the layout widens.
        assert!(cg_loop_iterations(1000, 1000, 8 * 2) > LAVAPIPE_LOOP_BUDGET);
        let (wg, wide) = cg_layout(cpu, 1000, 1000);
        assert!(cg_loop_iterations(1000, 1000, wg * wide) <= LAVAPIPE_LOOP_BUDGET);
        let case = |nx: u32, ny: u32| {
            let mut p: Params = bytemuck::Zeroable::zeroed();
            p.nx = nx;
            p.ny = ny;
            p
        };
        assert!(check_loop_budget(&case(1000, 1000), "lavapipe").is_ok());
        let e = check_loop_budget(&case(4000, 4000), "lavapipe").unwrap_err();
        assert!(
            e.contains("pressure_solve") && e.contains("4000 x 4000"),
            "{e}"
        );
    }
}
