//! Case files: the TOML schema, defaults that match the paper, and validation with messages that
//! name the key, the value and the valid range.
//!
//! Every table denies unknown keys, so a misspelt key is an error, never a silently ignored input.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::path::Path;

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
    /// The inflow (background and jet) ramps linearly from zero to its value over this time (s).
    /// A packed bed hit by its full fluidizing flow at once carries about twice its weight in
    /// drag for a moment, which the packing limiter can only hold at a vanishing time step; a
    /// short ramp, as when a valve opens, avoids that start-up shock. 0 switches it off.
    pub inflow_ramp_time: f64,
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

/// Preconditioner of the pressure CG (the `[numerics] cg_preconditioner` key).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Preconditioner {
    /// Diagonal scaling.
    Jacobi,
    /// One multigrid V-cycle (`crate::multigrid`).
    Multigrid,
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
    pub max_stress_acceleration: f64,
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
            cg_check_interval: 4,
            cg_preconditioner: Preconditioner::Multigrid,
            sort_interval: 25,
            max_parcel_speed: 50.0,
            stress_min_solids_fraction: 1e-3,
            max_stress_acceleration: 500.0,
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
        Output {
            end_time: 1.0,
            interval: 0.05,
            snapshots: true,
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

fn range(key: &str, v: f64, lo: f64, hi: f64, lo_open: bool) -> Result<(), CaseError> {
    let ok = v.is_finite() && (if lo_open { v > lo } else { v >= lo }) && v <= hi;
    if ok {
        Ok(())
    } else {
        let lb = if lo_open { "(" } else { "[" };
        Err(CaseError(format!(
            "{key} = {v} is out of range: must be in {lb}{lo}, {hi}]"
        )))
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
            return Err(CaseError(format!(
                "domain.nx = {} is out of range: must be in [2, 8192]",
                d.nx
            )));
        }
        if !(2..=8192).contains(&d.ny) {
            return Err(CaseError(format!(
                "domain.ny = {} is out of range: must be in [2, 8192]",
                d.ny
            )));
        }
        let g = &self.gas;
        range("gas.density", g.density, 0.0, 1e4, true)?;
        range("gas.viscosity", g.viscosity, 0.0, 1.0, true)?;
        range("gas.inlet_velocity", g.inlet_velocity, 0.0, 100.0, false)?;
        range("gas.jet_velocity", g.jet_velocity, 0.0, 500.0, false)?;
        range("gas.jet_width", g.jet_width, 0.0, d.width, false).map_err(|_| {
            CaseError(format!(
                "gas.jet_width = {} is wider than the domain (domain.width = {})",
                g.jet_width, d.width
            ))
        })?;
        range("gas.inflow_ramp_time", g.inflow_ramp_time, 0.0, 1e3, false)?;
        let c = self.jet_center();
        if g.jet_velocity > 0.0 {
            if g.jet_width <= 0.0 {
                return Err(CaseError(
                    "gas.jet_width must be > 0 when gas.jet_velocity > 0".into(),
                ));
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
        range(
            "particles.wall_restitution",
            p.wall_restitution,
            0.0,
            1.0,
            false,
        )?;
        range(
            "particles.wall_tangential",
            p.wall_tangential,
            0.0,
            1.0,
            false,
        )?;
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
        if !(1..=crate::params::MAX_PARCELS).contains(&b.parcels) {
            return Err(CaseError(format!(
                "bed.parcels = {} is out of range: must be in [1, {}] (the 32-bit fixed-point scatter sums must resolve each parcel to {} counts)",
                b.parcels,
                crate::params::MAX_PARCELS,
                crate::params::MIN_COUNTS_PER_PARCEL
            )));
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
        range(
            "model.limiter_threshold",
            m.limiter_threshold,
            0.5,
            1.0,
            false,
        )?;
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
            return Err(CaseError(
                "numerics.cg_max_iterations must be at least 1".into(),
            ));
        }
        if n.cg_check_interval == 0 {
            return Err(CaseError(
                "numerics.cg_check_interval must be at least 1".into(),
            ));
        }
        range(
            "numerics.max_parcel_speed",
            n.max_parcel_speed,
            0.0,
            1e3,
            true,
        )?;
        if n.max_parcel_speed < g.jet_velocity.max(g.inlet_velocity) {
            return Err(CaseError(format!(
                "numerics.max_parcel_speed = {} is below the fastest inflow ({} m/s)",
                n.max_parcel_speed,
                g.jet_velocity.max(g.inlet_velocity)
            )));
        }
        range(
            "numerics.stress_min_solids_fraction",
            n.stress_min_solids_fraction,
            0.0,
            0.1,
            true,
        )?;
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
        self.bed_mass() * (1.0 - self.gas.density / self.particles.density) * 9.81
            / (self.domain.width * self.domain.depth)
    }
}

/// Collapse a multi-line parser message into one line.
pub fn one_line(s: &str) -> String {
    s.split_whitespace().collect::<Vec<_>>().join(" ")
}

// ---------------------------------------------------------------------------------------------
// Loading a case file with command-line overrides (`--set section.key=value`).

/// Keys the schema accepts that a defaulted case does not serialize: `Option` fields default to
/// `None`, and TOML has no null, so they are missing from [`schema`]'s template. Each comes with a
/// sample value of its type. Add a new optional field here, or `--set` will reject it.
fn optional_keys() -> Vec<(&'static str, toml::Value)> {
    vec![("gas.jet_center", toml::Value::Float(0.0))]
}

/// The smallest case text that deserializes: only the required fields, all zero. Everything else
/// comes from the serde defaults, so a newly added defaulted field joins the key list by itself.
const TEMPLATE_CASE: &str = "
name = \"\"
[domain]
width = 0.0
height = 0.0
depth = 0.0
nx = 0
ny = 0
[particles]
diameter = 0.0
density = 0.0
[bed]
height = 0.0
solids_fraction = 0.0
parcels = 0
";

/// Every valid dotted key with a sample value of its type (the type an override must have).
fn schema() -> Vec<(String, toml::Value)> {
    let template = Case::from_toml_str(TEMPLATE_CASE).expect("TEMPLATE_CASE must deserialize");
    let value = toml::Value::try_from(&template).expect("a Case serializes to TOML");
    let mut keys = Vec::new();
    flatten("", &value, &mut keys);
    for (k, v) in optional_keys() {
        if !keys.iter().any(|(known, _)| known == k) {
            keys.push((k.to_string(), v));
        }
    }
    keys
}

/// Depth-first list of the leaves of a TOML table as (dotted key, value).
fn flatten(prefix: &str, value: &toml::Value, out: &mut Vec<(String, toml::Value)>) {
    match value {
        toml::Value::Table(t) => {
            for (k, v) in t {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&key, v, out);
            }
        }
        leaf => out.push((prefix.to_string(), leaf.clone())),
    }
}

/// All keys a case file or `--set` accepts, dotted (`particles.restitution`, `name`, ...).
pub fn valid_keys() -> Vec<String> {
    schema().into_iter().map(|(k, _)| k).collect()
}

/// Edit distance (insertions, deletions, substitutions), over chars.
fn levenshtein(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    let mut cur = vec![0; b.len() + 1];
    for (i, ca) in a.chars().enumerate() {
        cur[0] = i + 1;
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(ca != *cb);
            cur[j + 1] = sub.min(prev[j + 1] + 1).min(cur[j] + 1);
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

/// The valid key closest to `query`. Distance is the edit distance of the whole dotted key, or,
/// if smaller, that of the last segment plus 2: a right key in the wrong (or no) section, like
/// `bed.restitution` or `restitution`, still finds `particles.restitution`. Ties go to the
/// first key in `keys`.
pub fn nearest_key<'a>(query: &str, keys: &'a [String]) -> Option<&'a str> {
    let leaf = |s: &str| s.rsplit('.').next().unwrap_or(s).to_string();
    let q_leaf = leaf(query);
    keys.iter()
        .min_by_key(|k| levenshtein(query, k).min(levenshtein(&q_leaf, &leaf(k)) + 2))
        .map(String::as_str)
}

/// Parse the text after `=` of an override as a TOML value of the type `expected` has. Bare
/// words (`ktgf-pressure`) are strings; an integer is accepted where a float is expected.
fn parse_override_value(
    key: &str,
    raw: &str,
    expected: &toml::Value,
) -> Result<toml::Value, String> {
    use toml::Value as V;
    let raw = raw.trim();
    let parsed = format!("v = {raw}")
        .parse::<toml::Table>()
        .ok()
        .filter(|t| t.len() == 1)
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| V::String(raw.to_string()));
    match (expected, parsed) {
        (V::String(_), V::String(s)) => Ok(V::String(s)),
        // A string key takes the text as written: `--set name=2024-01-01` is a name, not a date.
        (V::String(_), _) => Ok(V::String(raw.to_string())),
        (V::Float(_), V::Float(f)) => Ok(V::Float(f)),
        (V::Float(_), V::Integer(i)) => Ok(V::Float(i as f64)),
        (V::Float(_), _) => Err(format!("{key} expects a number")),
        (V::Integer(_), V::Integer(i)) => Ok(V::Integer(i)),
        (V::Integer(_), _) => Err(format!("{key} expects an integer")),
        (V::Boolean(_), V::Boolean(b)) => Ok(V::Boolean(b)),
        (V::Boolean(_), _) => Err(format!("{key} expects true or false")),
        (_, other) => Ok(other),
    }
}

/// The key of a `KEY=VALUE` override, trimmed (None without `=`).
fn override_key(spec: &str) -> Option<&str> {
    spec.split_once('=').map(|(k, _)| k.trim())
}

/// Apply one `section.key=value` override to a parsed case file.
fn apply_override(
    root: &mut toml::Value,
    spec: &str,
    schema: &[(String, toml::Value)],
) -> Result<(), CaseError> {
    let err = |why: String| CaseError(format!("--set {spec}: {why}"));
    let Some((key, raw)) = spec.split_once('=') else {
        return Err(err(
            "expected KEY=VALUE, e.g. particles.restitution=0.99".into()
        ));
    };
    let key = key.trim();
    let Some((_, expected)) = schema.iter().find(|(k, _)| k == key) else {
        let keys: Vec<String> = schema.iter().map(|(k, _)| k.clone()).collect();
        let near = nearest_key(key, &keys).unwrap_or("?");
        return Err(err(format!(
            "unknown key `{key}` (nearest valid key: `{near}`)"
        )));
    };
    let value = parse_override_value(key, raw, expected).map_err(err)?;
    let mut table = root.as_table_mut().expect("a case file parses to a table");
    let mut parts: Vec<&str> = key.split('.').collect();
    let leaf = parts.pop().expect("split yields at least one part");
    for part in parts {
        let entry = table
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(Default::default()));
        table = entry.as_table_mut().ok_or_else(|| {
            err(format!(
                "`{part}` in the case file is not a table, so `{key}` cannot be set"
            ))
        })?;
    }
    table.insert(leaf.to_string(), value);
    Ok(())
}

/// Turn integers into floats wherever the schema expects a float (`restitution = 1`), so the
/// deserialized case does not depend on serde's integer-to-float leniency.
fn normalize_floats(root: &mut toml::Value, schema: &[(String, toml::Value)]) {
    for (key, sample) in schema {
        if !matches!(sample, toml::Value::Float(_)) {
            continue;
        }
        let mut node = Some(&mut *root);
        for part in key.split('.') {
            node = node
                .and_then(|n| n.as_table_mut())
                .and_then(|t| t.get_mut(part));
        }
        if let Some(v) = node {
            if let toml::Value::Integer(i) = *v {
                *v = toml::Value::Float(i as f64);
            }
        }
    }
}

/// A TOML error as "line L, column C: message" on one line.
fn toml_error_line(text: &str, e: &toml::de::Error) -> String {
    let msg = one_line(e.message());
    match e.span() {
        Some(span) => {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
            format!("line {line}, column {column}: {msg}")
        }
        None => msg,
    }
}

/// For serde's "unknown field `x`": the nearest valid key (or section, when `x` is a section
/// name) to the offending dotted key of the file.
fn unknown_field_hint(
    msg: &str,
    file: &toml::Value,
    schema: &[(String, toml::Value)],
) -> Option<String> {
    let field = msg.strip_prefix("unknown field `")?.split('`').next()?;
    let mut present = Vec::new();
    flatten("", file, &mut present);
    // The offending key, cut after the unknown segment: `partcles`, or `particles.diamter`.
    let culprit = present.into_iter().find_map(|(k, _)| {
        if schema.iter().any(|(s, _)| *s == k) {
            return None;
        }
        let parts: Vec<&str> = k.split('.').collect();
        let depth = parts.iter().position(|p| *p == field)? + 1;
        Some((parts[..depth].join("."), depth))
    })?;
    let (culprit, depth) = culprit;
    // Compare against valid keys cut to the same depth (sections for a misspelt section).
    let mut candidates: Vec<String> = Vec::new();
    for (k, _) in schema {
        let cut: Vec<&str> = k.split('.').take(depth).collect();
        if cut.len() == depth && !candidates.contains(&cut.join(".")) {
            candidates.push(cut.join("."));
        }
    }
    Some(format!(
        " (`{culprit}`: did you mean `{}`?)",
        nearest_key(&culprit, &candidates)?
    ))
}

/// Name the override behind an error about one of the overridden keys.
fn blame_override(msg: String, overrides: &[String]) -> String {
    match overrides
        .iter()
        .rev()
        .find(|o| override_key(o).is_some_and(|k| !k.is_empty() && msg.contains(k)))
    {
        Some(o) => format!("{msg} (set on the command line: {})", o.trim()),
        None => msg,
    }
}

/// Read a case file, apply `section.key=value` overrides in order, deserialize and validate.
///
/// Every error is one line that names the file (or the override) and the key: a read failure
/// gives the OS error, a TOML error its line and column, an unknown key the nearest valid key.
pub fn load_case(path: &Path, overrides: &[String]) -> Result<Case, CaseError> {
    let shown = path.display();
    let text = std::fs::read_to_string(path)
        .map_err(|e| CaseError(format!("cannot read case file {shown}: {e}")))?;
    let file = toml::from_str::<toml::Table>(&text)
        .map(toml::Value::Table)
        .map_err(|e| CaseError(format!("{shown}: {}", toml_error_line(&text, &e))))?;
    let schema = schema();
    let mut merged = file.clone();
    for spec in overrides {
        apply_override(&mut merged, spec, &schema)?;
    }
    normalize_floats(&mut merged, &schema);
    let case: Case = match merged.try_into() {
        Ok(case) => case,
        Err(merged_err) => {
            // If the file alone is wrong, report it with its line number; otherwise an override
            // broke it (e.g. a negative integer for an unsigned key), so name the override.
            if let Err(e) = toml::from_str::<Case>(&text) {
                let hint = unknown_field_hint(e.message(), &file, &schema).unwrap_or_default();
                return Err(CaseError(format!(
                    "{shown}: {}{hint}",
                    toml_error_line(&text, &e)
                )));
            }
            let msg = format!("{shown}: {}", one_line(&merged_err.to_string()));
            return Err(CaseError(blame_override(msg, overrides)));
        }
    };
    case.validate()
        .map_err(|e| CaseError(blame_override(format!("{shown}: {e}"), overrides)))?;
    Ok(case)
}

// ---------------------------------------------------------------------------------------------
// Derived quantities for `fluidbed check`.

/// Gravity (m/s²), the value the rest of the crate uses.
const GRAVITY: f64 = 9.81;

/// Minimum-fluidization velocity (m/s) from the Wen–Yu correlation:
/// Ar = ρg (ρp − ρg) g d³ / μ², Re_mf = √(33.7² + 0.0408 Ar) − 33.7, Umf = Re_mf μ / (ρg d).
/// Arguments in SI: particle diameter, particle density, gas density, gas viscosity.
pub fn wen_yu_minimum_fluidization_velocity(
    diameter: f64,
    particle_density: f64,
    gas_density: f64,
    gas_viscosity: f64,
) -> f64 {
    let ar = gas_density * (particle_density - gas_density) * GRAVITY * diameter.powi(3)
        / gas_viscosity.powi(2);
    let re_mf = (33.7f64.powi(2) + 0.0408 * ar).sqrt() - 33.7;
    re_mf * gas_viscosity / (gas_density * diameter)
}

/// Cd·Re² of the Schiller–Naumann drag law, Cd = 24/Re (1 + 0.15 Re^0.687), with Cd = 0.44 from
/// Re = 1000 on (the branch the solver's Wen–Yu drag uses). Written as Cd·Re² so it is finite at
/// Re = 0 and increasing in Re.
fn schiller_naumann_cd_re2(re: f64) -> f64 {
    if re < 1000.0 {
        24.0 * re * (1.0 + 0.15 * re.powf(0.687))
    } else {
        0.44 * re * re
    }
}

/// Terminal settling velocity (m/s) of one particle in still gas with Schiller–Naumann drag:
/// solves ρg Cd π d²/8 · w² = (ρp − ρg) g π d³/6 by bisection. The Stokes velocity is an upper
/// bound (Schiller–Naumann drag is never below Stokes drag) and drag grows with w, so the
/// bracket [0, w_Stokes] always holds the one root. 0 for a particle no denser than the gas.
/// Arguments in SI: particle diameter, particle density, gas density, gas viscosity.
pub fn schiller_naumann_terminal_velocity(
    diameter: f64,
    particle_density: f64,
    gas_density: f64,
    gas_viscosity: f64,
) -> f64 {
    let net_weight =
        (particle_density - gas_density) * GRAVITY * std::f64::consts::PI * diameter.powi(3) / 6.0;
    if net_weight.is_nan() || net_weight <= 0.0 {
        return 0.0;
    }
    // Drag force ρg Cd π d²/8 w² written with Re = ρg w d / μ: (π/8) μ²/ρg · Cd Re².
    let excess = |w: f64| {
        let re = gas_density * w * diameter / gas_viscosity;
        std::f64::consts::PI / 8.0 * gas_viscosity.powi(2) / gas_density
            * schiller_naumann_cd_re2(re)
            - net_weight
    };
    let (mut lo, mut hi) = (
        0.0,
        (particle_density - gas_density) * GRAVITY * diameter.powi(2) / (18.0 * gas_viscosity),
    );
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if excess(mid) > 0.0 {
            hi = mid;
        } else {
            lo = mid;
        }
        if hi - lo <= 1e-12 * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// A number with about 4 significant digits, fixed-point where that reads well.
fn sig4(x: f64) -> String {
    let a = x.abs();
    if x == 0.0 || !x.is_finite() {
        format!("{x}")
    } else if (1e-3..1e6).contains(&a) {
        let decimals = (3 - a.log10().floor() as i32).max(0) as usize;
        format!("{x:.decimals$}")
    } else {
        format!("{x:.3e}")
    }
}

impl Case {
    /// Wen–Yu minimum-fluidization velocity of the case's particles and gas (m/s).
    pub fn minimum_fluidization_velocity(&self) -> f64 {
        let (p, g) = (&self.particles, &self.gas);
        wen_yu_minimum_fluidization_velocity(p.diameter, p.density, g.density, g.viscosity)
    }

    /// Schiller–Naumann terminal velocity of one of the case's particles (m/s).
    pub fn terminal_velocity(&self) -> f64 {
        let (p, g) = (&self.particles, &self.gas);
        schiller_naumann_terminal_velocity(p.diameter, p.density, g.density, g.viscosity)
    }

    /// The derived quantities `fluidbed check` prints, one `label: value` per line. Computed in
    /// f64 from the case itself (the solver's grid is f32; the numbers agree to print precision).
    pub fn derived_report(&self) -> String {
        let d = &self.domain;
        let (dx, dy) = (d.width / d.nx as f64, d.height / d.ny as f64);
        let cell_volume = dx * dy * d.depth;
        // Cells the initial bed covers (fractional rows count): parcels per cell is the
        // statistical-weight check of SPEC §9.
        let bed_cells = d.nx as f64 * self.bed.height / dy;
        let parcels_per_bed_cell = self.bed.parcels as f64 / bed_cells;
        let parcel_volume_fraction =
            self.real_particles_per_parcel() * self.particle_volume() / cell_volume;
        let umf = self.minimum_fluidization_velocity();
        let ut = self.terminal_velocity();
        let re_t = self.gas.density * ut * self.particles.diameter / self.gas.viscosity;
        let g = &self.gas;

        let mut lines: Vec<(String, String)> = vec![
            (
                "cells".into(),
                format!("{} x {} = {}", d.nx, d.ny, d.nx * d.ny),
            ),
            ("dx".into(), format!("{} m", sig4(dx))),
            ("dy".into(), format!("{} m", sig4(dy))),
            ("depth".into(), format!("{} m", sig4(d.depth))),
            ("parcels".into(), format!("{}", self.bed.parcels)),
            (
                "real particles per parcel".into(),
                sig4(self.real_particles_per_parcel()),
            ),
            ("bed mass".into(), format!("{} kg", sig4(self.bed_mass()))),
            (
                "bed weight pressure".into(),
                format!("{} Pa", sig4(self.bed_weight_pressure())),
            ),
            (
                "mean parcels per bed cell".into(),
                sig4(parcels_per_bed_cell),
            ),
            (
                "parcel solid volume / cell volume".into(),
                sig4(parcel_volume_fraction),
            ),
            ("Umf (Wen-Yu)".into(), format!("{} m/s", sig4(umf))),
            (
                "terminal velocity (Schiller-Naumann)".into(),
                format!("{} m/s (Re {})", sig4(ut), sig4(re_t)),
            ),
            (
                "inflow / Umf".into(),
                format!(
                    "{} ({} m/s)",
                    sig4(g.inlet_velocity / umf),
                    sig4(g.inlet_velocity)
                ),
            ),
        ];
        if g.jet_velocity > 0.0 {
            lines.push((
                "jet".into(),
                format!(
                    "{} m/s over {} m at x = {} m (jet / Umf {})",
                    sig4(g.jet_velocity),
                    sig4(g.jet_width),
                    sig4(self.jet_center()),
                    sig4(g.jet_velocity / umf)
                ),
            ));
        }
        lines.push((
            "stress model".into(),
            self.model.stress.as_str().to_string(),
        ));
        lines.push((
            "packing limit".into(),
            format!(
                "{} (limiter above {})",
                sig4(self.particles.packing_limit),
                sig4(self.model.limiter_threshold * self.particles.packing_limit)
            ),
        ));
        let levels = crate::multigrid::levels(self.domain.nx as u32, self.domain.ny as u32);
        lines.push((
            "pressure solve".into(),
            match self.numerics.cg_preconditioner {
                Preconditioner::Jacobi => format!(
                    "CG, Jacobi preconditioner, relative tolerance {:e}",
                    self.numerics.cg_tolerance
                ),
                Preconditioner::Multigrid => format!(
                    "CG, multigrid preconditioner ({} levels, coarsest {} x {}), relative tolerance {:e}",
                    levels.len(),
                    levels.last().map_or(0, |l| l.nx),
                    levels.last().map_or(0, |l| l.ny),
                    self.numerics.cg_tolerance
                ),
            },
        ));

        // Advice, not errors: the case is valid, but these usually are not what was meant.
        if parcels_per_bed_cell < 10.0 {
            lines.push((
                "note".into(),
                "fewer than 10 parcels per bed cell: the solids fraction will be noisy".into(),
            ));
        }
        if g.inlet_velocity > 0.0 && g.inlet_velocity < umf {
            lines.push((
                "note".into(),
                "inflow below Umf: the bed stays fixed away from any jet".into(),
            ));
        }
        if g.inlet_velocity > ut {
            lines.push((
                "note".into(),
                "inflow above the terminal velocity: particles will be carried out".into(),
            ));
        }

        let width = lines.iter().map(|(l, _)| l.len()).max().unwrap_or(0) + 1;
        lines
            .iter()
            .map(|(label, value)| format!("{:<width$} {value}\n", format!("{label}:")))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const AIR: (f64, f64) = (1.225, 1.7894e-5);

    fn base_text() -> &'static str {
        "name = \"t\"\n[domain]\nwidth = 0.1\nheight = 0.2\ndepth = 0.005\nnx = 10\nny = 20\n\
         [particles]\ndiameter = 500e-6\ndensity = 2660.0\n\
         [bed]\nheight = 0.05\nsolids_fraction = 0.5\nparcels = 2000\n"
    }

    /// Write `text` to a fresh file and load it with `overrides`.
    fn load(text: &str, overrides: &[&str]) -> Result<Case, CaseError> {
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

    #[test]
    fn wen_yu_matches_spec_reference_numbers() {
        let umf_700 = wen_yu_minimum_fluidization_velocity(700e-6, 2500.0, AIR.0, AIR.1);
        let umf_500 = wen_yu_minimum_fluidization_velocity(500e-6, 2660.0, AIR.0, AIR.1);
        assert!((umf_700 - 0.33).abs() < 0.01, "Umf 700 um = {umf_700}");
        assert!((umf_500 - 0.20).abs() < 0.01, "Umf 500 um = {umf_500}");
    }

    #[test]
    fn schiller_naumann_matches_spec_reference_numbers() {
        let ut_500 = schiller_naumann_terminal_velocity(500e-6, 2660.0, AIR.0, AIR.1);
        let ut_700 = schiller_naumann_terminal_velocity(700e-6, 2500.0, AIR.0, AIR.1);
        assert!((ut_500 / 3.835 - 1.0).abs() < 0.005, "ut 500 um = {ut_500}");
        assert!((ut_700 / 4.996 - 1.0).abs() < 0.005, "ut 700 um = {ut_700}");
        // At the root, drag balances net weight.
        let (d, rp, (rg, mu)) = (500e-6, 2660.0, AIR);
        let re = rg * ut_500 * d / mu;
        let cd = 24.0 / re * (1.0 + 0.15 * re.powf(0.687));
        let drag = rg * cd * std::f64::consts::PI * d * d / 8.0 * ut_500 * ut_500;
        let weight = (rp - rg) * GRAVITY * std::f64::consts::PI * d.powi(3) / 6.0;
        assert!((drag / weight - 1.0).abs() < 1e-9);
        assert_eq!(
            schiller_naumann_terminal_velocity(1e-3, 1.0, 1.225, AIR.1),
            0.0
        );
    }

    #[test]
    fn template_covers_every_section() {
        let keys = valid_keys();
        for k in [
            "name",
            "domain.nx",
            "gas.jet_center",
            "particles.restitution",
            "bed.seed",
            "model.stress",
            "numerics.cg_tolerance",
            "output.snapshots",
        ] {
            assert!(keys.iter().any(|x| x == k), "{k} missing from {keys:?}");
        }
        assert_eq!(keys.iter().filter(|k| *k == "gas.jet_center").count(), 1);
    }

    #[test]
    fn levenshtein_basics() {
        assert_eq!(levenshtein("", ""), 0);
        assert_eq!(levenshtein("abc", ""), 3);
        assert_eq!(levenshtein("kitten", "sitting"), 3);
        assert_eq!(levenshtein("diamter", "diameter"), 1);
    }

    #[test]
    fn nearest_key_suggestions() {
        let keys = valid_keys();
        assert_eq!(
            nearest_key("particles.diamter", &keys),
            Some("particles.diameter")
        );
        assert_eq!(
            nearest_key("partcles.restitution", &keys),
            Some("particles.restitution")
        );
        assert_eq!(
            nearest_key("restitution", &keys),
            Some("particles.restitution")
        );
        assert_eq!(
            nearest_key("bed.restitution", &keys),
            Some("particles.restitution")
        );
        assert_eq!(nearest_key("model.stres", &keys), Some("model.stress"));
        assert_eq!(
            nearest_key("output.endtime", &keys),
            Some("output.end_time")
        );
    }

    #[test]
    fn override_values_parse_by_expected_type() {
        use toml::Value as V;
        let f = V::Float(0.0);
        assert_eq!(parse_override_value("k", "1", &f), Ok(V::Float(1.0)));
        assert_eq!(parse_override_value("k", " 0.99 ", &f), Ok(V::Float(0.99)));
        assert_eq!(parse_override_value("k", "1e-3", &f), Ok(V::Float(1e-3)));
        assert!(parse_override_value("k", "abc", &f)
            .unwrap_err()
            .contains("expects a number"));
        let s = V::String(String::new());
        assert_eq!(
            parse_override_value("k", "ktgf-pressure", &s),
            Ok(V::String("ktgf-pressure".into()))
        );
        assert_eq!(
            parse_override_value("k", "\"quoted text\"", &s),
            Ok(V::String("quoted text".into()))
        );
        assert_eq!(
            parse_override_value("k", "42", &s),
            Ok(V::String("42".into()))
        );
        let i = V::Integer(0);
        assert_eq!(parse_override_value("k", "7", &i), Ok(V::Integer(7)));
        assert!(parse_override_value("k", "7.5", &i)
            .unwrap_err()
            .contains("expects an integer"));
        let b = V::Boolean(true);
        assert_eq!(
            parse_override_value("k", "false", &b),
            Ok(V::Boolean(false))
        );
        assert!(parse_override_value("k", "no", &b).is_err());
    }

    #[test]
    fn load_case_applies_overrides() {
        let c = load(
            base_text(),
            &[
                "particles.restitution=1",
                "model.stress=ktgf-pressure",
                "output.end_time=2",
                "gas.jet_center=0.03",
                "output.snapshots=false",
                "bed.parcels=1000",
                "name=renamed",
            ],
        )
        .unwrap();
        assert_eq!(c.particles.restitution, 1.0);
        assert_eq!(c.model.stress, StressModel::KtgfPressure);
        assert_eq!(c.output.end_time, 2.0);
        assert_eq!(c.gas.jet_center, Some(0.03));
        assert!(!c.output.snapshots);
        assert_eq!(c.bed.parcels, 1000);
        assert_eq!(c.name, "renamed");
        // Integers in the file where floats are expected load as floats.
        let c = load(
            &base_text().replace("density = 2660.0", "density = 2660"),
            &[],
        )
        .unwrap();
        assert_eq!(c.particles.density, 2660.0);
    }

    #[test]
    fn load_case_errors_are_one_line_and_name_the_problem() {
        let one = |r: Result<Case, CaseError>| {
            let e = r.unwrap_err().0;
            assert!(!e.contains('\n'), "{e}");
            e
        };
        let e = one(load(base_text(), &["particles.diamter=1e-3"]));
        assert!(
            e.contains("particles.diamter") && e.contains("`particles.diameter`"),
            "{e}"
        );
        let e = one(load(base_text(), &["particles.restitution=1.5"]));
        assert!(
            e.contains("particles.restitution")
                && e.contains("[0, 1]")
                && e.contains("command line"),
            "{e}"
        );
        let e = one(load(base_text(), &["model.stress=bogus"]));
        assert!(e.contains("model.stress") && e.contains("bogus"), "{e}");
        let e = one(load(base_text(), &["bed.parcels=-5"]));
        assert!(e.contains("bed.parcels"), "{e}");
        let e = one(load(base_text(), &["bed.parcels=20000000"]));
        assert!(
            e.contains("bed.parcels") && e.contains("16609443") && e.contains("fixed-point"),
            "{e}"
        );
        let e = one(load(base_text(), &["noequals"]));
        assert!(e.contains("KEY=VALUE"), "{e}");
        let e = one(load(&base_text().replace("diameter", "diamter"), &[]));
        assert!(
            e.contains("diamter")
                && e.contains("line 9")
                && e.contains("did you mean `particles.diameter`"),
            "{e}"
        );
        let e = one(load(&base_text().replace("[particles]", "[partcles]"), &[]));
        assert!(e.contains("`partcles`: did you mean `particles`?"), "{e}");
        let e = one(load("name = \"x\"\n[domain\n", &[]));
        assert!(e.contains("line 2"), "{e}");
        let e = one(load_case(Path::new("/nonexistent/case.toml"), &[]));
        assert!(e.contains("/nonexistent/case.toml"), "{e}");
    }

    #[test]
    fn derived_report_lists_the_quantities() {
        let c = load(base_text(), &["gas.inlet_velocity=0.3"]).unwrap();
        let r = c.derived_report();
        for label in [
            "cells:",
            "dx:",
            "dy:",
            "parcels:",
            "real particles per parcel:",
            "bed mass:",
            "bed weight pressure:",
            "mean parcels per bed cell:",
            "parcel solid volume / cell volume:",
            "Umf (Wen-Yu):",
            "terminal velocity (Schiller-Naumann):",
            "inflow / Umf:",
            "stress model:",
            "pressure solve:",
        ] {
            assert!(r.contains(label), "{label} missing from\n{r}");
        }
        assert!(r.contains("10 x 20 = 200"), "{r}");
        // 2000 parcels over the 10 x 5 cells of the bed.
        assert!(
            r.contains("mean parcels per bed cell:") && r.contains(" 40.00\n"),
            "{r}"
        );
        assert!(r.contains("ktgf-stress"), "{r}");
    }
}
