//! Every GPU buffer of the simulation state (SPEC §3.4), named after the `Parcels` / `Fields`
//! members they mirror (`parcel_pos` ↔ `Parcels::pos`, `solids_fraction` ↔
//! `Fields::solids_fraction`, ...), plus the `params` uniform buffer and the `step_stats`
//! atomics. Sizes come from [`Params`] (nx, ny, n_parcels); each buffer is checked against the
//! device's storage-binding and buffer-size limits before anything is allocated.
//!
//! Upload writes the host state with `Queue::write_buffer`; download copies into staging
//! buffers, maps them and reads (tests and output only — never inside the time loop).
//!
//! To add a buffer: a field here, a line in [`buffer_sizes`], a `mk(..)` line in
//! [`GpuBuffers::new`], and (if it mirrors host state) a line in `upload` and `download`.

use super::device::GpuContext;
use crate::params::Params;
use crate::state::{Fields, Parcels, StepStats, ACC_PLANES};
use bytemuck::Pod;

/// Slots of the `step_stats` buffer (u32 each; maxima are f32 bit patterns folded with
/// atomicMax, valid because non-negative floats order like their bits). Mirrored as `STAT_*`
/// in `shaders/common.wgsl`.
pub const STAT_MAX_SOLIDS_FRACTION: usize = 0;
pub const STAT_MAX_GAS_SPEED: usize = 1;
pub const STAT_MAX_PARCEL_SPEED: usize = 2;
pub const STAT_MAX_STRESS_WAVE_SPEED: usize = 3;
pub const STAT_MAX_SOLIDS_VISCOSITY: usize = 4;
pub const STAT_MAX_PACKING_RATE: usize = 5;
pub const STAT_PARCELS_REMOVED: usize = 6;
pub const STAT_PARCELS_SPEED_CAPPED: usize = 7;
pub const STAT_NON_FINITE: usize = 8;
/// One slot per `StepStats` field (a unit test checks the count against the struct).
pub const STAT_SLOTS: usize = 9;

/// Decode the raw `step_stats` words. (Field by field on a default, so a new `StepStats` field
/// does not break the build; the unit test `one_stat_slot_per_step_stats_field` catches it.)
#[allow(clippy::field_reassign_with_default)]
pub fn step_stats_from_words(w: &[u32]) -> StepStats {
    let mut s = StepStats::default();
    s.max_solids_fraction = f32::from_bits(w[STAT_MAX_SOLIDS_FRACTION]);
    s.max_gas_speed = f32::from_bits(w[STAT_MAX_GAS_SPEED]);
    s.max_parcel_speed = f32::from_bits(w[STAT_MAX_PARCEL_SPEED]);
    s.max_stress_wave_speed = f32::from_bits(w[STAT_MAX_STRESS_WAVE_SPEED]);
    s.max_solids_viscosity = f32::from_bits(w[STAT_MAX_SOLIDS_VISCOSITY]);
    s.max_packing_rate = f32::from_bits(w[STAT_MAX_PACKING_RATE]);
    s.parcels_removed = w[STAT_PARCELS_REMOVED];
    s.parcels_speed_capped = w[STAT_PARCELS_SPEED_CAPPED];
    s.non_finite = w[STAT_NON_FINITE];
    s
}

/// Smallest buffer we create (a zero-sized storage binding is invalid).
const MIN_BUFFER_BYTES: u64 = 16;

/// Bytes of one `pressure_solve::CgScalars` slot.
pub const CG_SCALARS_BYTES: u64 = 52;
/// Slots of the `cg` buffer and partial sums per CG plane: the most CG invocations any adapter
/// layout uses (`pressure_solve::cg_layout`: at most 64 × 8 on a CPU adapter, 64 × 4 on a GPU).
pub const CG_MAX_PARTS: u64 = 512;
/// Bytes between the per-level slots of `mg_level` (wgpu's default
/// min_uniform_buffer_offset_alignment, the largest any adapter asks for).
pub const MG_LEVEL_STRIDE: u64 = 256;
/// Planes of CG partial sums (`PLANE_*` in shaders/pressure_solve.wgsl).
pub const CG_PLANES: u64 = 5;

/// Byte size of every storage buffer for these parameters, in declaration order.
pub fn buffer_sizes(p: &Params) -> Vec<(&'static str, u64)> {
    let (nx, ny) = (p.nx as u64, p.ny as u64);
    let np = p.n_parcels as u64;
    let cells = nx * ny;
    let xf = (nx + 1) * ny;
    let yf = nx * (ny + 1);
    let (f, v2, u) = (4u64, 8u64, 4u64);
    // Cells of every multigrid level (level 0 first) for the level-concatenated CG buffers.
    let levels = crate::multigrid::levels(p.nx, p.ny);
    let all_levels = crate::multigrid::total_cells(&levels) as u64;
    // The CG reads and writes these four cells at a time (vec4 blocks, pressure_solve.wgsl), so
    // they are padded to a whole number of blocks (the padding stays zero).
    let blocks = cells.div_ceil(4) * 4;
    vec![
        ("parcel_pos", np * v2),
        ("parcel_vel", np * v2),
        ("parcel_drag", np * f),
        ("parcel_alive", np * u),
        ("accumulators", ACC_PLANES as u64 * cells * 4),
        ("solids_fraction", cells * f),
        ("solids_fraction_prev", cells * f),
        ("solids_velocity", cells * v2),
        ("drag_coefficient", cells * f),
        ("drag_velocity", cells * v2),
        ("granular_temperature", cells * f),
        ("isotropic_solid_stress", cells * f),
        ("solids_shear_viscosity", cells * f),
        ("solids_bulk_viscosity", cells * f),
        ("pressure", blocks * f),
        ("pressure_rhs", blocks * f),
        ("pressure_diag", blocks * f),
        ("gas_velocity_x", xf * f),
        ("gas_predicted_x", xf * f),
        ("pressure_coef_x", xf * f),
        ("stress_accel_x", xf * f),
        ("gas_velocity_y", yf * f),
        ("gas_predicted_y", yf * f),
        ("pressure_coef_y", yf * f),
        ("stress_accel_y", yf * f),
        ("step_stats", STAT_SLOTS as u64 * 4),
        // GPU-only scratch: per-cell shear divergence of the stress pass, CG vectors and sums.
        ("shear_divergence", cells * v2),
        ("solids_viscous_stress", cells * 16),
        ("cg_residual", blocks * f),
        ("cg_direction", blocks * f),
        ("cg_operator", blocks * f),
        ("cg_conductance", all_levels * 16),
        ("cg_preconditioned", all_levels * f),
        ("mg_diagonal", all_levels * f),
        ("mg_cell", all_levels * 16),
        ("mg_levels", levels.len() as u64 * 16),
        ("cg_partials", CG_PLANES * CG_MAX_PARTS * f),
        // counting sort: key per parcel, n_cells + 1 bins, sorted copies of the parcel arrays
        ("parcel_key", np * u),
        ("sort_counts", (cells + 1) * u),
        ("parcel_pos_sorted", np * v2),
        ("parcel_vel_sorted", np * v2),
        ("parcel_drag_sorted", np * f),
        ("parcel_alive_sorted", np * u),
        ("cg", CG_MAX_PARTS * CG_SCALARS_BYTES),
    ]
}

/// The GPU-only textures (`gather_advect.wgsl` says why textures): name, width, height, format.
/// Per face what `gather_advect` interpolates (velocity, ∂p/∂n, a_int, 0); per cell εp of the
/// cell and of its east neighbour (itself on the east wall).
/// And level 0 of the CG's conductances (pressure_solve.wgsl `cg_conductance_fine`), cell c at
/// texel (c mod [`CONDUCTANCE_TEXTURE_WIDTH`], c / width).
pub fn texture_sizes(p: &Params) -> [(&'static str, u32, u32, wgpu::TextureFormat); 4] {
    use wgpu::TextureFormat::Rgba32Float;
    let w = CONDUCTANCE_TEXTURE_WIDTH;
    [
        ("gather_face_x", p.nx + 1, p.ny, Rgba32Float),
        ("gather_face_y", p.nx, p.ny + 1, Rgba32Float),
        // rgba, not rg: rg32float has no storage-image format on GL/GLES backends.
        ("gather_solids_pair", p.nx, p.ny, Rgba32Float),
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

/// All GPU buffers of the state.
pub struct GpuBuffers {
    /// Host copy of what `params` holds.
    pub host_params: Params,
    /// The uniform `Params` block (group 0, binding 0 of every pass).
    pub params: wgpu::Buffer,
    // parcels
    pub parcel_pos: wgpu::Buffer,
    pub parcel_vel: wgpu::Buffer,
    pub parcel_drag: wgpu::Buffer,
    pub parcel_alive: wgpu::Buffer,
    // scatter sums
    pub accumulators: wgpu::Buffer,
    // cell centres
    pub solids_fraction: wgpu::Buffer,
    pub solids_fraction_prev: wgpu::Buffer,
    pub solids_velocity: wgpu::Buffer,
    pub drag_coefficient: wgpu::Buffer,
    pub drag_velocity: wgpu::Buffer,
    pub granular_temperature: wgpu::Buffer,
    pub isotropic_solid_stress: wgpu::Buffer,
    pub solids_shear_viscosity: wgpu::Buffer,
    pub solids_bulk_viscosity: wgpu::Buffer,
    pub pressure: wgpu::Buffer,
    pub pressure_rhs: wgpu::Buffer,
    pub pressure_diag: wgpu::Buffer,
    // x-faces
    pub gas_velocity_x: wgpu::Buffer,
    pub gas_predicted_x: wgpu::Buffer,
    pub pressure_coef_x: wgpu::Buffer,
    pub stress_accel_x: wgpu::Buffer,
    // y-faces
    pub gas_velocity_y: wgpu::Buffer,
    pub gas_predicted_y: wgpu::Buffer,
    pub pressure_coef_y: wgpu::Buffer,
    pub stress_accel_y: wgpu::Buffer,
    /// STAT_SLOTS u32 atomics, cleared by [`GpuBuffers::read_step_stats`].
    pub step_stats: wgpu::Buffer,
    // GPU-only scratch
    /// Per cell (∂σxy/∂y, ∂σxy/∂x) (Pa/m), between `stress_shear` and `stress_faces`.
    pub shear_divergence: wgpu::Buffer,
    /// Per cell (σ'xx, σ'yy, σxy, 0) (Pa), from `stress_cells` to `stress_shear`/`stress_faces`.
    pub solids_viscous_stress: wgpu::Buffer,
    /// CG residual r, search direction d and A·d.
    pub cg_residual: wgpu::Buffer,
    pub cg_direction: wgpu::Buffer,
    pub cg_operator: wgpu::Buffer,
    /// Per cell of every multigrid level, conductances to the four neighbours (vec4), set at the
    /// start of each solve.
    pub cg_conductance: wgpu::Buffer,
    /// z = M r (level 0) and the coarse-level solutions of the V-cycle.
    pub cg_preconditioned: wgpu::Buffer,
    /// Diagonal of the operator on every multigrid level.
    pub mg_diagonal: wgpu::Buffer,
    /// Per cell of every level (rhs b, ω b / D, D, 0), what the V-cycle kernels load.
    pub mg_cell: wgpu::Buffer,
    /// Textures (`texture_sizes`): per x-face / y-face (gas velocity, pressure gradient, a_int,
    /// 0) and per cell (εp, εp east), written by `gather_prepare` for `gather_advect`.
    pub gather_face_x: wgpu::Texture,
    pub gather_face_y: wgpu::Texture,
    pub gather_solids_pair: wgpu::Texture,
    /// Level 0 of `cg_conductance` as a texture (`texture_sizes`), written by `cg_start`.
    pub cg_conductance_fine: wgpu::Texture,
    /// The `crate::multigrid::MgLevel` table (written once here).
    pub mg_levels: wgpu::Buffer,
    /// One 256-byte uniform slot per level holding its index (`mg_level` in multigrid.wgsl);
    /// each level's bind group points at its slot.
    pub mg_level: wgpu::Buffer,
    pub levels: Vec<crate::multigrid::MgLevel>,
    /// Per-invocation partial dot products, CG_PLANES planes of CG_MAX_PARTS.
    pub cg_partials: wgpu::Buffer,
    /// The CG scalars (α/β, norms, iteration count, stop flag), one `pressure_solve::CgScalars`
    /// slot per CG invocation.
    pub cg: wgpu::Buffer,
    pub cg_slots: u32,
    /// Whether `accumulators` holds the planes in pairs of one 64-bit atomic per cell
    /// (`scatter_sums_i64.wgsl`, where the adapter has 64-bit atomics) instead of one i32 plane
    /// per sum (`scatter_sums_i32.wgsl`); see `super::scatter::pack_accumulators`.
    pub paired_accumulators: bool,
    /// Counting sort scratch (`sort.wgsl`).
    pub parcel_key: wgpu::Buffer,
    pub sort_counts: wgpu::Buffer,
    pub parcel_pos_sorted: wgpu::Buffer,
    pub parcel_vel_sorted: wgpu::Buffer,
    pub parcel_drag_sorted: wgpu::Buffer,
    pub parcel_alive_sorted: wgpu::Buffer,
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
        let sizes = buffer_sizes(p);
        let mk = |name: &'static str| -> wgpu::Buffer {
            let bytes = sizes
                .iter()
                .find(|(n, _)| *n == name)
                .unwrap_or_else(|| panic!("buffer {name} missing from buffer_sizes"))
                .1;
            ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(name),
                size: bytes.max(MIN_BUFFER_BYTES),
                usage: wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_SRC
                    | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let textures = texture_sizes(p);
        let texture = |name: &'static str| -> wgpu::Texture {
            let (_, width, height, format) = *textures
                .iter()
                .find(|(n, ..)| *n == name)
                .unwrap_or_else(|| panic!("texture {name} missing from texture_sizes"));
            ctx.device.create_texture(&wgpu::TextureDescriptor {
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
                usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::STORAGE_BINDING,
                view_formats: &[],
            })
        };
        let params = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("params"),
            size: std::mem::size_of::<Params>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        ctx.queue.write_buffer(&params, 0, bytemuck::bytes_of(p));
        let levels = crate::multigrid::levels(p.nx, p.ny);
        let mg_level = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("mg_level"),
            size: MG_LEVEL_STRIDE * levels.len() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        for l in 0..levels.len() {
            ctx.queue.write_buffer(
                &mg_level,
                l as u64 * MG_LEVEL_STRIDE,
                bytemuck::bytes_of(&(l as u32)),
            );
        }
        let validation = ctx.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let oom = ctx.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let buffers = GpuBuffers {
            host_params: *p,
            params,
            parcel_pos: mk("parcel_pos"),
            parcel_vel: mk("parcel_vel"),
            parcel_drag: mk("parcel_drag"),
            parcel_alive: mk("parcel_alive"),
            accumulators: mk("accumulators"),
            solids_fraction: mk("solids_fraction"),
            solids_fraction_prev: mk("solids_fraction_prev"),
            solids_velocity: mk("solids_velocity"),
            drag_coefficient: mk("drag_coefficient"),
            drag_velocity: mk("drag_velocity"),
            granular_temperature: mk("granular_temperature"),
            isotropic_solid_stress: mk("isotropic_solid_stress"),
            solids_shear_viscosity: mk("solids_shear_viscosity"),
            solids_bulk_viscosity: mk("solids_bulk_viscosity"),
            pressure: mk("pressure"),
            pressure_rhs: mk("pressure_rhs"),
            pressure_diag: mk("pressure_diag"),
            gas_velocity_x: mk("gas_velocity_x"),
            gas_predicted_x: mk("gas_predicted_x"),
            pressure_coef_x: mk("pressure_coef_x"),
            stress_accel_x: mk("stress_accel_x"),
            gas_velocity_y: mk("gas_velocity_y"),
            gas_predicted_y: mk("gas_predicted_y"),
            pressure_coef_y: mk("pressure_coef_y"),
            stress_accel_y: mk("stress_accel_y"),
            step_stats: mk("step_stats"),
            shear_divergence: mk("shear_divergence"),
            solids_viscous_stress: mk("solids_viscous_stress"),
            cg_residual: mk("cg_residual"),
            cg_direction: mk("cg_direction"),
            cg_operator: mk("cg_operator"),
            cg_conductance: mk("cg_conductance"),
            cg_preconditioned: mk("cg_preconditioned"),
            mg_diagonal: mk("mg_diagonal"),
            mg_cell: mk("mg_cell"),
            mg_levels: mk("mg_levels"),
            gather_face_x: texture("gather_face_x"),
            gather_face_y: texture("gather_face_y"),
            gather_solids_pair: texture("gather_solids_pair"),
            cg_conductance_fine: texture("cg_conductance_fine"),
            mg_level,
            levels: levels.clone(),
            cg_partials: mk("cg_partials"),
            cg: mk("cg"),
            cg_slots: CG_MAX_PARTS as u32,
            paired_accumulators: super::scatter::paired_accumulators(ctx),
            parcel_key: mk("parcel_key"),
            sort_counts: mk("sort_counts"),
            parcel_pos_sorted: mk("parcel_pos_sorted"),
            parcel_vel_sorted: mk("parcel_vel_sorted"),
            parcel_drag_sorted: mk("parcel_drag_sorted"),
            parcel_alive_sorted: mk("parcel_alive_sorted"),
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
        ctx.queue
            .write_buffer(&buffers.mg_levels, 0, bytemuck::cast_slice(&buffers.levels));
        Ok(buffers)
    }

    /// The buffer whose WGSL variable name is `name` (the field of the same name).
    pub fn by_name(&self, name: &str) -> Option<&wgpu::Buffer> {
        Some(match name {
            "params" => &self.params,
            "parcel_pos" => &self.parcel_pos,
            "parcel_vel" => &self.parcel_vel,
            "parcel_drag" => &self.parcel_drag,
            "parcel_alive" => &self.parcel_alive,
            "accumulators" => &self.accumulators,
            "solids_fraction" => &self.solids_fraction,
            "solids_fraction_prev" => &self.solids_fraction_prev,
            "solids_velocity" => &self.solids_velocity,
            "drag_coefficient" => &self.drag_coefficient,
            "drag_velocity" => &self.drag_velocity,
            "granular_temperature" => &self.granular_temperature,
            "isotropic_solid_stress" => &self.isotropic_solid_stress,
            "solids_shear_viscosity" => &self.solids_shear_viscosity,
            "solids_bulk_viscosity" => &self.solids_bulk_viscosity,
            "pressure" => &self.pressure,
            "pressure_rhs" => &self.pressure_rhs,
            "pressure_diag" => &self.pressure_diag,
            "gas_velocity_x" => &self.gas_velocity_x,
            "gas_predicted_x" => &self.gas_predicted_x,
            "pressure_coef_x" => &self.pressure_coef_x,
            "stress_accel_x" => &self.stress_accel_x,
            "gas_velocity_y" => &self.gas_velocity_y,
            "gas_predicted_y" => &self.gas_predicted_y,
            "pressure_coef_y" => &self.pressure_coef_y,
            "stress_accel_y" => &self.stress_accel_y,
            "step_stats" => &self.step_stats,
            "shear_divergence" => &self.shear_divergence,
            "solids_viscous_stress" => &self.solids_viscous_stress,
            "cg_residual" => &self.cg_residual,
            "cg_direction" => &self.cg_direction,
            "cg_operator" => &self.cg_operator,
            "cg_conductance" => &self.cg_conductance,
            "cg_preconditioned" => &self.cg_preconditioned,
            "mg_diagonal" => &self.mg_diagonal,
            "mg_cell" => &self.mg_cell,
            "mg_levels" => &self.mg_levels,
            "cg_partials" => &self.cg_partials,
            "cg" => &self.cg,
            "parcel_key" => &self.parcel_key,
            "sort_counts" => &self.sort_counts,
            "parcel_pos_sorted" => &self.parcel_pos_sorted,
            "parcel_vel_sorted" => &self.parcel_vel_sorted,
            "parcel_drag_sorted" => &self.parcel_drag_sorted,
            "parcel_alive_sorted" => &self.parcel_alive_sorted,
            _ => return None,
        })
    }

    /// The texture whose WGSL variable name is `name`: the sampled view (`gather_face_x`) or the
    /// storage view that writes it (`gather_face_x_out`).
    pub fn texture_by_name(&self, name: &str) -> Option<&wgpu::Texture> {
        Some(match name.strip_suffix("_out").unwrap_or(name) {
            "gather_face_x" => &self.gather_face_x,
            "gather_face_y" => &self.gather_face_y,
            "gather_solids_pair" => &self.gather_solids_pair,
            "cg_conductance_fine" => &self.cg_conductance_fine,
            _ => return None,
        })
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
        ctx.queue
            .write_buffer(&self.params, 0, bytemuck::bytes_of(p));
        Ok(())
    }

    fn check_len(name: &str, got: usize, want: u64) -> Result<(), String> {
        if got as u64 != want {
            return Err(format!(
                "upload: {name} has {got} entries, the GPU buffers were sized for {want}"
            ));
        }
        Ok(())
    }

    /// Write the whole host state into the GPU buffers (queued; visible to the next submit).
    pub fn upload(
        &self,
        ctx: &GpuContext,
        parcels: &Parcels,
        fields: &Fields,
    ) -> Result<(), String> {
        let p = &self.host_params;
        let np = p.n_parcels as u64;
        let cells = p.nx as u64 * p.ny as u64;
        let xf = (p.nx as u64 + 1) * p.ny as u64;
        let yf = p.nx as u64 * (p.ny as u64 + 1);
        Self::check_len("parcels.pos", parcels.pos.len(), np)?;
        Self::check_len("parcels.vel", parcels.vel.len(), np)?;
        Self::check_len("parcels.drag", parcels.drag.len(), np)?;
        Self::check_len("parcels.alive", parcels.alive.len(), np)?;
        Self::check_len(
            "fields.accumulators",
            fields.accumulators.len(),
            ACC_PLANES as u64 * cells,
        )?;
        let cell_fields: [(&str, usize); 12] = [
            ("solids_fraction", fields.solids_fraction.len()),
            ("solids_fraction_prev", fields.solids_fraction_prev.len()),
            ("solids_velocity", fields.solids_velocity.len()),
            ("drag_coefficient", fields.drag_coefficient.len()),
            ("drag_velocity", fields.drag_velocity.len()),
            ("granular_temperature", fields.granular_temperature.len()),
            (
                "isotropic_solid_stress",
                fields.isotropic_solid_stress.len(),
            ),
            (
                "solids_shear_viscosity",
                fields.solids_shear_viscosity.len(),
            ),
            ("solids_bulk_viscosity", fields.solids_bulk_viscosity.len()),
            ("pressure", fields.pressure.len()),
            ("pressure_rhs", fields.pressure_rhs.len()),
            ("pressure_diag", fields.pressure_diag.len()),
        ];
        for (n, l) in cell_fields {
            Self::check_len(&format!("fields.{n}"), l, cells)?;
        }
        for (n, l) in [
            ("gas_velocity_x", fields.gas_velocity_x.len()),
            ("gas_predicted_x", fields.gas_predicted_x.len()),
            ("pressure_coef_x", fields.pressure_coef_x.len()),
            ("stress_accel_x", fields.stress_accel_x.len()),
        ] {
            Self::check_len(&format!("fields.{n}"), l, xf)?;
        }
        for (n, l) in [
            ("gas_velocity_y", fields.gas_velocity_y.len()),
            ("gas_predicted_y", fields.gas_predicted_y.len()),
            ("pressure_coef_y", fields.pressure_coef_y.len()),
            ("stress_accel_y", fields.stress_accel_y.len()),
        ] {
            Self::check_len(&format!("fields.{n}"), l, yf)?;
        }
        let q = &ctx.queue;
        let w = |b: &wgpu::Buffer, bytes: &[u8]| {
            if !bytes.is_empty() {
                q.write_buffer(b, 0, bytes);
            }
        };
        use bytemuck::cast_slice as cs;
        w(&self.parcel_pos, cs(&parcels.pos));
        w(&self.parcel_vel, cs(&parcels.vel));
        w(&self.parcel_drag, cs(&parcels.drag));
        w(&self.parcel_alive, cs(&parcels.alive));
        let accumulators = self.device_accumulators(&fields.accumulators);
        w(&self.accumulators, cs(&accumulators));
        w(&self.solids_fraction, cs(&fields.solids_fraction));
        w(&self.solids_fraction_prev, cs(&fields.solids_fraction_prev));
        w(&self.solids_velocity, cs(&fields.solids_velocity));
        w(&self.drag_coefficient, cs(&fields.drag_coefficient));
        w(&self.drag_velocity, cs(&fields.drag_velocity));
        w(&self.granular_temperature, cs(&fields.granular_temperature));
        w(
            &self.isotropic_solid_stress,
            cs(&fields.isotropic_solid_stress),
        );
        w(
            &self.solids_shear_viscosity,
            cs(&fields.solids_shear_viscosity),
        );
        w(
            &self.solids_bulk_viscosity,
            cs(&fields.solids_bulk_viscosity),
        );
        w(&self.pressure, cs(&fields.pressure));
        w(&self.pressure_rhs, cs(&fields.pressure_rhs));
        w(&self.pressure_diag, cs(&fields.pressure_diag));
        w(&self.gas_velocity_x, cs(&fields.gas_velocity_x));
        w(&self.gas_predicted_x, cs(&fields.gas_predicted_x));
        w(&self.pressure_coef_x, cs(&fields.pressure_coef_x));
        w(&self.stress_accel_x, cs(&fields.stress_accel_x));
        w(&self.gas_velocity_y, cs(&fields.gas_velocity_y));
        w(&self.gas_predicted_y, cs(&fields.gas_predicted_y));
        w(&self.pressure_coef_y, cs(&fields.pressure_coef_y));
        w(&self.stress_accel_y, cs(&fields.stress_accel_y));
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
        let np = p.n_parcels as usize;
        let cells = p.nx as usize * p.ny as usize;
        let xf = (p.nx as usize + 1) * p.ny as usize;
        let yf = p.nx as usize * (p.ny as usize + 1);
        // (buffer, bytes) in a fixed order; decoded in the same order below.
        let list: Vec<(&wgpu::Buffer, u64)> = vec![
            (&self.parcel_pos, np as u64 * 8),
            (&self.parcel_vel, np as u64 * 8),
            (&self.parcel_drag, np as u64 * 4),
            (&self.parcel_alive, np as u64 * 4),
            (&self.accumulators, (ACC_PLANES * cells) as u64 * 4),
            (&self.solids_fraction, cells as u64 * 4),
            (&self.solids_fraction_prev, cells as u64 * 4),
            (&self.solids_velocity, cells as u64 * 8),
            (&self.drag_coefficient, cells as u64 * 4),
            (&self.drag_velocity, cells as u64 * 8),
            (&self.granular_temperature, cells as u64 * 4),
            (&self.isotropic_solid_stress, cells as u64 * 4),
            (&self.solids_shear_viscosity, cells as u64 * 4),
            (&self.solids_bulk_viscosity, cells as u64 * 4),
            (&self.pressure, cells as u64 * 4),
            (&self.pressure_rhs, cells as u64 * 4),
            (&self.pressure_diag, cells as u64 * 4),
            (&self.gas_velocity_x, xf as u64 * 4),
            (&self.gas_predicted_x, xf as u64 * 4),
            (&self.pressure_coef_x, xf as u64 * 4),
            (&self.stress_accel_x, xf as u64 * 4),
            (&self.gas_velocity_y, yf as u64 * 4),
            (&self.gas_predicted_y, yf as u64 * 4),
            (&self.pressure_coef_y, yf as u64 * 4),
            (&self.stress_accel_y, yf as u64 * 4),
        ];
        let data = read_buffers(ctx, &list)?;
        let mut it = data.iter();
        let mut next = || it.next().expect("one result per buffer");
        parcels.pos = pod_vec(next());
        parcels.vel = pod_vec(next());
        parcels.drag = pod_vec(next());
        parcels.alive = pod_vec(next());
        fields.accumulators = self.host_accumulators(pod_vec(next()));
        fields.solids_fraction = pod_vec(next());
        fields.solids_fraction_prev = pod_vec(next());
        fields.solids_velocity = pod_vec(next());
        fields.drag_coefficient = pod_vec(next());
        fields.drag_velocity = pod_vec(next());
        fields.granular_temperature = pod_vec(next());
        fields.isotropic_solid_stress = pod_vec(next());
        fields.solids_shear_viscosity = pod_vec(next());
        fields.solids_bulk_viscosity = pod_vec(next());
        fields.pressure = pod_vec(next());
        fields.pressure_rhs = pod_vec(next());
        fields.pressure_diag = pod_vec(next());
        fields.gas_velocity_x = pod_vec(next());
        fields.gas_predicted_x = pod_vec(next());
        fields.pressure_coef_x = pod_vec(next());
        fields.stress_accel_x = pod_vec(next());
        fields.gas_velocity_y = pod_vec(next());
        fields.gas_predicted_y = pod_vec(next());
        fields.pressure_coef_y = pod_vec(next());
        fields.stress_accel_y = pod_vec(next());
        Ok(())
    }

    /// The fixed-point sums (ACC_PLANES × n_cells, the CPU's plane layout).
    pub fn read_accumulators(&self, ctx: &GpuContext) -> Result<Vec<i32>, String> {
        let words = read_vec(
            ctx,
            &self.accumulators,
            ACC_PLANES * self.n_cells() as usize,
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
        let words: Vec<u32> = read_vec(ctx, &self.step_stats, STAT_SLOTS)?;
        let mut enc = ctx
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("clear step_stats"),
            });
        self.clear_step_stats(&mut enc);
        ctx.queue.submit([enc.finish()]);
        Ok(step_stats_from_words(&words))
    }

    /// Record a reset of the step statistics.
    pub fn clear_step_stats(&self, encoder: &mut wgpu::CommandEncoder) {
        encoder.clear_buffer(&self.step_stats, 0, None);
    }
}

/// Reinterpret bytes as a vector of `T` (copies; no alignment requirement on `bytes`).
pub fn pod_vec<T: Pod>(bytes: &[u8]) -> Vec<T> {
    let n = bytes.len() / std::mem::size_of::<T>();
    let mut v = vec![T::zeroed(); n];
    bytemuck::cast_slice_mut::<T, u8>(&mut v)
        .copy_from_slice(&bytes[..n * std::mem::size_of::<T>()]);
    v
}

/// Read the first `count` elements of `buffer`.
pub fn read_vec<T: Pod>(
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
    fn one_stat_slot_per_step_stats_field() {
        // Every StepStats field is 4 bytes (f32 or u32): the struct's size counts its fields.
        assert_eq!(
            std::mem::size_of::<StepStats>(),
            STAT_SLOTS * 4,
            "StepStats gained or lost a field: add its STAT_* slot here, in common.wgsl and in step_stats_from_words"
        );
    }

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
