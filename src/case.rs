//! Case files: the TOML schema, defaults that match the paper, and validation with messages that
//! name the key, the value and the valid range.
//!
//! Every table denies unknown keys, so a misspelt key is an error, never a silently ignored input.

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
    /// Relative residual tolerance of the pressure solve.
    pub cg_tolerance: f64,
    /// Iteration cap of the pressure solve.
    pub cg_max_iterations: usize,
    /// The residual is checked (read back, on the GPU) every this many iterations.
    pub cg_check_interval: usize,
    /// Parcel speeds are capped here (m/s): keeps fixed-point momentum sums in range.
    pub max_parcel_speed: f64,
    /// Below this solids fraction a cell exerts no solid stress on parcels.
    pub stress_min_solids_fraction: f64,
}

impl Default for Numerics {
    fn default() -> Self {
        Numerics {
            dt_max: 2e-4,
            cfl_gas: 0.5,
            cfl_parcel: 0.3,
            cfl_stress: 0.5,
            cg_tolerance: 1e-6,
            cg_max_iterations: 1000,
            cg_check_interval: 8,
            max_parcel_speed: 50.0,
            stress_min_solids_fraction: 1e-3,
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
}

impl Default for Output {
    fn default() -> Self {
        Output { end_time: 1.0, interval: 0.05, snapshots: true }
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

fn range(key: &str, v: f64, lo: f64, hi: f64, lo_open: bool) -> Result<(), CaseError> {
    let ok = v.is_finite() && (if lo_open { v > lo } else { v >= lo }) && v <= hi;
    if ok {
        Ok(())
    } else {
        let lb = if lo_open { "(" } else { "[" };
        Err(CaseError(format!("{key} = {v} is out of range: must be in {lb}{lo}, {hi}]")))
    }
}

impl Case {
    /// Parse TOML text (no validation).
    pub fn from_toml_str(text: &str) -> Result<Case, CaseError> {
        toml::from_str(text).map_err(|e| CaseError(one_line(&e.to_string())))
    }

    /// Check every value against its physical or numerical range.
    pub fn validate(&self) -> Result<(), CaseError> {
        let d = &self.domain;
        if self.name.trim().is_empty() {
            return Err(CaseError("name must not be empty".into()));
        }
        range("domain.width", d.width, 0.0, 100.0, true)?;
        range("domain.height", d.height, 0.0, 100.0, true)?;
        range("domain.depth", d.depth, 0.0, 100.0, true)?;
        if !(2..=8192).contains(&d.nx) {
            return Err(CaseError(format!("domain.nx = {} is out of range: must be in [2, 8192]", d.nx)));
        }
        if !(2..=8192).contains(&d.ny) {
            return Err(CaseError(format!("domain.ny = {} is out of range: must be in [2, 8192]", d.ny)));
        }
        let g = &self.gas;
        range("gas.density", g.density, 0.0, 1e4, true)?;
        range("gas.viscosity", g.viscosity, 0.0, 1.0, true)?;
        range("gas.inlet_velocity", g.inlet_velocity, 0.0, 100.0, false)?;
        range("gas.jet_velocity", g.jet_velocity, 0.0, 500.0, false)?;
        range("gas.jet_width", g.jet_width, 0.0, d.width, false)
            .map_err(|_| CaseError(format!("gas.jet_width = {} is wider than the domain (domain.width = {})", g.jet_width, d.width)))?;
        let c = self.jet_center();
        if g.jet_velocity > 0.0 {
            if g.jet_width <= 0.0 {
                return Err(CaseError("gas.jet_width must be > 0 when gas.jet_velocity > 0".into()));
            }
            if c - 0.5 * g.jet_width < -1e-12 || c + 0.5 * g.jet_width > d.width + 1e-12 {
                return Err(CaseError(format!(
                    "gas.jet_center = {c} with gas.jet_width = {} puts the jet outside the domain [0, {}]",
                    g.jet_width, d.width
                )));
            }
        }
        let p = &self.particles;
        range("particles.diameter", p.diameter, 0.0, 0.1, true)?;
        range("particles.density", p.density, 0.0, 1e5, true)?;
        range("particles.restitution", p.restitution, 0.0, 1.0, false)?;
        range("particles.wall_restitution", p.wall_restitution, 0.0, 1.0, false)?;
        range("particles.wall_tangential", p.wall_tangential, 0.0, 1.0, false)?;
        range("particles.specularity", p.specularity, 0.0, 1.0, false)?;
        range("particles.packing_limit", p.packing_limit, 0.0, 1.0, true)?;
        let b = &self.bed;
        range("bed.bottom", b.bottom, 0.0, d.height, false)?;
        range("bed.height", b.height, 0.0, d.height - b.bottom, true)?;
        range("bed.solids_fraction", b.solids_fraction, 0.0, 1.0, true)?;
        if b.solids_fraction > p.packing_limit {
            return Err(CaseError(format!(
                "bed.solids_fraction = {} overpacks the initial bed: it must not exceed particles.packing_limit = {}",
                b.solids_fraction, p.packing_limit
            )));
        }
        if !(1..=100_000_000).contains(&b.parcels) {
            return Err(CaseError(format!("bed.parcels = {} is out of range: must be in [1, 100000000]", b.parcels)));
        }
        if self.real_particles_per_parcel() < 1.0 {
            return Err(CaseError(format!(
                "bed.parcels = {} gives {:.3} real particles per parcel: use at most {} parcels",
                b.parcels,
                self.real_particles_per_parcel(),
                (self.bed_solid_volume() / self.particle_volume()).floor()
            )));
        }
        let m = &self.model;
        range("model.mppic_pressure", m.mppic_pressure, 0.0, 1e6, false)?;
        range("model.mppic_exponent", m.mppic_exponent, 1.0, 10.0, false)?;
        range("model.mppic_epsilon", m.mppic_epsilon, 0.0, 0.1, true)?;
        range("model.limiter_threshold", m.limiter_threshold, 0.5, 1.0, false)?;
        range("model.theta_min", m.theta_min, 0.0, 1.0, false)?;
        range("model.theta_max", m.theta_max, m.theta_min, 1e4, true)?;
        range("model.g0_max", m.g0_max, 1.0, 1e7, true)?;
        let n = &self.numerics;
        range("numerics.dt_max", n.dt_max, 0.0, 0.1, true)?;
        range("numerics.cfl_gas", n.cfl_gas, 0.0, 1.0, true)?;
        range("numerics.cfl_parcel", n.cfl_parcel, 0.0, 1.0, true)?;
        range("numerics.cfl_stress", n.cfl_stress, 0.0, 2.0, true)?;
        range("numerics.cg_tolerance", n.cg_tolerance, 0.0, 0.1, true)?;
        if n.cg_max_iterations == 0 {
            return Err(CaseError("numerics.cg_max_iterations must be at least 1".into()));
        }
        if n.cg_check_interval == 0 {
            return Err(CaseError("numerics.cg_check_interval must be at least 1".into()));
        }
        range("numerics.max_parcel_speed", n.max_parcel_speed, 0.0, 1e3, true)?;
        if n.max_parcel_speed < g.jet_velocity.max(g.inlet_velocity) {
            return Err(CaseError(format!(
                "numerics.max_parcel_speed = {} is below the fastest inflow ({} m/s)",
                n.max_parcel_speed,
                g.jet_velocity.max(g.inlet_velocity)
            )));
        }
        range("numerics.stress_min_solids_fraction", n.stress_min_solids_fraction, 0.0, 0.1, true)?;
        let o = &self.output;
        range("output.end_time", o.end_time, 0.0, 1e6, false)?;
        range("output.interval", o.interval, 0.0, 1e6, true)?;
        Ok(())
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
    /// Pressure drop that carries the bed's weight, net of buoyancy (Pa).
    pub fn bed_weight_pressure(&self) -> f64 {
        self.bed_mass() * (1.0 - self.gas.density / self.particles.density) * 9.81 / (self.domain.width * self.domain.depth)
    }
}

/// Collapse a multi-line parser message into one line.
pub fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}
