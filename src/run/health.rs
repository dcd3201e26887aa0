//! Physical bands as run health (issue 30): a run can be numerically clean — finite, within its
//! packing bound, its time step healthy — and still not be a fluidized bed. With e → 1 the
//! KTGF bed of the reduced bubbling case blows a third of its mass out of a column whose inflow
//! (0.62 m/s) is an eighth of the particles' terminal velocity, its pressure drop negative, and
//! the run used to say "ok". Two quantities every run already records are held to bands that
//! follow from the case alone, at each output (both given with their reasons in
//! docs/cases.md, "Run health"):
//!
//! - the bed pressure drop Δp (distributor minus outlet) against the bed's weight per area of
//!   column W (buoyancy-corrected, `Case::bed_weight_pressure`), above the gas column's own
//!   hydrostatic head ρg g H: it must lie in
//!   [ρg g H − [`DP_BELOW_WEIGHT`] W − q, ρg g H + max((1 + [`DP_ABOVE_WEIGHT`]) W, E) + q],
//!   with q = ½ ρg u² the dynamic pressure of the fastest gas or particle speed of the case
//!   (inflow, jet, terminal velocity) and E the Ergun pressure drop of the whole bed packed at
//!   εmax at the mean inflow (the most drag the gas can put on it), after the start-up;
//! - the mass carried out of the column against what the inflow can carry: particles leave
//!   through a dilute freeboard, where they rise only if the gas outruns their terminal velocity
//!   u_t, at most at U − u_t and at most packed at εmax: a solids flux of at most
//!   G = ρp εmax max(0, U − u_t) (U the column's mean superficial inflow, jet included). Over
//!   the run the mass out may exceed G A t only by [`ELUTRIATION_ALLOWANCE`] of the bed.
//!
//! Leaving a band makes the run's status "unphysical" (the run continues); a bed that loses
//! more than the allowance within what its inflow can carry (U > u_t: blown out on purpose, as
//! the stress suite's 8 m/s bed) is "elutriating".

use crate::io::case::Case;
use crate::io::output::ProbeRow;
use crate::params::GRAVITY_F64;
use crate::record::Health;

/// Δp may fall this far (a fraction of W) below the gas column's head. With upward or no gas
/// flow the gas cannot pull the bed down, so a Δp below the gas head is a failed pressure field;
/// the margin covers pressure-solve noise and a bed settling onto a closed bottom (the shipped
/// settling column reaches −0.024 W, the fixed bed −0.008 W; the e = 0.999 bed −9.4 W).
pub const DP_BELOW_WEIGHT: f64 = 0.1;

/// Δp may rise this far (a fraction of W) above the gas head plus W, or up to the Ergun drop of
/// the packed bed where that is larger. A fluidized bed's gas carries its weight (Δp = W, Kunii
/// & Levenspiel, Fluidization Engineering, 2nd ed., ch. 3); more only while a packed bed is
/// broken up or a plug is lifted (an overshoot of 10–30 % of W; the shipped reduced bubbling
/// bed peaks at 1.15 W, the jet bed at 1.22 W). By momentum, Δp A is the gas's drag on the
/// solids (plus the gas's own small wall friction and acceleration), and no drag exceeds the
/// packed bed's at the same flow (Ergun, Chem. Eng. Prog. 48, 1952): a bed blown out by a fast
/// inflow is accelerated up to that (the reduced bubbling bed at 8 m/s: 4.5 W, Ergun 140 W).
pub const DP_ABOVE_WEIGHT: f64 = 1.0;

/// The Ergun pressure drop (Pa) of the case's whole bed packed at εmax, at superficial velocity
/// `u` (m/s).
pub fn ergun_packed_bed(case: &Case, u: f64) -> f64 {
    let (g, p, d) = (&case.gas, &case.particles, &case.domain);
    let solids = p.packing_limit;
    let voids = (1.0 - solids).max(1e-3);
    let height = case.bed_mass() / (p.density * solids * d.width * d.depth);
    let viscous = 150.0 * g.viscosity * u * solids * solids / (voids.powi(3) * p.diameter.powi(2));
    let inertial = 1.75 * g.density * u * u * solids / (voids.powi(3) * p.diameter);
    height * (viscous + inertial)
}

/// The share of the bed mass that may leave beyond what the inflow can carry. Below the
/// terminal velocity a bed loses nothing in steady operation (the Colakyan–Levenspiel
/// elutriation constant, K* = 0.011 ρp (1 − u_t/U)², is zero for U ≤ u_t); a bursting bubble
/// can throw a few particles past a short freeboard. The shipped beds lose none (0 of 20 000
/// parcels over 0.5 s on the reduced bubbling bed, 0 of 32 000 on the reduced jet bed); 1 %
/// is far above that and far below the 31 % in 0.1 s of the e = 0.999 bed.
pub const ELUTRIATION_ALLOWANCE: f64 = 0.01;

/// The bands of one case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bands {
    /// The bed's weight per area of column (Pa), W.
    pub weight: f64,
    /// The band of Δp (Pa).
    pub pressure_drop: (f64, f64),
    /// Outputs before this time (s) are the start-up: Δp is not held to its band there.
    pub start_up: f64,
    /// The initial bed mass (kg).
    pub bed_mass: f64,
    /// The column's mean superficial inflow U and the terminal velocity u_t (m/s).
    pub inflow: f64,
    pub terminal_velocity: f64,
    /// What the inflow can carry out of the column (kg/s): G × the column's cross-section.
    pub carrying_rate: f64,
}

impl Bands {
    /// The bands of `case`; `start_up` (s) as the run's (the packing tolerance's) start-up.
    pub fn of(case: &Case, start_up: f64) -> Bands {
        let (g, p, d) = (&case.gas, &case.particles, &case.domain);
        let weight = case.bed_weight_pressure();
        let ut = case.terminal_velocity();
        let jet = if g.jet_velocity > 0.0 {
            g.jet_width.min(d.width)
        } else {
            0.0
        };
        let inflow = (g.inlet_velocity * (d.width - jet) + g.jet_velocity * jet) / d.width;
        let head = g.density * GRAVITY_F64 * d.height;
        let fastest = g.inlet_velocity.max(g.jet_velocity).max(ut);
        let q = 0.5 * g.density * fastest * fastest;
        let area = d.width * d.depth;
        Bands {
            weight,
            pressure_drop: (
                head - DP_BELOW_WEIGHT * weight - q,
                head + ((1.0 + DP_ABOVE_WEIGHT) * weight).max(ergun_packed_bed(case, inflow)) + q,
            ),
            start_up,
            bed_mass: case.bed_mass(),
            inflow,
            terminal_velocity: ut,
            carrying_rate: p.density * p.packing_limit * (inflow - ut).max(0.0) * area,
        }
    }

    /// The mass (kg) that may have left the column by time `t` (s).
    pub fn elutriation_bound(&self, t: f64) -> f64 {
        ELUTRIATION_ALLOWANCE * self.bed_mass + self.carrying_rate * t
    }
}

/// Distance of `v` outside `[lo, hi]` (0 inside).
fn outside(v: f64, (lo, hi): (f64, f64)) -> f64 {
    if !v.is_finite() {
        f64::INFINITY
    } else {
        (lo - v).max(v - hi).max(0.0)
    }
}

/// A pressure in Pa, as few digits as tell it.
fn pa(v: f64) -> String {
    if v.abs() >= 100.0 {
        format!("{v:.0}")
    } else {
        format!("{v:.3}")
    }
}

impl Health {
    /// Hold one output to the bands; returns the lines to show now (the first time each band is
    /// left or the bed starts elutriating).
    pub fn note_output(&mut self, b: &Bands, row: &ProbeRow) -> Vec<String> {
        let mut lines = Vec::new();
        let t = row.time;
        if t > b.start_up {
            let dp = row.pressure_drop;
            let off = outside(dp, b.pressure_drop);
            if off > 0.0 {
                self.pressure_outside += 1;
                if self.pressure_first.is_none() {
                    self.pressure_first = Some((t, dp));
                    lines.push(format!(
                        "unphysical: pressure drop {} Pa at t = {t:.4} s, outside its band [{}, {}] Pa (the bed's weight per area of column is {} Pa); later outputs outside it are counted",
                        pa(dp),
                        pa(b.pressure_drop.0),
                        pa(b.pressure_drop.1),
                        pa(b.weight)
                    ));
                }
                let worse = self
                    .pressure_worst
                    .is_none_or(|(_, w)| off > outside(w, b.pressure_drop));
                if worse {
                    self.pressure_worst = Some((t, dp));
                }
            }
        }
        let out = row.elutriated_mass;
        let share = out / b.bed_mass.max(f64::MIN_POSITIVE);
        self.elutriated_share = share;
        if self.elutriation_exceeded.is_none() && out > b.elutriation_bound(t) {
            self.elutriation_exceeded = Some((t, share));
            lines.push(format!(
                "unphysical: {:.1} % of the bed's mass ({:.4} kg) had left the column by t = {t:.4} s; the inflow ({:.3} m/s, terminal velocity {:.3} m/s) can carry {:.4} kg by then ({:.0} % of the bed allowed beyond that)",
                100.0 * share,
                out,
                b.inflow,
                b.terminal_velocity,
                b.carrying_rate * t,
                100.0 * ELUTRIATION_ALLOWANCE
            ));
        } else if self.elutriating_from.is_none()
            && self.elutriation_exceeded.is_none()
            && out > ELUTRIATION_ALLOWANCE * b.bed_mass
        {
            self.elutriating_from = Some((t, share));
            lines.push(format!(
                "elutriating: {:.1} % of the bed's mass had left the column by t = {t:.4} s, carried out by an inflow ({:.3} m/s) above the terminal velocity ({:.3} m/s)",
                100.0 * share,
                b.inflow,
                b.terminal_velocity
            ));
        }
        lines
    }

    /// The status this health gives a finished run, if not "ok": "unphysical" where a band was
    /// left, "elutriating" where the inflow carried the bed out as it can.
    pub fn status(&self) -> Option<&'static str> {
        if self.pressure_outside > 0 || self.elutriation_exceeded.is_some() {
            Some("unphysical")
        } else if self.elutriating_from.is_some() {
            Some("elutriating")
        } else {
            None
        }
    }

    /// The run's closing lines about its health (none for a healthy run).
    pub fn lines(&self, b: &Bands) -> Vec<String> {
        let mut v = Vec::new();
        if let (Some((t0, dp0)), Some((tw, dpw))) = (self.pressure_first, self.pressure_worst) {
            v.push(format!(
                "unphysical: the pressure drop was outside its band [{}, {}] Pa at {} output{} after the start-up: first {} Pa at t = {t0:.4} s, farthest {} Pa at t = {tw:.4} s",
                pa(b.pressure_drop.0),
                pa(b.pressure_drop.1),
                self.pressure_outside,
                if self.pressure_outside == 1 { "" } else { "s" },
                pa(dp0),
                pa(dpw)
            ));
        }
        if let Some((t, share)) = self.elutriation_exceeded {
            v.push(format!(
                "unphysical: the bed was blown out of the column: {:.1} % of its mass out by t = {t:.4} s, {:.1} % by the end, more than its inflow ({:.3} m/s, terminal velocity {:.3} m/s) can carry",
                100.0 * share,
                100.0 * self.elutriated_share,
                b.inflow,
                b.terminal_velocity
            ));
        } else if let Some((t, share)) = self.elutriating_from {
            v.push(format!(
                "elutriating: {:.1} % of the bed's mass out by t = {t:.4} s, {:.1} % by the end (inflow {:.3} m/s above the terminal velocity {:.3} m/s)",
                100.0 * share,
                100.0 * self.elutriated_share,
                b.inflow,
                b.terminal_velocity
            ));
        }
        v
    }

    /// summary.json's `health` entry.
    pub fn summary(&self, b: &Bands) -> serde_json::Value {
        let at = |p: Option<(f64, f64)>, name: &str| {
            p.map(|(t, v)| serde_json::json!({ "time": t, name: v }))
        };
        serde_json::json!({
            "status": self.status().unwrap_or("ok"),
            "bed_weight_pressure": b.weight,
            "pressure_drop_band": [b.pressure_drop.0, b.pressure_drop.1],
            "start_up": b.start_up,
            "pressure_drop_outside_outputs": self.pressure_outside,
            "pressure_drop_first_outside": at(self.pressure_first, "pressure_drop"),
            "pressure_drop_farthest_outside": at(self.pressure_worst, "pressure_drop"),
            "inflow": b.inflow,
            "terminal_velocity": b.terminal_velocity,
            "carrying_rate": b.carrying_rate,
            "elutriation_allowance": ELUTRIATION_ALLOWANCE,
            "elutriated_share": self.elutriated_share,
            "elutriation_exceeded": at(self.elutriation_exceeded, "share"),
            "elutriating_from": at(self.elutriating_from, "share"),
            "lines": self.lines(b),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bands() -> Bands {
        Bands {
            weight: 1000.0,
            pressure_drop: (-110.0, 2010.0),
            start_up: 0.05,
            bed_mass: 2.0,
            inflow: 0.6,
            terminal_velocity: 5.0,
            carrying_rate: 0.0,
        }
    }

    fn row(time: f64, pressure_drop: f64, elutriated_mass: f64) -> ProbeRow {
        ProbeRow {
            time,
            pressure_drop,
            elutriated_mass,
            ..Default::default()
        }
    }

    #[test]
    fn a_bed_inside_its_bands_is_ok() {
        let (b, mut h) = (bands(), Health::default());
        // The start-up's Δp is not held to the band; 1 % of the bed out is allowed.
        assert!(h.note_output(&b, &row(0.02, -5000.0, 0.0)).is_empty());
        assert!(h.note_output(&b, &row(0.1, 1000.0, 0.02)).is_empty());
        assert!(h.note_output(&b, &row(0.2, 2009.0, 0.02)).is_empty());
        assert_eq!(h.status(), None);
        assert!(h.lines(&b).is_empty());
    }

    #[test]
    fn leaving_a_band_is_unphysical_with_quantity_time_and_value() {
        let (b, mut h) = (bands(), Health::default());
        let l = h.note_output(&b, &row(0.1, -908.0, 0.0));
        assert_eq!(l.len(), 1);
        assert!(
            l[0].contains("pressure drop -908 Pa at t = 0.1000 s") && l[0].contains("[-110, 2010]"),
            "{l:?}"
        );
        assert!(h.note_output(&b, &row(0.2, -2000.0, 0.0)).is_empty());
        assert_eq!(h.pressure_outside, 2);
        assert_eq!(h.pressure_worst, Some((0.2, -2000.0)));
        let l = h.note_output(&b, &row(0.3, 1000.0, 0.62));
        assert!(l[0].contains("31.0 % of the bed's mass"), "{l:?}");
        assert_eq!(h.status(), Some("unphysical"));
        let lines = h.lines(&b);
        assert_eq!(lines.len(), 2, "{lines:?}");
        assert!(lines[1].contains("blown out"), "{lines:?}");
    }

    #[test]
    fn a_bed_its_inflow_can_carry_out_is_elutriating() {
        let b = Bands {
            inflow: 8.0,
            carrying_rate: 50.0,
            ..bands()
        };
        let mut h = Health::default();
        let l = h.note_output(&b, &row(0.1, 500.0, 1.0));
        assert!(l[0].starts_with("elutriating: 50.0 %"), "{l:?}");
        assert!(h.note_output(&b, &row(0.2, 10.0, 2.0)).is_empty());
        assert_eq!(h.status(), Some("elutriating"));
        // Faster than even that inflow can carry: unphysical.
        let mut h = Health::default();
        h.note_output(&b, &row(0.01, 500.0, 1.0));
        assert_eq!(h.status(), Some("unphysical"));
    }
}
