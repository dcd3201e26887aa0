//! Range checks of a parsed case: every value against its physical or numerical range, with a
//! message that names the key, the value and the valid range, so a bad case fails before any
//! buffer is allocated.

use super::{schema, Case, CaseError, Probe};

/// The most `numerics.packing_projection_passes` accepted.
pub const MAX_PROJECTION_PASSES: usize = 16;
/// The most `numerics.packing_repeats` accepted.
pub const MAX_PACKING_REPEATS: usize = 100;

/// A value as the user can read it back: its shortest exact digits, in exponent form when very
/// small or large (`1e-300`, not three hundred zeros).
pub fn value_text(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e7).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// A bound as the user reads it: six significant digits at most, so a bound computed in floats
/// prints as `0.1`, not `0.09999999999999998`.
pub fn bound_text(v: f64) -> String {
    if !v.is_finite() || v == 0.0 {
        return format!("{v}");
    }
    let rounded: f64 = format!("{v:.5e}").parse().unwrap_or(v);
    value_text(rounded)
}

/// `v` must be finite and in `[lo, hi]`, or `(lo, hi]` with `lo_open`; the error names `key`.
fn range(key: &str, v: f64, lo: f64, hi: f64, lo_open: bool) -> Result<(), CaseError> {
    let ok = v.is_finite() && (if lo_open { v > lo } else { v >= lo }) && v <= hi;
    if ok {
        Ok(())
    } else {
        let lb = if lo_open { "(" } else { "[" };
        Err(CaseError(format!(
            "{key} = {} is out of range: must be in {lb}{}, {}]",
            value_text(v),
            bound_text(lo),
            bound_text(hi)
        )))
    }
}

/// [`range`] with the bounds the key table gives `key` (`schema::KEYS`): the range the page
/// documents is the one enforced.
fn in_range(key: &str, v: f64) -> Result<(), CaseError> {
    let b = schema::bounds(key);
    range(key, v, b.lo, b.hi, b.lo_open)
}

/// [`in_range`] for a physical quantity, with its unit and what its bounds stand for (`why`,
/// shown after the range: the bounds are physical, not numerical, and docs/cases.md gives their
/// sources).
fn physical(key: &str, v: f64, why: &str) -> Result<(), CaseError> {
    let unit = schema::spec(key).unit;
    in_range(key, v).map_err(|e| CaseError(format!("{} {unit} ({why})", e.0)))
}

/// An integer key against the key table's bounds, printed as integers.
fn count_in_range(key: &str, n: usize) -> Result<(), CaseError> {
    let b = schema::bounds(key);
    if b.contains(n as f64) {
        Ok(())
    } else {
        Err(CaseError(format!(
            "{key} = {n} is out of range: must be in {}",
            b.count_text()
        )))
    }
}

/// Physical ranges of the case's material and time-step keys (docs/cases.md gives the
/// sources): values outside them are not a fluidized bed of gas and particles, and the
/// degenerate ones (1e-300) divide by nearly zero at the first step.
pub mod physical_ranges {
    /// Particle diameter (m): 1 µm (cohesive powders, Geldart C, whose van der Waals forces the
    /// model leaves out, are coarser) to 0.1 m (coarser than any fluidized solid: Geldart D
    /// beds reach a few cm).
    pub const DIAMETER: (f64, f64) = (1e-6, 0.1);
    /// Particle density (kg/m³): 10 (expanded polymer foams, aerogel granules from ~20) to
    /// 25 000 (osmium 22 590, the densest element).
    pub const PARTICLE_DENSITY: (f64, f64) = (10.0, 25_000.0);
    /// Gas density (kg/m³): 0.01 (air at 1 kPa) to 500 (gases near their critical point: CO₂
    /// at 100 bar and 35 °C ~ 700; pressurised beds run at 10–30 bar, ~ 10–40).
    pub const GAS_DENSITY: (f64, f64) = (0.01, 500.0);
    /// Gas viscosity (Pa s): 1e-6 (below any gas: H₂ 8.8e-6 at 20 °C) to 1 (the schema's bound).
    pub const GAS_VISCOSITY: (f64, f64) = (1e-6, 1.0);
    /// Largest time step (s): 1e-7 (far below any bound the solver sets on the shipped beds,
    /// ~1e-5; smaller only stalls a run) to 0.1.
    pub const DT_MAX: (f64, f64) = (1e-7, 0.1);
    /// Column depth (m): 0.1 mm to 100 m; and at least one particle diameter.
    pub const DEPTH: (f64, f64) = (1e-4, 100.0);
    /// Column width and height (m): 1 mm to 100 m.
    pub const EXTENT: (f64, f64) = (1e-3, 100.0);
}

/// The first non-finite real under `v` as (dotted key, value); array entries are named
/// `key[i]` (0-based, as `probe[0].at[1]`).
fn first_non_finite(key: &str, v: &toml::Value) -> Option<(String, f64)> {
    let join = |k: &str| {
        if key.is_empty() {
            k.to_string()
        } else {
            format!("{key}.{k}")
        }
    };
    match v {
        toml::Value::Float(f) if !f.is_finite() => Some((key.to_string(), *f)),
        toml::Value::Table(t) => t.iter().find_map(|(k, v)| first_non_finite(&join(k), v)),
        toml::Value::Array(a) => a
            .iter()
            .enumerate()
            .find_map(|(i, v)| first_non_finite(&format!("{key}[{i}]"), v)),
        _ => None,
    }
}

impl Case {
    /// Every real of the case is finite. The case is walked as TOML, so a new f64 field (or an
    /// optional one, like `gas.jet_center`) is covered without a line here: a NaN would pass
    /// the comparisons below that are written as `v > lo` and poison the run.
    fn check_finite(&self) -> Result<(), CaseError> {
        let value = toml::Value::try_from(self)
            .map_err(|e| CaseError(format!("the case does not serialize: {e}")))?;
        match first_non_finite("", &value) {
            Some((key, v)) => Err(CaseError(format!("{key} = {v} is not a finite number"))),
            None => Ok(()),
        }
    }

    /// Check every value against its physical or numerical range.
    pub fn validate(&self) -> Result<(), CaseError> {
        self.check_finite()?;
        let d = &self.domain;
        if self.name.trim().is_empty() {
            return Err(CaseError("name must not be empty".into()));
        }
        physical("domain.width", d.width, "a column")?;
        physical("domain.height", d.height, "a column")?;
        physical("domain.depth", d.depth, "a pseudo-2D column's depth")?;
        count_in_range("domain.nx", d.nx)?;
        count_in_range("domain.ny", d.ny)?;
        let g = &self.gas;
        physical(
            "gas.density",
            g.density,
            "a gas, from 1 kPa to near its critical point",
        )?;
        physical(
            "gas.viscosity",
            g.viscosity,
            "air is 1.8e-5, hydrogen 8.8e-6",
        )?;
        in_range("gas.inlet_velocity", g.inlet_velocity)?;
        in_range("gas.jet_velocity", g.jet_velocity)?;
        range("gas.jet_width", g.jet_width, 0.0, d.width, false).map_err(|_| {
            CaseError(format!(
                "gas.jet_width = {} is wider than the domain (domain.width = {})",
                g.jet_width, d.width
            ))
        })?;
        in_range("gas.inflow_ramp_time", g.inflow_ramp_time)?;
        in_range("gas.jet_start_time", g.jet_start_time)?;
        if let Some(t) = g.jet_ramp_time {
            in_range("gas.jet_ramp_time", t)?;
        }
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
        physical(
            "particles.diameter",
            p.diameter,
            "1 µm to 10 cm: fluidizable solids",
        )?;
        physical("particles.density", p.density, "polymer foams to osmium")?;
        if p.density <= g.density {
            return Err(CaseError(format!(
                "particles.density = {} kg/m³ is not above gas.density = {} kg/m³: the particles would float",
                value_text(p.density),
                value_text(g.density)
            )));
        }
        if d.depth < p.diameter {
            return Err(CaseError(format!(
                "domain.depth = {} m is thinner than one particle (particles.diameter = {} m): a pseudo-2D bed holds at least one particle across its depth",
                value_text(d.depth),
                value_text(p.diameter)
            )));
        }
        in_range("particles.restitution", p.restitution)?;
        if p.restitution >= 1.0 && self.model.stress.uses_kinetic_theory() {
            return Err(CaseError(format!(
                "particles.restitution = {} with model.stress = \"{}\": at e = 1 the granular-temperature balance loses its collisional dissipation (γ ∝ 1 − e²), so Θ is held only by model.theta_max and the run diverges; use e < 1 (the paper: 0.9–0.99) or model.stress = \"mppic\"",
                p.restitution,
                self.model.stress.as_str()
            )));
        }
        in_range("particles.wall_restitution", p.wall_restitution)?;
        in_range("particles.wall_tangential", p.wall_tangential)?;
        in_range("particles.specularity", p.specularity)?;
        in_range("particles.packing_limit", p.packing_limit)?;
        let b = &self.bed;
        if !(b.bottom.is_finite() && b.bottom >= 0.0 && b.bottom < d.height) {
            return Err(CaseError(format!(
                "bed.bottom = {} is out of range: must be in [0, {}) m, below the top of the column (domain.height = {} m)",
                value_text(b.bottom),
                bound_text(d.height),
                value_text(d.height)
            )));
        }
        range("bed.height", b.height, 0.0, d.height, true)?;
        if b.bottom + b.height > d.height * (1.0 + 1e-12) {
            return Err(CaseError(format!(
                "bed.bottom = {} m and bed.height = {} m put the top of the bed at {} m, above the top of the column (domain.height = {} m): bed.bottom + bed.height must not exceed it (lower bed.bottom to at most {} m or bed.height to at most {} m)",
                value_text(b.bottom),
                value_text(b.height),
                bound_text(b.bottom + b.height),
                value_text(d.height),
                bound_text(d.height - b.height),
                bound_text(d.height - b.bottom)
            )));
        }
        in_range("bed.solids_fraction", b.solids_fraction)?;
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
            let particles = self.bed_solid_volume() / self.particle_volume();
            if particles < 1.0 {
                return Err(CaseError(format!(
                    "the seeded bed holds {} real particles, less than one: bed.height = {} m × bed.solids_fraction = {} × domain.width = {} m × domain.depth = {} m against particles.diameter = {} m",
                    bound_text(particles),
                    value_text(b.height),
                    value_text(b.solids_fraction),
                    value_text(d.width),
                    value_text(d.depth),
                    value_text(p.diameter)
                )));
            }
            return Err(CaseError(format!(
                "bed.parcels = {} gives {:.3} real particles per parcel: use at most {} parcels",
                b.parcels,
                self.real_particles_per_parcel(),
                particles.floor()
            )));
        }
        let m = &self.model;
        in_range("model.mppic_pressure", m.mppic_pressure)?;
        in_range("model.mppic_exponent", m.mppic_exponent)?;
        in_range("model.mppic_epsilon", m.mppic_epsilon)?;
        in_range("model.limiter_threshold", m.limiter_threshold)?;
        in_range("model.theta_min", m.theta_min)?;
        range("model.theta_max", m.theta_max, m.theta_min, 1e4, true)?;
        in_range("model.g0_max", m.g0_max)?;
        in_range("model.friction_coefficient", m.friction_coefficient)?;
        in_range("model.friction_exponent", m.friction_exponent)?;
        in_range("model.friction_gap_exponent", m.friction_gap_exponent)?;
        in_range("model.friction_onset", m.friction_onset)?;
        if m.friction_onset >= self.particles.packing_limit {
            return Err(CaseError(format!(
                "model.friction_onset = {} must be below particles.packing_limit = {}: friction acts between them",
                value_text(m.friction_onset),
                value_text(self.particles.packing_limit)
            )));
        }
        if m.friction && !m.stress.uses_kinetic_theory() {
            return Err(CaseError(format!(
                "model.friction = true with model.stress = \"{}\": the frictional pressure is added to the KTGF solid pressure; MP-PIC keeps its own stress (use \"ktgf-pressure\" or \"ktgf-stress\", or model.friction = false)",
                m.stress.as_str()
            )));
        }
        let n = &self.numerics;
        physical(
            "numerics.dt_max",
            n.dt_max,
            "a smaller largest step only stalls the run",
        )?;
        in_range("numerics.cfl_gas", n.cfl_gas)?;
        in_range("numerics.cfl_parcel", n.cfl_parcel)?;
        in_range("numerics.cfl_stress", n.cfl_stress)?;
        in_range("numerics.viscous_number", n.viscous_number)?;
        in_range("numerics.cg_tolerance", n.cg_tolerance)?;
        in_range("numerics.packing_tolerance", n.packing_tolerance)?;
        in_range(
            "numerics.packing_repeat_velocity",
            n.packing_repeat_velocity,
        )?;
        if n.packing_repeats > MAX_PACKING_REPEATS {
            return Err(CaseError(format!(
                "numerics.packing_repeats = {} is above {MAX_PACKING_REPEATS} (each repeat is a packing solve and a scatter in the step that needs it)",
                n.packing_repeats
            )));
        }
        if !(1..=MAX_PROJECTION_PASSES).contains(&n.packing_projection_passes) {
            return Err(CaseError(format!(
                "numerics.packing_projection_passes = {} is outside 1 to {MAX_PROJECTION_PASSES} (each pass is a scatter of the parcels and a solve)",
                n.packing_projection_passes
            )));
        }
        // The face operator leaves the scatter's noise past εmax to the implicit correction; the
        // parcel operator holds εmax alone (the correction does not run beside it).
        if n.packing_projection
            && n.packing_projection_operator == crate::io::case::ProjectionOperator::Faces
            && n.packing != crate::io::case::Packing::Implicit
        {
            return Err(CaseError(
                "numerics.packing_projection = true with packing_projection_operator = \"faces\" needs numerics.packing = \"implicit\" (the implicit correction fixes what the scatter's noise leaves past εmax)".into(),
            ));
        }
        if n.packing_projection_operator == crate::io::case::ProjectionOperator::Parcels
            && !n.packing_projection
        {
            return Err(CaseError(
                "numerics.packing_projection_operator = \"parcels\" needs numerics.packing_projection = true (it is the projection's operator)".into(),
            ));
        }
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
        in_range("numerics.max_parcel_speed", n.max_parcel_speed)?;
        if n.max_parcel_speed < g.jet_velocity.max(g.inlet_velocity) {
            return Err(CaseError(format!(
                "numerics.max_parcel_speed = {} is below the fastest inflow ({} m/s)",
                n.max_parcel_speed,
                g.jet_velocity.max(g.inlet_velocity)
            )));
        }
        in_range(
            "numerics.stress_min_solids_fraction",
            n.stress_min_solids_fraction,
        )?;
        let o = &self.output;
        in_range("output.end_time", o.end_time)?;
        in_range("output.interval", o.interval)?;
        in_range("output.checkpoint_interval", o.checkpoint_interval)?;
        in_range("output.vtk_interval", o.vtk_interval)?;
        let st = &self.statistics;
        in_range("statistics.start", st.start)?;
        in_range("statistics.interval", st.interval)?;
        in_range("statistics.min_bubble_cells", st.min_bubble_cells as f64)?;
        in_range("statistics.min_bubble_diameter", st.min_bubble_diameter)?;
        if let Some(t) = st.bubble_threshold {
            in_range("statistics.bubble_threshold", t)?;
        }
        let mut names: Vec<&str> = Vec::new();
        for (k, probe) in self.probes.iter().enumerate() {
            self.validate_probe(k, probe)?;
            if names.contains(&probe.name.as_str()) {
                return Err(CaseError(format!(
                    "probe {} (`{}`) has the name of an earlier probe: names must be unique",
                    k + 1,
                    probe.name
                )));
            }
            names.push(&probe.name);
        }
        Ok(())
    }

    /// One `[[probe]]`: a file-safe name, a point or a line (not both), inside the domain.
    fn validate_probe(&self, k: usize, probe: &Probe) -> Result<(), CaseError> {
        let what = format!("probe {} (`{}`)", k + 1, probe.name);
        let safe = |c: char| c.is_ascii_alphanumeric() || c == '_' || c == '-' || c == '.';
        if probe.name.is_empty() || !probe.name.chars().all(safe) || probe.name.starts_with('.') {
            return Err(CaseError(format!(
                "{what}: name must be non-empty and use only letters, digits, '_', '-' and '.' (it names files)"
            )));
        }
        let ends = match (probe.at, probe.from, probe.to) {
            (Some(p), None, None) => {
                if probe.points.is_some() {
                    return Err(CaseError(format!(
                        "{what}: `points` is for a line (`from`, `to`), not a point (`at`)"
                    )));
                }
                vec![("at", p)]
            }
            (None, Some(a), Some(b)) => {
                let points = schema::bounds("probe.points");
                if let Some(n) = probe.points.filter(|&n| !points.contains(n as f64)) {
                    return Err(CaseError(format!(
                        "{what}: points = {n} is out of range: must be in {}",
                        points.count_text()
                    )));
                }
                if a == b {
                    return Err(CaseError(format!(
                        "{what}: from = to = [{}, {}]: a line needs two different ends",
                        a[0], a[1]
                    )));
                }
                vec![("from", a), ("to", b)]
            }
            _ => {
                return Err(CaseError(format!(
                    "{what}: give either `at = [x, y]` (a point) or both `from = [x, y]` and `to = [x, y]` (a line)"
                )))
            }
        };
        let (w, h) = (self.domain.width, self.domain.height);
        for (key, [x, y]) in ends {
            let inside =
                x.is_finite() && y.is_finite() && (0.0..=w).contains(&x) && (0.0..=h).contains(&y);
            if !inside {
                return Err(CaseError(format!(
                    "{what}: {key} = [{x}, {y}] is outside the domain [0, {w}] x [0, {h}] m"
                )));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::{bound_text, value_text};

    #[test]
    fn numbers_print_without_float_noise() {
        assert_eq!(bound_text(0.7 - 0.6), "0.1");
        assert_eq!(bound_text(0.09999999999999998), "0.1");
        assert_eq!(bound_text(1e6), "1000000");
        assert_eq!(bound_text(1e-7), "1e-7");
        assert_eq!(bound_text(25_000.0), "25000");
        assert_eq!(bound_text(1.0 / 3.0), "0.333333");
        assert_eq!(value_text(1e-300), "1e-300");
        assert_eq!(value_text(-1.0), "-1");
        // A value keeps every digit it has: 0.1000001 is not the bound 0.1.
        assert_eq!(value_text(0.1000001), "0.1000001");
        assert_eq!(value_text(0.0), "0");
    }
}
