//! The simulation state as structure-of-arrays `f32` buffers, shared by both backends
//! (SPEC §3.4). Names and units are the contract between the CPU passes and the WGSL kernels.
//!
//! [`Parcels`] and [`Fields`] are declared once with `soa!`, which also lists every member's
//! name, [`Location`] and element size in `MEMBERS`: the GPU backend sizes, uploads and
//! downloads its buffers from that list, and a member's name is its GPU buffer's (and WGSL
//! variable's) name.

use crate::grid::Grid;
use bytemuck::{Pod, Zeroable};

/// Where the entries of a state member live (SPEC §3.1): one per parcel, cell centre, x-face
/// or y-face.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Location {
    Parcel,
    Cell,
    XFace,
    YFace,
}

impl Location {
    /// Entries at this location on grid `g` with `parcels` parcels.
    pub fn count(self, g: &Grid, parcels: usize) -> usize {
        match self {
            Location::Parcel => parcels,
            Location::Cell => g.n_cells(),
            Location::XFace => g.n_xfaces(),
            Location::YFace => g.n_yfaces(),
        }
    }
}

/// One member of a structure of arrays.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Member {
    /// Name of the GPU buffer (and WGSL variable) that mirrors it.
    pub name: &'static str,
    pub location: Location,
    /// Planes of `location`-many entries (the accumulators hold several sums per cell).
    pub planes: usize,
    /// Bytes per entry.
    pub element_bytes: usize,
}

impl Member {
    /// Entries on grid `g` with `parcels` parcels.
    pub fn len(&self, g: &Grid, parcels: usize) -> usize {
        self.planes * self.location.count(g, parcels)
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

/// Declares a structure of arrays (every member a `Vec` of a `Pod` type at a [`Location`],
/// optionally `* planes`) with its `MEMBERS` table, a zeroed constructor and byte views in
/// table order. GPU buffer names are `prefix` + member name.
macro_rules! soa {
    (
        $(#[$meta:meta])*
        pub struct $name:ident prefix $prefix:literal {
            $( $(#[$fmeta:meta])* pub $field:ident : Vec<$ty:ty> @ $loc:ident $(* $planes:expr)? ),* $(,)?
        }
    ) => {
        $(#[$meta])*
        pub struct $name {
            $( $(#[$fmeta])* pub $field: Vec<$ty>, )*
        }
        impl $name {
            /// Every member, in declaration order.
            pub const MEMBERS: &'static [Member] = &[$(
                Member {
                    name: concat!($prefix, stringify!($field)),
                    location: Location::$loc,
                    planes: soa!(@planes $($planes)?),
                    element_bytes: std::mem::size_of::<$ty>(),
                },
            )*];
            /// Every member zero-filled at its length on grid `g` with `parcels` parcels.
            pub fn zeroed(g: &Grid, parcels: usize) -> Self {
                $name { $(
                    $field: vec![<$ty as Zeroable>::zeroed();
                        soa!(@planes $($planes)?) * Location::$loc.count(g, parcels)],
                )* }
            }
            /// Each member's bytes, in `MEMBERS` order.
            pub fn member_bytes(&self) -> Vec<&[u8]> {
                vec![$( bytemuck::cast_slice(&self.$field), )*]
            }
            /// Entries of each member, in `MEMBERS` order.
            pub fn member_lens(&self) -> Vec<usize> {
                vec![$( self.$field.len(), )*]
            }
            /// Rebuild from one byte vector per member, in `MEMBERS` order.
            pub fn from_member_bytes(parts: &[Vec<u8>]) -> Self {
                let mut it = parts.iter();
                $name { $(
                    $field: pod_vec(it.next().expect(concat!("bytes of ", stringify!($field)))),
                )* }
            }
        }
    };
    (@planes) => { 1 };
    (@planes $planes:expr) => { $planes };
}

soa! {
    /// Parcels. Index p is the same parcel in every buffer.
    #[derive(Clone, Debug, Default, PartialEq)]
    pub struct Parcels prefix "parcel_" {
        /// Position (m).
        pub pos: Vec<[f32; 2]> @ Parcel,
        /// Velocity (m/s).
        pub vel: Vec<[f32; 2]> @ Parcel,
        /// β/εp at the parcel from the last gather (kg/m³/s); the next scatter sums it for the gas.
        pub drag: Vec<f32> @ Parcel,
        /// 1 while the parcel is in the domain, 0 once it left through the outlet.
        pub alive: Vec<u32> @ Parcel,
    }
}

impl Parcels {
    pub fn len(&self) -> usize {
        self.pos.len()
    }
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }
    pub fn alive_count(&self) -> usize {
        self.alive.iter().filter(|&&a| a != 0).count()
    }
}

/// Planes of the fixed-point scatter accumulator buffer (one i32 plane of n_cells each).
pub const ACC_SOLIDS: usize = 0;
pub const ACC_MOMENTUM_X: usize = 1;
pub const ACC_MOMENTUM_Y: usize = 2;
pub const ACC_DRAG: usize = 3;
pub const ACC_DRAG_MOMENTUM_X: usize = 4;
pub const ACC_DRAG_MOMENTUM_Y: usize = 5;
pub const ACC_PLANES: usize = 6;

soa! {
    /// Grid fields. Cell fields have n_cells entries, x-face fields n_xfaces, y-face fields
    /// n_yfaces (x-face (i, j) is the west face of cell (i, j), y-face (i, j) its south face).
    #[derive(Clone, Debug, Default, PartialEq)]
    pub struct Fields prefix "" {
        /// Fixed-point scatter sums, ACC_PLANES planes of n_cells.
        pub accumulators: Vec<i32> @ Cell * ACC_PLANES,
        /// εp this step.
        pub solids_fraction: Vec<f32> @ Cell,
        /// εp of the previous step (for ∂εg/∂t).
        pub solids_fraction_prev: Vec<f32> @ Cell,
        /// Cell-averaged solids velocity v̄p (m/s).
        pub solids_velocity: Vec<[f32; 2]> @ Cell,
        /// Interphase momentum-exchange coefficient β (kg/m³/s).
        pub drag_coefficient: Vec<f32> @ Cell,
        /// Drag-weighted parcel velocity Σβv/Σβ (m/s): what the gas is dragged towards.
        pub drag_velocity: Vec<[f32; 2]> @ Cell,
        /// Granular temperature Θ (m²/s²); zero for `mppic`.
        pub granular_temperature: Vec<f32> @ Cell,
        /// Isotropic solid stress the face stage differentiates (Pa): KTGF p_p, plus the packing
        /// limiter, or the MP-PIC τ, where packing is explicit; with implicit packing the
        /// packing stress is left out (it is a function of εp alone, `closures::implicit_packing_stress`).
        pub isotropic_solid_stress: Vec<f32> @ Cell,
        /// ∂τ/∂εp of the packing stress over ρp (m²/s²), written by `packing_correction`: the
        /// correction's diffusivity is Δt times it.
        pub packing_stiffness: Vec<f32> @ Cell,
        /// εp μp (Pa s), zero unless `ktgf-stress`.
        pub solids_shear_viscosity: Vec<f32> @ Cell,
        /// εp λp (Pa s), zero unless `ktgf-stress`.
        pub solids_bulk_viscosity: Vec<f32> @ Cell,
        /// Gas pressure p (Pa), outlet at 0.
        pub pressure: Vec<f32> @ Cell,
        /// The pressure one step before (Pa): the solve starts from p extrapolated in time
        /// (`pressure_assemble`).
        pub pressure_previous: Vec<f32> @ Cell,
        /// Right-hand side of the pressure equation.
        pub pressure_rhs: Vec<f32> @ Cell,
        /// Diagonal of the pressure matrix.
        pub pressure_diag: Vec<f32> @ Cell,
        /// The packing solve's solution εp* (the solids fraction after the correction).
        pub packing_fraction: Vec<f32> @ Cell,
        /// Its right-hand side (εp) and diagonal.
        pub packing_rhs: Vec<f32> @ Cell,
        pub packing_diag: Vec<f32> @ Cell,
        /// The velocity projection's (`numerics.packing_projection`): the solids fraction εp*
        /// the move would leave without it, its potential φ (m²/s), right-hand side
        /// max(0, εp* − εmax)/Δt (1/s) and diagonal (1/m²).
        pub projection_predicted_fraction: Vec<f32> @ Cell,
        pub projection_potential: Vec<f32> @ Cell,
        pub projection_rhs: Vec<f32> @ Cell,
        pub projection_diag: Vec<f32> @ Cell,
        /// The parcel operator's (`numerics.packing_projection_operator = "parcels"`): K's nine
        /// entries per cell (1/m² · εp; offset (di, dj) at (di + 1) + 3 (dj + 1)), and the first
        /// pass's λ (m²/s), where the next step's first solve starts.
        pub projection_stencil: Vec<[f32; 9]> @ Cell,
        pub projection_first_potential: Vec<f32> @ Cell,
        /// Gas x-velocity (m/s).
        pub gas_velocity_x: Vec<f32> @ XFace,
        /// Predicted gas x-velocity u* (m/s).
        pub gas_predicted_x: Vec<f32> @ XFace,
        /// Pressure-equation coefficient εg² Δt_eff at x-faces (s m³/kg).
        pub pressure_coef_x: Vec<f32> @ XFace,
        /// Solid-stress acceleration a_int,x at x-faces (m/s²).
        pub stress_accel_x: Vec<f32> @ XFace,
        /// Packing correction velocity u_c,x at x-faces (m/s).
        pub packing_velocity_x: Vec<f32> @ XFace,
        /// Packing-equation coefficient Δt D = Δt² ∂τ/∂εp / ρp at x-faces (m²).
        pub packing_coef_x: Vec<f32> @ XFace,
        /// The projection's velocity w = −∇φ at x-faces (m/s) and its face coefficient εp_f.
        pub projection_velocity_x: Vec<f32> @ XFace,
        pub projection_coef_x: Vec<f32> @ XFace,
        /// Gas y-velocity (m/s).
        pub gas_velocity_y: Vec<f32> @ YFace,
        /// Predicted gas y-velocity v* (m/s).
        pub gas_predicted_y: Vec<f32> @ YFace,
        /// Pressure-equation coefficient εg² Δt_eff at y-faces (s m³/kg).
        pub pressure_coef_y: Vec<f32> @ YFace,
        /// Solid-stress acceleration a_int,y at y-faces (m/s²).
        pub stress_accel_y: Vec<f32> @ YFace,
        /// Packing correction velocity u_c,y at y-faces (m/s).
        pub packing_velocity_y: Vec<f32> @ YFace,
        /// Packing-equation coefficient at y-faces (m²).
        pub packing_coef_y: Vec<f32> @ YFace,
        /// The projection's w at y-faces (m/s) and its face coefficient.
        pub projection_velocity_y: Vec<f32> @ YFace,
        pub projection_coef_y: Vec<f32> @ YFace,
        // Running sums of the statistics samples (`[statistics]`; divide by the sample count).
        /// Σ εp over the samples.
        pub solids_fraction_sum: Vec<f32> @ Cell,
        /// Σ (1 − C): samples in which the cell was inside a bubble (C the bubble indicator).
        pub bubble_count: Vec<f32> @ Cell,
        /// Σ C: samples in which the cell was in the emulsion.
        pub emulsion_count: Vec<f32> @ Cell,
        /// Σ C v̄p,y (m/s): the emulsion-phase vertical solids velocity's numerator (eq. 13).
        pub emulsion_solids_velocity_y_sum: Vec<f32> @ Cell,
        /// Σ p (Pa).
        pub pressure_sum: Vec<f32> @ Cell,
    }
}

impl Fields {
    pub fn new(g: &Grid) -> Fields {
        Fields::zeroed(g, 0)
    }
}

crate::shared_struct! {
/// Per-step reductions every backend reports after a step (what the host needs for Δt and
/// bound checks). The GPU folds them into a `step_stats` buffer of u32 atomics, one word per
/// field in this order (the WGSL `STAT_*` slots are generated from it; maxima are f32 bit
/// patterns, which order like the values for x ≥ 0), and reads the words back as this struct.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable, serde::Serialize, serde::Deserialize,
)]
pub struct StepStats {
    /// Largest cell εp after the scatter.
    pub max_solids_fraction: f32,
    /// Largest |ug| over faces after the correction (m/s).
    pub max_gas_speed: f32,
    /// Largest parcel speed after advection (m/s).
    pub max_parcel_speed: f32,
    /// Largest solid-stress wave speed √(∂P/∂εp / ρp) (m/s).
    pub max_stress_wave_speed: f32,
    /// Largest solids kinematic viscosity μp/ρp (m²/s).
    pub max_solids_viscosity: f32,
    /// Largest rate at which a cell approaches the packing limit, relative to its distance from
    /// it: max(0, Δεp/Δt) / (εmax − εp) over the last step (1/s). Bounds Δt so no cell can jump
    /// past εmax in one step.
    pub max_packing_rate: f32,
    /// Parcels removed through the outlet in this step.
    pub parcels_removed: u32,
    /// Parcels whose speed was capped at `max_parcel_speed` in this step.
    pub parcels_speed_capped: u32,
    /// 1 if a non-finite value was met.
    pub non_finite: u32,
    /// Largest cell gas fraction 1 − εp after the scatter (so the smallest εp is 1 − this).
    pub max_gas_fraction: f32,
}
}

crate::shared_struct! {
/// The scalar part of the statistics (`[statistics]`), updated by each sample on the backend
/// (the per-cell sums are `Fields` members).
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable, serde::Serialize, serde::Deserialize,
)]
pub struct Statistics {
    /// Samples taken.
    pub samples: u32,
    /// Running mean (Pa) and sum of squared deviations (Pa², Welford) of the pressure drop
    /// across the bed (distributor minus outlet, as `probes.csv`).
    pub pressure_drop_mean: f32,
    pub pressure_drop_m2: f32,
    /// Σ of the bubble thresholds used.
    pub threshold_sum: f32,
    /// The bubble threshold of the next (or latest) sample, in solids fraction: the host writes
    /// it, the sample reads it.
    pub threshold: f32,
}
}

impl Statistics {
    /// Standard deviation of the sampled pressure drop (Pa); 0 below two samples.
    pub fn pressure_drop_std(&self) -> f64 {
        if self.samples < 2 {
            0.0
        } else {
            (self.pressure_drop_m2 as f64 / (self.samples - 1) as f64).sqrt()
        }
    }
}

/// The bound that set a step's Δt (`Solver::step_dt`), so a user sees why a run is slow.
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize,
)]
#[serde(rename_all = "kebab-case")]
pub enum DtLimit {
    /// `numerics.dt_max` (also the first output, before any step).
    #[default]
    DtMax,
    /// The packing-approach limit: no cell may close more than `cfl_stress` of its distance to
    /// εmax in one step.
    PackingApproach,
    /// The gas Courant number `cfl_gas`.
    GasCourant,
    /// The parcel Courant number `cfl_parcel`.
    ParcelCourant,
    /// The solid-stress wave Courant number `cfl_stress`.
    StressWave,
    /// The explicit solids-viscosity limit 0.2 h² / max(μp/ρp).
    SolidsViscosity,
    /// At most 20 % growth over the last step.
    Growth,
}

impl DtLimit {
    /// Every limit, in `step_dt`'s order.
    pub const ALL: [DtLimit; 7] = [
        DtLimit::DtMax,
        DtLimit::PackingApproach,
        DtLimit::GasCourant,
        DtLimit::ParcelCourant,
        DtLimit::StressWave,
        DtLimit::SolidsViscosity,
        DtLimit::Growth,
    ];
    pub fn as_str(self) -> &'static str {
        match self {
            DtLimit::DtMax => "dt-max",
            DtLimit::PackingApproach => "packing-approach",
            DtLimit::GasCourant => "gas-courant",
            DtLimit::ParcelCourant => "parcel-courant",
            DtLimit::StressWave => "stress-wave",
            DtLimit::SolidsViscosity => "solids-viscosity",
            DtLimit::Growth => "growth",
        }
    }
}

/// Convergence of one pressure solve.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CgReport {
    pub iterations: u32,
    /// ‖r‖/‖b‖ at exit.
    pub relative_residual: f32,
    pub converged: bool,
}
