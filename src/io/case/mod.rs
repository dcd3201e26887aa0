//! Case files: the TOML schema, defaults that match the paper, and the small quantities every
//! user of a case needs (bed mass, parcel weight, jet position).
//!
//! Every table denies unknown keys, so a misspelt key is an error, never a silently ignored input.
//! The rest of loading a case lives next door, one job per file: `validate` (ranges),
//! `overrides` (reading the file and `--set`), `derived` (the `fluidbed check` report) and
//! `to_params` (the solver's uniform block), so the schema can be read on its own.

mod derived;
mod overrides;
pub mod schema;
pub mod shipped;
mod to_params;
mod validate;

pub use derived::{schiller_naumann_terminal_velocity, wen_yu_minimum_fluidization_velocity};
pub use overrides::{load_case, load_case_shown, load_case_text, nearest_key, valid_keys};
pub use shipped::CaseSet;
pub use to_params::max_drag_over_eps;
// The `[numerics]` choices the backends run with: defined where they do not depend on the case
// format, read from it under the same names.
pub use crate::numerics::{Packing, Preconditioner, ProjectionOperator};

use crate::params::GRAVITY_F64;
use serde::{Deserialize, Serialize};
use std::fmt;

/// A whole case. All quantities SI.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Case {
    /// Short name; the default output folder is `out/<name>/`.
    pub name: String,
    #[serde(default)]
    pub description: String,
    pub domain: Domain,
    #[serde(default)]
    pub gas: Gas,
    pub particles: Particles,
    pub bed: Bed,
    #[serde(default)]
    pub model: Model,
    #[serde(default)]
    pub numerics: Numerics,
    #[serde(default)]
    pub output: Output,
    #[serde(default)]
    pub statistics: Statistics,
    /// Points and straight lines where time series and time-averaged profiles are written
    /// (`[[probe]]` tables).
    #[serde(default, rename = "probe")]
    pub probes: Vec<Probe>,
}

/// Column geometry and grid.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    /// Column width (m), x.
    pub width: f64,
    /// Column height (m), y; the top is a pressure outlet.
    pub height: f64,
    /// Depth of the pseudo-2D bed (m).
    pub depth: f64,
    /// Cells across.
    pub nx: usize,
    /// Cells up.
    pub ny: usize,
}

/// Gas properties and inflow.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Gas {
    /// kg/m³
    pub density: f64,
    /// Pa s
    pub viscosity: f64,
    /// Uniform superficial inflow through the bottom (m/s). 0 makes the bottom a closed wall.
    pub inlet_velocity: f64,
    /// Superficial velocity of the optional central jet (m/s); 0 disables it.
    pub jet_velocity: f64,
    /// Jet width (m).
    pub jet_width: f64,
    /// Jet centre (m from the left wall); default: the middle of the column.
    pub jet_center: Option<f64>,
    /// The background inflow ramps linearly from zero to its value over this time (s), and
    /// the jet with it unless `jet_start_time` / `jet_ramp_time` say otherwise. A packed bed
    /// hit by its full fluidizing flow at once carries about twice its weight in drag for a
    /// moment, which the packing limiter can only hold at a vanishing time step; a short ramp,
    /// as when a valve opens, avoids that start-up shock. 0 switches it off.
    pub inflow_ramp_time: f64,
    /// Time the jet opens (s): until then its faces carry the background inflow, so the bed
    /// can be fluidized first, as in Kuipers' experiment. 0: it opens with the background.
    pub jet_start_time: f64,
    /// Time over which the opened jet ramps linearly to its velocity (s); 0 switches it on at
    /// once. Unset: `inflow_ramp_time`, the joint ramp of a jet that opens at t = 0.
    pub jet_ramp_time: Option<f64>,
}

impl Gas {
    /// The jet's ramp time (s): `jet_ramp_time`, or unset `inflow_ramp_time`.
    pub fn jet_ramp_time(&self) -> f64 {
        self.jet_ramp_time.unwrap_or(self.inflow_ramp_time)
    }
}

impl Default for Gas {
    fn default() -> Self {
        // The paper's air (Table 1).
        Gas {
            density: 1.225,
            viscosity: 1.7894e-5,
            inlet_velocity: 0.0,
            jet_velocity: 0.0,
            jet_width: 0.0,
            jet_center: None,
            inflow_ramp_time: 0.2,
            jet_start_time: 0.0,
            jet_ramp_time: None,
        }
    }
}

/// Particle properties and wall behaviour.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Particles {
    /// m
    pub diameter: f64,
    /// kg/m³
    pub density: f64,
    /// Particle–particle restitution coefficient e (paper: 0.9–0.99).
    #[serde(default = "d_restitution")]
    pub restitution: f64,
    /// Normal restitution of parcels bouncing off walls.
    #[serde(default = "d_wall_restitution")]
    pub wall_restitution: f64,
    /// Fraction of the tangential velocity kept in a wall bounce (1 = frictionless).
    #[serde(default = "d_wall_tangential")]
    pub wall_tangential: f64,
    /// Johnson–Jackson specularity coefficient φ (paper: 0.5).
    #[serde(default = "d_specularity")]
    pub specularity: f64,
    /// Packing limit εmax (paper: 0.6).
    #[serde(default = "d_packing_limit")]
    pub packing_limit: f64,
}
fn d_restitution() -> f64 {
    0.9
}
fn d_wall_restitution() -> f64 {
    0.9
}
fn d_wall_tangential() -> f64 {
    1.0
}
fn d_specularity() -> f64 {
    0.5
}
fn d_packing_limit() -> f64 {
    0.6
}

/// The initial particle load: a region filled uniformly with parcels.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bed {
    /// Height of the filled region (m), from `bottom`.
    pub height: f64,
    /// Lower edge of the filled region (m); 0 fills from the distributor.
    #[serde(default)]
    pub bottom: f64,
    /// Solids volume fraction of the filled region.
    pub solids_fraction: f64,
    /// Number of parcels; real particles per parcel follow from the bed mass.
    pub parcels: usize,
    /// Seed of the placement jitter (placement is deterministic for a given seed).
    #[serde(default = "d_seed")]
    pub seed: u64,
}
fn d_seed() -> u64 {
    1
}

/// Scheme of the gas momentum convection (the `[numerics] convection` key).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Convection {
    /// First-order upwind: numerical viscosity ~|u| h / 2 (0.025 m²/s at 10 m/s on 5 mm cells).
    Upwind,
    /// Second-order TVD (MUSCL with the van Leer limiter), upwind-biased; first order only at
    /// extrema and next to the boundaries where the second upwind neighbour is missing.
    VanLeer,
}

/// Solid stress model (the `[model] stress` key).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StressModel {
    /// Snider / Harris–Crighton isotropic stress (MP-PIC codes).
    Mppic,
    /// KTGF solid pressure only (Popoff & Braun 2007).
    KtgfPressure,
    /// Full KTGF stress: pressure, shear and bulk viscosity (the paper's model).
    KtgfStress,
}

impl StressModel {
    pub fn as_str(&self) -> &'static str {
        match self {
            StressModel::Mppic => "mppic",
            StressModel::KtgfPressure => "ktgf-pressure",
            StressModel::KtgfStress => "ktgf-stress",
        }
    }
    pub fn uses_kinetic_theory(&self) -> bool {
        !matches!(self, StressModel::Mppic)
    }
}

/// Model choices and their parameters.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Model {
    pub stress: StressModel,
    /// MP-PIC stress constant Ps (Pa).
    pub mppic_pressure: f64,
    /// MP-PIC exponent (the paper's β in eq. 1; not the drag coefficient).
    pub mppic_exponent: f64,
    /// MP-PIC denominator floor ε_s.
    pub mppic_epsilon: f64,
    /// Packing limiter switches on above this fraction of εmax (all models).
    pub limiter_threshold: f64,
    /// Floor of the algebraic granular temperature (m²/s²).
    pub theta_min: f64,
    /// Cap of the algebraic granular temperature (m²/s²).
    pub theta_max: f64,
    /// Cap of the radial distribution function g0.
    pub g0_max: f64,
    /// Bound the mean free path dp/(6√2 εp) of the kinetic viscosity by the cell size: where
    /// particles travel farther than a cell between collisions (εp below dp/(6√2 h), the
    /// freeboard and bubble cores) the grid does not resolve a continuum viscosity, and the
    /// unbounded 1/εp growth would set Δt from a few nearly empty cells. false: the paper's
    /// closure as written.
    pub free_path_limit: bool,
    /// A Johnson–Jackson frictional pressure p_f = Fr (εp − εmin)^n / (εmax − εp)^p added to the
    /// solid pressure, the same in both KTGF models (`mppic` refuses it). Off: the paper has none.
    pub friction: bool,
    /// Fr of the frictional pressure (Pa).
    pub friction_coefficient: f64,
    /// n, the exponent of εp − εmin.
    pub friction_exponent: f64,
    /// p, the exponent of εmax − εp.
    pub friction_gap_exponent: f64,
    /// εmin, the solids fraction where friction starts.
    pub friction_onset: f64,
}

impl Default for Model {
    fn default() -> Self {
        Model {
            stress: StressModel::KtgfStress,
            mppic_pressure: 10.0,
            mppic_exponent: 3.0,
            mppic_epsilon: 1e-7,
            limiter_threshold: 0.95,
            theta_min: 1e-8,
            theta_max: 1.0,
            g0_max: 1000.0,
            free_path_limit: true,
            // Johnson, Jackson & Pita (1990) as MFiX ships it.
            friction: false,
            friction_coefficient: 0.05,
            friction_exponent: 2.0,
            friction_gap_exponent: 5.0,
            friction_onset: 0.5,
        }
    }
}

/// Time stepping and linear solver.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Numerics {
    /// Largest time step (s).
    pub dt_max: f64,
    /// Gas Courant number bound.
    pub cfl_gas: f64,
    /// Parcel Courant number bound (fraction of a cell per step).
    pub cfl_parcel: f64,
    /// Courant number bound on the solid-stress wave speed.
    pub cfl_stress: f64,
    /// Bound on the explicit solids viscosity's diffusion number, Δt ν_max / h².
    pub viscous_number: f64,
    /// Relative residual tolerance of the pressure solve.
    pub cg_tolerance: f64,
    /// Iteration cap of the pressure solve.
    pub cg_max_iterations: usize,
    /// The residual is checked (read back, on the GPU) every this many iterations.
    pub cg_check_interval: usize,
    /// Preconditioner of the pressure CG: "multigrid" (one V-cycle, about ten times fewer
    /// iterations) or "jacobi" (diagonal, SPEC §3.3's Jacobi-PCG).
    pub cg_preconditioner: Preconditioner,
    /// Parcels are reordered by cell every this many steps (0: never). Results do not depend on
    /// the order; the GPU scatter is faster when neighbouring parcels share cells.
    pub sort_interval: usize,
    /// Parcel speeds are capped here (m/s): keeps fixed-point momentum sums in range.
    pub max_parcel_speed: f64,
    /// Below this solids fraction a cell exerts no solid stress on parcels.
    pub stress_min_solids_fraction: f64,
    /// Bound on the interaction acceleration |a_int| (m/s²). Holding a packed bed against
    /// gravity and drag needs a few g; larger values only arise for a moment when a cell
    /// overshoots the packing limit, where the MP-PIC denominator makes the stress explode.
    /// The bound turns that spike into a steady push that relieves the overshoot over a few
    /// steps instead of launching parcels.
    /// Only with `packing = "explicit"`: with the implicit correction the packing stress is
    /// bounded by its solve, and a_int only by the parcel Courant number.
    pub max_stress_acceleration: f64,
    /// "explicit" (default) or "implicit": see [`Packing`]. The shipped bubbling and jet beds
    /// choose implicit; it is not the default because with the SPEC's default packing constants
    /// (ε_s = 1e-7: a stiffness without bound at εmax) and a few tens of parcels per cell the
    /// correction of one parcel's share of εp kicks parcels hard enough to diverge (a 10 × 20
    /// bed of 2000 parcels, 0.18 s); with ε_s = 0.01 it holds every case of the stress suite
    /// better than the explicit scheme (docs/decisions/0003).
    pub packing: Packing,
    /// Relative residual tolerance of the packing solve (the same CG as the pressure's).
    pub packing_tolerance: f64,
    /// Implicit packing: at most this many further corrections in a step whose correction left
    /// a cell more than `solver::PACKING_OVERSHOOT` past εmax (0: one correction a step). 32:
    /// repeats that keep no velocity relieve less per step (8 left blown-out beds' steps at
    /// 0.615–0.620), and at `dt_max` 5e-4 s the full bubbling bed's surface needed more than 16
    /// in one step of its first second (docs/decisions/0010).
    pub packing_repeats: usize,
    /// Share (0 to 1) of a repeated correction's u_c added to the parcels' velocity; the repeat
    /// moves them by all of it. 0 (default) makes the repeats a correction of positions only:
    /// the step's first correction already gave the parcels its velocity, and each repeat's
    /// added in full kicks parcels up to the Courant speed (docs/decisions/0010); 1 treats a
    /// repeat as the first correction.
    pub packing_repeat_velocity: f64,
    /// Implicit packing: before the parcels move, project their new velocities so that the
    /// move packs no cell past εmax (`cpu::packing_projection`); the implicit correction then
    /// keeps none of its u_c as velocity (it fixes positions only). The guard at εmax of SPEC
    /// §2.4 for the KTGF models with `model.limiter_threshold = 1`; ignored by `mppic`, whose own
    /// stress is its guard.
    pub packing_projection: bool,
    /// Most passes of the projection in a step. The first removes every excess; a later one
    /// runs only while a cell is still more than 0.005 past εmax (one linearised solve removes
    /// about half of a compression a cell or two wide, less at large Courant numbers), adding
    /// the last one's push and predicting εp* again.
    pub packing_projection_passes: usize,
    /// The projection's operator: "faces" (default) or "parcels" (see [`ProjectionOperator`]).
    pub packing_projection_operator: ProjectionOperator,
    /// Gas momentum convection scheme: "upwind" (default) or "van-leer" (second-order TVD).
    pub convection: Convection,
}

impl Default for Numerics {
    fn default() -> Self {
        Numerics {
            dt_max: 2e-4,
            cfl_gas: 0.5,
            cfl_parcel: 0.3,
            cfl_stress: 0.5,
            viscous_number: 0.2,
            cg_tolerance: 1e-6,
            cg_max_iterations: 1000,
            cg_check_interval: 4,
            cg_preconditioner: Preconditioner::Multigrid,
            sort_interval: 25,
            max_parcel_speed: 50.0,
            stress_min_solids_fraction: 1e-3,
            max_stress_acceleration: 500.0,
            packing: Packing::Explicit,
            packing_tolerance: 1e-5,
            packing_repeats: 32,
            packing_repeat_velocity: 0.0,
            packing_projection: false,
            packing_projection_passes: 4,
            packing_projection_operator: ProjectionOperator::Faces,
            convection: Convection::Upwind,
        }
    }
}

/// What to write and how long to run.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Output {
    /// Simulated end time (s).
    pub end_time: f64,
    /// Time between probe rows and snapshots (s).
    pub interval: f64,
    /// Write PNG snapshots of the solids fraction.
    pub snapshots: bool,
    /// With each snapshot also write its solids fraction as CSV (cell centre x, y, value), for
    /// post-processing (`fluidbed report` draws its panels from these).
    pub snapshot_csv: bool,
    /// Simulated time between checkpoints (`checkpoint.bin` in the output folder, replaced each
    /// time; one is also written at the end), from which `fluidbed run --restart` continues a
    /// stopped or killed run. 0 writes none.
    pub checkpoint_interval: f64,
    /// Write the cell fields of each output as a ParaView time series (`vtk/fields_NNNNNN.vti`,
    /// listed with their times in `fields.pvd`).
    pub vtk_fields: bool,
    /// Also write the alive parcels (position, velocity, diameter) of each output as
    /// `vtk/parcels_NNNNNN.vtp`, listed in `parcels.pvd`: about 36 bytes a parcel a file.
    pub vtk_parcels: bool,
    /// Simulated time between ParaView files (s): the first output at or after each multiple
    /// gets them. 0 writes them at every output.
    pub vtk_interval: f64,
}

impl Default for Output {
    fn default() -> Self {
        Output {
            end_time: 1.0,
            interval: 0.05,
            snapshots: true,
            snapshot_csv: false,
            checkpoint_interval: 1.0,
            vtk_fields: true,
            vtk_parcels: false,
            vtk_interval: 0.0,
        }
    }
}

/// Time averaging during a run (SPEC §6, paper eq. 13–15): every `interval` from `start`, each
/// cell's solids fraction, bubble indicator, emulsion-phase vertical solids velocity and gas
/// pressure are added to running sums (on the device for the GPU backend).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Statistics {
    /// First sample (s); before it the bed is still starting up.
    pub start: f64,
    /// Time between samples (s); the paper samples 10 frames per second.
    pub interval: f64,
    /// Solids fraction below which a cell is inside a bubble (the indicator C = 0). Unset: the
    /// mean of the sample's largest and smallest cell solids fraction, the paper's choice.
    pub bubble_threshold: Option<f64>,
    /// Fewest cells of a bubble: a smaller void is not one (in the detection and the bubble
    /// probability alike). 4, a 2 × 2 block: on a coarse grid a single cell a few parcels short
    /// of the threshold is parcel noise (at ~35 parcels a cell εp scatters by ~1/√35 ≈ 17 %).
    pub min_bubble_cells: usize,
    /// Smallest equivalent diameter of a bubble (m). 0.02: about four cells on the shipped
    /// grids (5 mm), the smallest void they resolve as more than a few cells, and 30–40
    /// particle diameters, below the bubbles the paper's beds show (several cm).
    pub min_bubble_diameter: f64,
}

impl Default for Statistics {
    fn default() -> Self {
        Statistics {
            start: 1.0,
            interval: 0.1,
            bubble_threshold: None,
            min_bubble_cells: 4,
            min_bubble_diameter: 0.02,
        }
    }
}

impl Statistics {
    /// How a sample's bubbles are detected, at the sample's threshold: the freeboard and the
    /// voids below the minimum size left out.
    pub fn bubble_options(&self, threshold: f64) -> crate::analysis::BubbleOptions {
        crate::analysis::BubbleOptions {
            threshold: Some(threshold),
            include_top: false,
            min_cells: self.min_bubble_cells,
            min_diameter: self.min_bubble_diameter,
        }
    }
}

/// A probe: a point (`at`) or a straight line (`from`, `to`, sampled at `points` equally spaced
/// points), in m from the bottom-left corner.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Probe {
    /// Names its output files (`probes/<name>.csv`, `probes/<name>_profile.csv`).
    pub name: String,
    pub at: Option<[f64; 2]>,
    pub from: Option<[f64; 2]>,
    pub to: Option<[f64; 2]>,
    /// Points along a line (default [`schema::DEFAULT_LINE_POINTS`]).
    pub points: Option<usize>,
}

impl Probe {
    /// What samples the fields at this probe (`analysis::lines`).
    pub fn sampler(&self) -> crate::analysis::Probe {
        match (self.at, self.from, self.to) {
            (Some([x, y]), _, _) => crate::analysis::Probe::Point { x, y },
            (None, Some(start), Some(end)) => crate::analysis::Probe::Line {
                start,
                end,
                points: self.points.unwrap_or(schema::DEFAULT_LINE_POINTS),
            },
            // validate() refuses a probe that is neither; an empty line samples nothing.
            _ => crate::analysis::Probe::Line {
                start: [0.0; 2],
                end: [0.0; 2],
                points: 0,
            },
        }
    }
}

/// A case that failed to load or validate: one line naming the problem.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseError(pub String);

impl fmt::Display for CaseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for CaseError {}

impl From<CaseError> for crate::Error {
    fn from(e: CaseError) -> Self {
        crate::Error::Case(e.0)
    }
}

impl Case {
    /// Parse TOML text (no validation).
    pub fn from_toml_str(text: &str) -> Result<Case, CaseError> {
        toml::from_str(text).map_err(|e| CaseError(one_line(&e.to_string())))
    }

    pub fn jet_center(&self) -> f64 {
        self.gas.jet_center.unwrap_or(0.5 * self.domain.width)
    }
    /// Volume of one particle (m³).
    pub fn particle_volume(&self) -> f64 {
        std::f64::consts::PI / 6.0 * self.particles.diameter.powi(3)
    }
    /// Solid volume of the initial bed (m³).
    pub fn bed_solid_volume(&self) -> f64 {
        self.bed.solids_fraction * self.domain.width * self.bed.height * self.domain.depth
    }
    /// Bed mass (kg).
    pub fn bed_mass(&self) -> f64 {
        self.bed_solid_volume() * self.particles.density
    }
    /// Real particles represented by one parcel (from the bed mass, so total mass is right for any
    /// parcel count; paper Fig. 1).
    pub fn real_particles_per_parcel(&self) -> f64 {
        self.bed_solid_volume() / (self.particle_volume() * self.bed.parcels as f64)
    }
    /// The smallest void counted as a bubble on this case's grid: its cells (the larger of
    /// `statistics.min_bubble_cells` and the cells of a circle of `min_bubble_diameter`) and
    /// their equivalent diameter (m).
    pub fn smallest_bubble(&self) -> (usize, f64) {
        let cell = (self.domain.width / self.domain.nx as f64)
            * (self.domain.height / self.domain.ny as f64);
        let st = &self.statistics;
        let circle = std::f64::consts::PI / 4.0 * st.min_bubble_diameter.powi(2) / cell;
        // The 1e-9 keeps a diameter that is exactly n cells' from rounding up to n + 1.
        let cells = st
            .min_bubble_cells
            .max((circle - 1e-9).ceil() as usize)
            .max(1);
        let diameter = (4.0 * cells as f64 * cell / std::f64::consts::PI).sqrt();
        (cells, diameter)
    }
    /// Pressure drop that carries the bed's weight, net of buoyancy (Pa).
    pub fn bed_weight_pressure(&self) -> f64 {
        self.bed_mass() * (1.0 - self.gas.density / self.particles.density) * GRAVITY_F64
            / (self.domain.width * self.domain.depth)
    }
}

/// Collapse a multi-line parser message into one line.
pub fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// A small valid case and a loader for it, shared by the tests of the sibling modules.
#[cfg(test)]
mod test_support {
    use super::{load_case, Case, CaseError};

    pub(super) fn base_text() -> &'static str {
        "name = \"t\"\n[domain]\nwidth = 0.1\nheight = 0.2\ndepth = 0.005\nnx = 10\nny = 20\n\
         [particles]\ndiameter = 500e-6\ndensity = 2660.0\n\
         [bed]\nheight = 0.05\nsolids_fraction = 0.5\nparcels = 2000\n"
    }

    /// Write `text` to a fresh file and load it with `overrides`.
    pub(super) fn load(text: &str, overrides: &[&str]) -> Result<Case, CaseError> {
        use std::sync::atomic::{AtomicUsize, Ordering};
        static N: AtomicUsize = AtomicUsize::new(0);
        let dir = std::env::temp_dir().join(format!("fluidbed-case-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(format!("case{}.toml", N.fetch_add(1, Ordering::Relaxed)));
        std::fs::write(&path, text).unwrap();
        let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
        let result = load_case(&path, &overrides);
        std::fs::remove_file(&path).ok();
        result
    }
}
