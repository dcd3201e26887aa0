//! Derived quantities for `fluidbed check`: the correlations (Wen–Yu Umf, Schiller–Naumann
//! terminal velocity) and the report that sets them beside the case's inflow and grid, so a
//! case can be judged before it runs.

use super::{Case, Convection, Preconditioner};
use crate::params::GRAVITY_F64;

/// Minimum-fluidization velocity (m/s) from the Wen–Yu correlation:
/// Ar = ρg (ρp − ρg) g d³ / μ², Re_mf = √(33.7² + 0.0408 Ar) − 33.7, Umf = Re_mf μ / (ρg d).
/// Arguments in SI: particle diameter, particle density, gas density, gas viscosity.
pub fn wen_yu_minimum_fluidization_velocity(
    diameter: f64,
    particle_density: f64,
    gas_density: f64,
    gas_viscosity: f64,
) -> f64 {
    let ar = gas_density * (particle_density - gas_density) * GRAVITY_F64 * diameter.powi(3)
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
        (particle_density - gas_density) * GRAVITY_F64 * std::f64::consts::PI * diameter.powi(3)
            / 6.0;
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
        (particle_density - gas_density) * GRAVITY_F64 * diameter.powi(2) / (18.0 * gas_viscosity),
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

/// Beds seeded at least this dense are what [`Case::untested_settings`] judges: a lone
/// particle or a dilute suspension (the terminal-velocity, elutriation and settling tests) is
/// tested at other parcel counts, cell sizes and Δt, where no packing or solid stress acts.
pub const DENSE_BED_SOLIDS_FRACTION: f64 = 0.3;

/// Mean parcels per bed cell the dense beds of the tests cover: tests/ and cases/ seed 25
/// (tests/progress.rs, restart.rs, run_outputs.rs) to 100 (`fixed_bed.toml`, Ergun), and the
/// stress suite's `parcels-200-per-cell` completes with every stress model (docs/stability.md).
pub const TESTED_PARCELS_PER_BED_CELL: (f64, f64) = (25.0, 200.0);

/// Cell size over particle diameter the tests cover: the stress suite's `cells-2-diameters`
/// and `cells-50-diameters` (docs/stability.md; at 2 `ktgf-pressure` steps at ~5e-5 s), the
/// verification cases and shipped beds 7.1 (`hernandez_bubbling.toml`'s dy) to 24 (the reduced
/// bubbling bed).
pub const TESTED_CELL_TO_DIAMETER: (f64, f64) = (2.0, 50.0);

/// The largest `numerics.dt_max` the verification of dense beds runs (s): the shipped bubbling
/// bed's, with implicit packing, which the tests on the reduced shipped bed and the whole
/// stress suite run with every model (the suite's `dt-max-1e-3` completes 0.3 s, no longer);
/// the schema's default (explicit packing) is 2e-4 s.
pub const TESTED_DT_MAX: f64 = 7e-4;

impl Case {
    /// Mean parcels per cell of the initial bed (fractional rows count): the statistical-weight
    /// check of SPEC §9.
    pub fn parcels_per_bed_cell(&self) -> f64 {
        let d = &self.domain;
        let bed_cells = d.nx as f64 * self.bed.height / (d.height / d.ny as f64);
        self.bed.parcels as f64 / bed_cells
    }

    /// One line for each setting outside what the tests cover (the setting, its value, the
    /// tested range): `check` prints them as warnings. Only dense beds are judged
    /// ([`DENSE_BED_SOLIDS_FRACTION`]).
    pub fn untested_settings(&self) -> Vec<String> {
        let mut out = Vec::new();
        if self.bed.solids_fraction < DENSE_BED_SOLIDS_FRACTION {
            return out;
        }
        let ppc = self.parcels_per_bed_cell();
        let (lo, hi) = TESTED_PARCELS_PER_BED_CELL;
        if !(lo..=hi).contains(&ppc) {
            out.push(format!(
                "bed.parcels = {} is {} parcels per bed cell, outside the tested {lo}-{hi}",
                self.bed.parcels,
                sig4(ppc)
            ));
        }
        let d = &self.domain;
        let (dx, dy) = (d.width / d.nx as f64, d.height / d.ny as f64);
        let dp = self.particles.diameter;
        let (small, large) = (dx.min(dy) / dp, dx.max(dy) / dp);
        let (lo, hi) = TESTED_CELL_TO_DIAMETER;
        if small < lo || large > hi {
            let ratio = if small < lo { small } else { large };
            out.push(format!(
                "cell size / particles.diameter = {} (dx {} m, dy {} m, diameter {} m), outside the tested {lo}-{hi}",
                sig4(ratio),
                sig4(dx),
                sig4(dy),
                sig4(dp)
            ));
        }
        if self.numerics.dt_max > TESTED_DT_MAX {
            out.push(format!(
                "numerics.dt_max = {:e} s, above the tested {TESTED_DT_MAX:e} s",
                self.numerics.dt_max
            ));
        }
        out
    }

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
        let parcels_per_bed_cell = self.parcels_per_bed_cell();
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
                    "{} m/s over {} m at x = {} m (jet / Umf {}), opening at {} s over {} s",
                    sig4(g.jet_velocity),
                    sig4(g.jet_width),
                    sig4(self.jet_center()),
                    sig4(g.jet_velocity / umf),
                    sig4(g.jet_start_time),
                    sig4(g.jet_ramp_time())
                ),
            ));
        }
        lines.push((
            "stress model".into(),
            self.model.stress.as_str().to_string(),
        ));
        let guard = if self.model.stress == crate::io::case::StressModel::Mppic {
            "the MP-PIC stress".to_string()
        } else if self.model.limiter_threshold >= 1.0 && self.numerics.packing_projection {
            let operator = match self.numerics.packing_projection_operator {
                crate::io::case::ProjectionOperator::Faces => "face",
                crate::io::case::ProjectionOperator::Parcels => "parcel",
            };
            format!("the projection at εmax, {operator} operator")
        } else {
            format!(
                "limiter above {}",
                sig4(self.model.limiter_threshold * self.particles.packing_limit)
            )
        };
        lines.push((
            "packing limit".into(),
            format!("{} ({guard})", sig4(self.particles.packing_limit)),
        ));
        lines.push((
            "gas convection".into(),
            match self.numerics.convection {
                Convection::Upwind => "first-order upwind".into(),
                Convection::VanLeer => "second-order TVD (van Leer limiter)".into(),
            },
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

        let st = &self.statistics;
        let (min_cells, min_diameter) = self.smallest_bubble();
        lines.push((
            "statistics".into(),
            format!(
                "every {} s from {} s, bubble threshold {}, bubbles of at least {} cells ({} m equivalent diameter on this grid){}",
                sig4(st.interval),
                sig4(st.start),
                st.bubble_threshold
                    .map_or("mean of extremes".to_string(), sig4),
                min_cells,
                sig4(min_diameter),
                if st.start >= self.output.end_time {
                    " (starts at or after output.end_time: no samples)"
                } else {
                    ""
                }
            ),
        ));
        for p in &self.probes {
            let kind = match p.at {
                Some([x, y]) => format!("point at ({}, {}) m", sig4(x), sig4(y)),
                None => format!("line of {} points", p.points.unwrap_or(50)),
            };
            lines.push(("probe".into(), format!("{}: {kind}", p.name)));
        }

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
    use super::super::test_support::{base_text, load};
    use super::*;

    const AIR: (f64, f64) = (1.225, 1.7894e-5);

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
        let weight = (rp - rg) * GRAVITY_F64 * std::f64::consts::PI * d.powi(3) / 6.0;
        assert!((drag / weight - 1.0).abs() < 1e-9);
        assert_eq!(
            schiller_naumann_terminal_velocity(1e-3, 1.0, 1.225, AIR.1),
            0.0
        );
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

    /// The base case (40 parcels per bed cell, cells of 20 diameters, dt_max 2e-4 s) is inside
    /// every tested range; each setting moved outside gives its one line, and a dilute
    /// suspension is not judged.
    #[test]
    fn settings_outside_the_tested_ranges_are_named() {
        assert_eq!(
            load(base_text(), &[]).unwrap().untested_settings(),
            Vec::<String>::new()
        );
        let one = |set: &[&str]| {
            let w = load(base_text(), set).unwrap().untested_settings();
            assert_eq!(w.len(), 1, "{set:?}: {w:?}");
            w[0].clone()
        };
        // 500 parcels on the 10 x 5 bed cells: 10 per cell.
        assert_eq!(
            one(&["bed.parcels=500"]),
            "bed.parcels = 500 is 10.00 parcels per bed cell, outside the tested 25-200"
        );
        // 10 mm cells of 0.1 mm particles: 100 diameters.
        let w = one(&["particles.diameter=1e-4", "bed.parcels=2000"]);
        assert!(
            w.starts_with("cell size / particles.diameter = 100.0 (dx 0.01000 m"),
            "{w}"
        );
        assert!(w.ends_with("outside the tested 2-50"), "{w}");
        assert_eq!(
            one(&["numerics.dt_max=8e-4"]),
            "numerics.dt_max = 8e-4 s, above the tested 7e-4 s"
        );
        let dilute = load(
            base_text(),
            &["bed.solids_fraction=0.01", "bed.parcels=100"],
        )
        .unwrap();
        assert!(dilute.untested_settings().is_empty());
    }
}
