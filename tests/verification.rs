//! Whole-run verification against analytic and published numbers (SPEC §7), on the CPU
//! reference backend. Each test runs a small case from `cases/` for a short simulated time.

use fluidbed::case::{schiller_naumann_terminal_velocity, Case};
use fluidbed::cpu::CpuBackend;
use fluidbed::output::ProbeRow;
use fluidbed::params::Params;
use fluidbed::probes;
use fluidbed::run::{simulate, RunRecord};
use fluidbed::solver::case_grid;
use fluidbed::state::{Fields, Parcels};

mod common;

fn case(name: &str, overrides: &[&str]) -> Case {
    common::shipped_case(name, overrides)
}

/// Run on the CPU backend, keeping every output's probes and the final state.
fn run(case: &Case) -> (RunRecord, Parcels, Fields, Vec<(ProbeRow, Fields)>) {
    let be = CpuBackend::new(Params::from_case(case, &case_grid(case)));
    let mut last = (Parcels::default(), Fields::default());
    let mut outputs = Vec::new();
    let rec = simulate(case, be, false, |_, row, p, f| {
        last = (p.clone(), f.clone());
        outputs.push((*row, f.clone()));
        Ok(())
    })
    .unwrap();
    assert!(rec.failure.is_none(), "run failed: {:?}", rec.failure);
    assert_conserved(case, &rec);
    (rec, last.0, last.1, outputs)
}

/// Parcel count and mass are exact: every parcel is either in the domain or counted as
/// elutriated, at every output.
fn assert_conserved(case: &Case, rec: &RunRecord) {
    let parcel_mass = case.bed_mass() / case.bed.parcels as f64;
    for p in &rec.probes {
        let lost = (p.elutriated_mass / parcel_mass).round() as u64;
        assert_eq!(
            p.parcels + lost,
            case.bed.parcels as u64,
            "parcels not conserved at t = {}",
            p.time
        );
        // mass = count × parcel mass on both sides: equal to round-off of one product.
        let total = p.mass + p.elutriated_mass;
        assert!(
            (total - case.bed_mass()).abs() <= 1e-12 * case.bed_mass(),
            "mass {total} vs {}",
            case.bed_mass()
        );
    }
}

#[test]
fn single_parcel_reaches_schiller_naumann_terminal_velocity() {
    let c = case("single_parcel.toml", &[]);
    let (_, parcels, _, _) = run(&c);
    let expected = schiller_naumann_terminal_velocity(
        c.particles.diameter,
        c.particles.density,
        c.gas.density,
        c.gas.viscosity,
    );
    // SPEC §7: 3.835 m/s; the closure-level solve must agree before the run is compared.
    assert!(
        (expected - 3.835).abs() < 0.005,
        "Schiller–Naumann solve gives {expected}"
    );
    let v = -parcels.vel[0][1] as f64;
    println!("settling speed {v:.4} m/s, Schiller–Naumann {expected:.4} m/s");
    // 1 %: after 2.5 s (≈ 6 relaxation times of v_t/g ≈ 0.39 s) the remaining approach
    // is below 0.1 %; the rest covers f32 arithmetic and the gas the parcel drags along.
    assert!(
        (v - expected).abs() < 0.01 * expected,
        "settling speed {v} m/s vs terminal {expected} m/s"
    );
    assert!(parcels.vel[0][0].abs() < 1e-3);
}

/// Ergun pressure gradient (Pa/m) at superficial velocity u and voidage eps_g.
fn ergun(c: &Case, u: f64, eps_g: f64) -> f64 {
    let (mu, rho, d) = (c.gas.viscosity, c.gas.density, c.particles.diameter);
    let ep = 1.0 - eps_g;
    150.0 * mu * u * ep * ep / (eps_g.powi(3) * d * d)
        + 1.75 * rho * u * u * ep / (eps_g.powi(3) * d)
}

#[test]
fn fixed_bed_pressure_gradient_follows_ergun() {
    let c = case("fixed_bed.toml", &["output.end_time=0.45"]);
    let (rec, _, f, _) = run(&c);
    let g = case_grid(&c);
    // The bed stays packed (below minimum fluidization): its top is near the seeded height.
    let top = rec.probes.last().unwrap().bed_height / 0.95;
    assert!(top < c.bed.height * 1.05, "bed rose to {top} m");
    // Fit dp/dy over the interior rows (20–70 % of the bed height: away from the distributor
    // row and from the CIC-smeared surface), and take the mean voidage of the same rows.
    let rows: Vec<usize> = (0..g.ny)
        .filter(|&j| {
            let y = (j as f64 + 0.5) * g.dy as f64;
            y > 0.2 * top && y < 0.7 * top
        })
        .collect();
    assert!(rows.len() >= 8, "too few interior rows: {}", rows.len());
    let xs: Vec<f64> = rows
        .iter()
        .map(|&j| (j as f64 + 0.5) * g.dy as f64)
        .collect();
    let ys: Vec<f64> = rows
        .iter()
        .map(|&j| probes::row_pressure(&g, &f, j))
        .collect();
    let n = xs.len() as f64;
    let (mx, my) = (xs.iter().sum::<f64>() / n, ys.iter().sum::<f64>() / n);
    let slope = xs
        .iter()
        .zip(&ys)
        .map(|(x, y)| (x - mx) * (y - my))
        .sum::<f64>()
        / xs.iter().map(|x| (x - mx).powi(2)).sum::<f64>();
    let eps_p = rows
        .iter()
        .map(|&j| probes::row_solids_fraction(&g, &f, j))
        .sum::<f64>()
        / n;
    let expected = ergun(&c, c.gas.inlet_velocity, 1.0 - eps_p);
    println!(
        "fixed bed: dp/dy {:.1} Pa/m, Ergun {expected:.1} Pa/m at eps_p {eps_p:.4}",
        -slope
    );
    // 5 % (issue 2): covers the voidage's sampling noise (Ergun moves 11 % per 1 % of εg at
    // εg = 0.4, and the rows' εp is an average of ~100 parcels per cell) and the f32 solve.
    assert!(
        (-slope - expected).abs() < 0.05 * expected,
        "dp/dy = {} Pa/m vs Ergun {expected} Pa/m at eps_p = {eps_p}",
        -slope
    );
}

#[test]
fn settling_column_packs_without_overpacking() {
    let c = case("settling_column.toml", &[]);
    let emax = c.particles.packing_limit;
    let (_, _, f, outputs) = run(&c);
    for (row, _) in &outputs {
        assert!(
            row.max_solids_fraction <= emax + 0.02,
            "t = {}: max solids fraction {}",
            row.time,
            row.max_solids_fraction
        );
    }
    let g = case_grid(&c);
    let prof: Vec<f64> = (0..g.ny)
        .map(|j| probes::row_solids_fraction(&g, &f, j))
        .collect();
    let peak = prof.iter().cloned().fold(0.0, f64::max);
    // The settled bed: rows above half the peak fraction; the surface is where the profile
    // crosses half the peak (the CIC kernel smears it over about one cell).
    let bed_rows: Vec<f64> = prof.iter().cloned().filter(|&e| e > 0.5 * peak).collect();
    let k = prof.iter().rposition(|&e| e > 0.5 * peak).unwrap();
    let above = prof.get(k + 1).cloned().unwrap_or(0.0);
    let t = (prof[k] - 0.5 * peak) / (prof[k] - above);
    let surface = (k as f64 + 0.5 + t) * g.dy as f64;
    // Mean fraction of the rows fully inside the bed (leave out the surface row).
    let interior = &bed_rows[..bed_rows.len() - 1];
    let mean = interior.iter().sum::<f64>() / interior.len() as f64;
    assert!(
        mean >= 0.9 * emax && mean <= emax + 0.02,
        "settled mean solids fraction {mean}"
    );
    let solid_volume_per_width = c.bed.solids_fraction * c.bed.height;
    let height_from_mass = solid_volume_per_width / mean;
    println!(
        "settled: mean eps_p {mean:.4}, surface {surface:.4} m, from mass {height_from_mass:.4} m"
    );
    // 5 % (issue 2): the surface position carries about a quarter cell of CIC smearing
    // (0.0013 m of 0.034 m).
    assert!(
        (surface - height_from_mass).abs() < 0.05 * height_from_mass,
        "surface {surface} m vs {height_from_mass} m from mass"
    );
}

#[test]
fn fluidized_bed_pressure_drop_carries_bed_weight() {
    // The freely bubbling bed at a reduced resolution (30 × 42 cells, 20 000 parcels).
    let c = case(
        "hernandez_bubbling.toml",
        &[
            "domain.nx=30",
            "domain.ny=42",
            "bed.parcels=20000",
            "output.end_time=1.6",
            "output.interval=0.02",
        ],
    );
    let (rec, _, _, _) = run(&c);
    // Average after the start-up (inflow ramp 0.2 s, first bubbles by ~0.4 s).
    let late: Vec<&ProbeRow> = rec.probes.iter().filter(|p| p.time >= 0.6).collect();
    let mean = late.iter().map(|p| p.pressure_drop).sum::<f64>() / late.len() as f64;
    let weight = c.bed_weight_pressure();
    println!(
        "bubbling: mean pressure drop {mean:.1} Pa over {} samples, bed weight {weight:.1} Pa",
        late.len()
    );
    // 5 % (issue 2): bubbling makes the instantaneous drop swing by ±5 %; averaged over 1 s
    // (50 samples) the mean is within about 1 %; the rest covers elutriation-free f32 error.
    assert!(
        (mean - weight).abs() < 0.05 * weight,
        "mean pressure drop {mean} Pa vs bed weight {weight} Pa"
    );
    // It is fluidized: the bed expanded above its settled height.
    let h = late.iter().map(|p| p.bed_height).sum::<f64>() / late.len() as f64;
    assert!(
        h > 0.95 * c.bed.height * 1.03,
        "bed did not expand: 95 % height {h} m"
    );
    for p in &late {
        assert!(
            p.max_solids_fraction <= c.particles.packing_limit + 0.02,
            "t = {}: {}",
            p.time,
            p.max_solids_fraction
        );
    }
}
