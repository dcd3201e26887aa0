//! Whole-run verification against analytic and published numbers (SPEC §7), written once and run
//! on every backend: `cpu::<test>` on the CPU reference backend, `gpu::<test>` on the GPU backend
//! (the default one, `--backend auto`). Each test is one generic function over a
//! [`BackendKind`] (the factory is tests/common/backends.rs); `verification_suite!` instantiates
//! all of them per backend. Each runs a small case from `cases/` for a short simulated time
//! through `fluidbed::run::simulate` (the path `fluidbed run` takes) or, for conservation, the
//! `Solver` step by step.
//!
//! Without a GPU adapter the `gpu::` tests print a skip line and pass, unless
//! FLUIDBED_REQUIRE_GPU=1, where they fail.
//!
//! Sizes: both copies run the same case at the same size, so each proves on the GPU exactly what
//! its CPU twin proves. On lavapipe (software Vulkan on CI's 2 cores) a GPU copy costs mostly the
//! per-step dispatches and read-backs: alone, the bubbling bed takes about 110 s, the three
//! packing-projection variants 65–82 s each, and the binary about 300 s with 2 test threads.
//! If a copy is ever reduced, say here what the smaller size still proves.

use common::backends::{make_backend, BackendKind};
use fluidbed::analysis::probes;
use fluidbed::init::seed_parcels;
use fluidbed::io::case::{schiller_naumann_terminal_velocity, Case};
use fluidbed::io::output::ProbeRow;
use fluidbed::params::Params;
use fluidbed::run::{probe_row, simulate, RunRecord};
use fluidbed::solver::{case_grid, Solver};
use fluidbed::state::{Fields, Parcels};
use std::time::Instant;

mod common;

/// Every whole-run test, instantiated for one backend as `<backend>::<test>`: each calls the
/// generic function of the same name below with the backend's [`BackendKind`] and its full test
/// name (for the skip line). The list is written once, so a new test runs on every backend.
macro_rules! verification_suite {
    ($backend:ident, $kind:ident) => {
        verification_suite!(
            @tests $backend,
            $kind,
            [
                terminal_velocity,
                fixed_bed_follows_ergun,
                bubbling_bed_carries_its_weight,
                settling_column_packs,
                conservation_with_elutriation,
                nearly_elastic_bed_stays_in_the_column,
                full_resolution_column_starts_up,
                fixed_bed_follows_ergun_with_the_packing_projection,
                settling_column_packs_with_the_packing_projection,
                bubbling_bed_carries_its_weight_with_the_packing_projection,
            ]
        );
    };
    (@tests $backend:ident, $kind:ident, [$($test:ident),* $(,)?]) => {
        mod $backend {
            $(
                #[test]
                fn $test() {
                    super::$test(
                        super::BackendKind::$kind,
                        concat!(stringify!($backend), "::", stringify!($test)),
                    );
                }
            )*
        }
    };
}

verification_suite!(cpu, Cpu);
verification_suite!(gpu, Gpu);

fn case(name: &str, overrides: &[&str]) -> Case {
    common::shipped_case(name, overrides)
}

/// What a whole run left: every output's probes (in `rec`) and the final state.
struct Outcome {
    rec: RunRecord,
    parcels: Parcels,
    fields: Fields,
}

/// Run `case` to its end on backend `kind` through `simulate`, keeping the final state; `None`
/// when the GPU test is skipped (no adapter). Asserts the run finished and conserved its parcels.
fn run(kind: BackendKind, case: &Case, name: &str) -> Option<Outcome> {
    let be = make_backend(kind, &Params::from_case(case, &case_grid(case)), name)?;
    let backend = be.name();
    let start = Instant::now();
    let mut last = (Parcels::default(), Fields::default());
    let rec = simulate(case, be, false, |_, _, p, f| {
        last = (p.clone(), f.clone());
        Ok(())
    })
    .unwrap_or_else(|e| panic!("{name}: {e}"));
    println!(
        "{name}: {} steps to t = {:.3} s in {:.1} s wall on {backend}",
        rec.steps,
        rec.simulated_time,
        start.elapsed().as_secs_f64()
    );
    assert!(
        rec.failure.is_none(),
        "{name}: run failed: {:?}",
        rec.failure
    );
    assert_conserved(case, &rec);
    Some(Outcome {
        rec,
        parcels: last.0,
        fields: last.1,
    })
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

fn terminal_velocity(kind: BackendKind, name: &str) {
    let c = case("single_parcel.toml", &[]);
    let Some(out) = run(kind, &c, name) else {
        return;
    };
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
    let v = -out.parcels.vel[0][1] as f64;
    println!("settling speed {v:.4} m/s, Schiller–Naumann {expected:.4} m/s");
    // 1 %: after 2.5 s (≈ 6 relaxation times of v_t/g ≈ 0.39 s) the remaining approach
    // is below 0.1 %; the rest covers f32 arithmetic and the gas the parcel drags along.
    assert!(
        (v - expected).abs() < 0.01 * expected,
        "settling speed {v} m/s vs terminal {expected} m/s"
    );
    assert!(out.parcels.vel[0][0].abs() < 1e-3);
}

/// Ergun pressure gradient (Pa/m) at superficial velocity u and voidage eps_g.
fn ergun(c: &Case, u: f64, eps_g: f64) -> f64 {
    let (mu, rho, d) = (c.gas.viscosity, c.gas.density, c.particles.diameter);
    let ep = 1.0 - eps_g;
    150.0 * mu * u * ep * ep / (eps_g.powi(3) * d * d)
        + 1.75 * rho * u * u * ep / (eps_g.powi(3) * d)
}

fn fixed_bed_follows_ergun(kind: BackendKind, name: &str) {
    assert_fixed_bed_follows_ergun(kind, name, &[]);
}

/// The fixed bed held at εmax by the velocity projection alone (implicit packing, no limiter
/// below εmax): the gas must see the same packed bed. The face approach-speed
/// limit tried before gave 4 860 against Ergun's 6 263 Pa/m here (docs/decisions/0002).
fn fixed_bed_follows_ergun_with_the_packing_projection(kind: BackendKind, name: &str) {
    assert_fixed_bed_follows_ergun(
        kind,
        name,
        &[
            "numerics.packing=implicit",
            "model.limiter_threshold=1",
            "numerics.packing_projection=true",
        ],
    );
}

fn assert_fixed_bed_follows_ergun(kind: BackendKind, name: &str, extra: &[&str]) {
    let mut sets = vec!["output.end_time=0.45"];
    sets.extend_from_slice(extra);
    let c = case("fixed_bed.toml", &sets);
    let Some(Outcome { rec, fields: f, .. }) = run(kind, &c, name) else {
        return;
    };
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

fn settling_column_packs(kind: BackendKind, name: &str) {
    assert_settling_column_packs(kind, name, &[]);
}

/// The settling column packed by the velocity projection alone (implicit packing, no limiter
/// below εmax). With the guard at εmax and the explicit limiter it overpacked
/// to 0.630 (docs/decisions/0002, variant 1).
fn settling_column_packs_with_the_packing_projection(kind: BackendKind, name: &str) {
    assert_settling_column_packs(
        kind,
        name,
        &[
            "numerics.packing=implicit",
            "model.limiter_threshold=1",
            "numerics.packing_projection=true",
        ],
    );
}

fn assert_settling_column_packs(kind: BackendKind, name: &str, extra: &[&str]) {
    let c = case("settling_column.toml", extra);
    let emax = c.particles.packing_limit;
    let Some(Outcome { rec, fields: f, .. }) = run(kind, &c, name) else {
        return;
    };
    for row in &rec.probes {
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

fn bubbling_bed_carries_its_weight(kind: BackendKind, name: &str) {
    assert_bubbling_bed_carries_its_weight(kind, name, &[]);
}

/// The guard at εmax as SPEC §2.4 asks for the KTGF models: no limiter below εmax
/// (`model.limiter_threshold = 1`) and the velocity projection, so the KTGF
/// p_p carries the emulsion; the bed must still carry its weight and stay below εmax + 0.02.
fn bubbling_bed_carries_its_weight_with_the_packing_projection(kind: BackendKind, name: &str) {
    assert_bubbling_bed_carries_its_weight(
        kind,
        name,
        &[
            "model.limiter_threshold=1",
            "numerics.packing_projection=true",
            "numerics.packing_projection_operator=faces",
        ],
    );
}

fn assert_bubbling_bed_carries_its_weight(kind: BackendKind, name: &str, extra: &[&str]) {
    // The freely bubbling bed at a reduced resolution (30 × 42 cells, 20 000 parcels).
    let mut sets = vec!["output.end_time=1.6", "output.interval=0.02"];
    sets.extend_from_slice(extra);
    let c = common::reduced_bubbling_bed(&sets);
    let Some(Outcome { rec, .. }) = run(kind, &c, name) else {
        return;
    };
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

/// e = 0.999, both KTGF models, the reduced bubbling bed: with almost no collisional
/// dissipation the algebraic Θ must still stay physical (SPEC §2.4). Without the compression
/// bound (`closures::bounded_granular_temperature`) Θ ran to its 1 m²/s² cap in dense cells
/// and the bed blew out: 31 % of its mass gone and Δp −908 Pa at 0.1 s (issue 27).
fn nearly_elastic_bed_stays_in_the_column(kind: BackendKind, name: &str) {
    for model in ["ktgf-pressure", "ktgf-stress"] {
        let stress = format!("model.stress={model}");
        let c = common::reduced_bubbling_bed(&[
            "particles.restitution=0.999",
            &stress,
            "output.end_time=0.35",
            "output.interval=0.01",
        ]);
        let Some(Outcome { rec, .. }) = run(kind, &c, name) else {
            return;
        };
        // The 0.62 m/s inflow is an eighth of the 5 m/s terminal velocity: nothing may leave.
        let last = rec.probes.last().unwrap();
        assert_eq!(last.parcels, c.bed.parcels as u64, "{model}: parcels left");
        assert_eq!(last.elutriated_mass, 0.0, "{model}: mass elutriated");
        // After the 0.2 s inflow ramp: Δp swings ±20 % as the first bubbles form (0.2–0.35 s
        // at e = 0.9 too); its mean over 15 samples is within 10 % of the weight.
        let late: Vec<&ProbeRow> = rec.probes.iter().filter(|p| p.time >= 0.2).collect();
        let mean = late.iter().map(|p| p.pressure_drop).sum::<f64>() / late.len() as f64;
        let weight = c.bed_weight_pressure();
        println!(
            "{model}: mean Δp {mean:.1} Pa over {} samples, weight {weight:.1} Pa",
            late.len()
        );
        assert!(
            (mean - weight).abs() < 0.1 * weight,
            "{model}: mean pressure drop {mean} Pa vs bed weight {weight} Pa"
        );
        for p in &rec.probes {
            assert!(
                p.max_solids_fraction <= c.particles.packing_limit + 0.02,
                "{model}: t = {}: {}",
                p.time,
                p.max_solids_fraction
            );
        }
    }
}

/// The start-up of the shipped bubbling bed at its own resolution (5.6 × 5 mm cells), in a
/// 0.1 m wide slice of it (18 × 140 cells, 50 000 parcels: the full bed's parcels per cell), with
/// `ktgf-pressure` at e = 0.9 and 0.99. The seeded bed (εp 0.58) settles to εmax under the
/// projection while the inflow ramps in; each compaction front meets g0 at its cap. Without the
/// impulse bound on Θ (`closures::collisional_impulse_bound`, docs/decisions/0023) Δt collapsed
/// from 7e-4 to 3e-5 s by 0.03 s, Δp went to −160 kPa and a fifth of the bed left the column
/// by 0.1 s; the full bed did the same (issue 27).
fn full_resolution_column_starts_up(kind: BackendKind, name: &str) {
    for e in ["0.9", "0.99"] {
        let restitution = format!("particles.restitution={e}");
        let mut c = common::shipped_case(
            "hernandez_bubbling.toml",
            &[
                "model.stress=ktgf-pressure",
                &restitution,
                "output.end_time=0.1",
                "output.interval=0.01",
            ],
        );
        // The slice; its probe lines would cross the 0.5 m bed's width.
        (c.domain.width, c.domain.nx, c.bed.parcels) = (0.1, 18, 50_000);
        c.probes.clear();
        c.validate().unwrap();
        let Some(Outcome { rec, .. }) = run(kind, &c, name) else {
            return;
        };
        // The 0.62 m/s inflow (here still ramping) is an eighth of the terminal velocity.
        let last = rec.probes.last().unwrap();
        assert_eq!(last.parcels, c.bed.parcels as u64, "e {e}: parcels left");
        assert_eq!(last.elutriated_mass, 0.0, "e {e}: mass elutriated");
        // The gas carries a growing share of the weight as the inflow ramps up (Δp 3.5 kPa of
        // 4.3 kPa at 0.1 s): the drop is never negative and never more than the weight plus
        // the 35 % overshoot a packed bed shows as it first lifts (5.7 kPa on the full bed).
        let weight = c.bed_weight_pressure();
        for p in &rec.probes {
            assert!(
                p.pressure_drop >= 0.0 && p.pressure_drop <= 1.5 * weight,
                "e {e}: t = {}: Δp {} Pa, bed weight {weight} Pa",
                p.time,
                p.pressure_drop
            );
            assert!(
                p.max_solids_fraction <= c.particles.packing_limit + 0.02,
                "e {e}: t = {}: εp {}",
                p.time,
                p.max_solids_fraction
            );
        }
        // A settling bed needs no tiny steps: the collapse took 1 200 steps to 0.05 s.
        let steps_at_dt_max = (c.output.end_time / c.numerics.dt_max).ceil() as u64;
        assert!(
            rec.steps <= 2 * steps_at_dt_max,
            "e {e}: {} steps, {steps_at_dt_max} at dt_max",
            rec.steps
        );
    }
}

/// Conservation where parcels really leave: a dilute cloud (500 parcels, εp = 0.01, 0.15–0.25 m)
/// in the settling column (0.3 m tall) under an inflow of 8 m/s, twice the particles' terminal
/// velocity (3.835 m/s), so the cloud is carried up and out through the outlet during the run.
/// At every output (every 0.01 s), stepping the `Solver` directly:
/// - the probe row `simulate` would write (`probe_row`) counts every parcel exactly once: in the
///   domain or elutriated, and its mass and elutriated mass add up to the bed mass;
/// - the elutriated count equals the sum of the backend's per-step removal counts (the GPU's
///   folded atomic counter, independent of the alive flags the probes count);
/// - the parcels counted in the domain are inside it, the elutriated ones above the outlet
///   (nothing is lost through a wall or the distributor, nothing comes back);
/// - the solids mass the scatter puts on the grid, Σ εp V ρp, is the mass of the parcels it
///   scattered (those in the domain plus those the last step removed).
///
/// And some, but not all, parcels have left by the end, over several outputs.
fn conservation_with_elutriation(kind: BackendKind, name: &str) {
    let c = case(
        "settling_column.toml",
        &[
            "gas.inlet_velocity=8.0",
            "gas.inflow_ramp_time=0.05",
            "bed.bottom=0.15",
            "bed.height=0.1",
            "bed.solids_fraction=0.01",
            "bed.parcels=500",
            "output.end_time=0.2",
            "output.interval=0.01",
        ],
    );
    let vt = c.terminal_velocity();
    assert!(
        c.gas.inlet_velocity > 1.2 * vt,
        "inflow {} m/s must exceed the terminal velocity {vt} m/s",
        c.gas.inlet_velocity
    );
    // Parcels leaving at the gas speed must not be capped below it (they would stall).
    assert!(c.numerics.max_parcel_speed > c.gas.inlet_velocity);
    let g = case_grid(&c);
    let params = Params::from_case(&c, &g);
    let Some(be) = make_backend(kind, &params, name) else {
        return;
    };
    let start = Instant::now();
    let n = c.bed.parcels as u64;
    let parcel_mass = c.bed_mass() / n as f64;
    let (w, h) = (g.width(), g.height());
    let mut s = Solver::new(&c, be, &seed_parcels(&c)).unwrap();
    let (mut parcels, mut fields) = (Parcels::default(), Fields::default());
    let mut next_out = 0.0f64;
    let mut last_dt = 0.0f64;
    let mut removed_last_step = 0u64;
    let mut elutriated_by_output = Vec::new();
    loop {
        if s.time >= next_out - 1e-12 || s.time >= c.output.end_time {
            s.download(&mut parcels, &mut fields).unwrap();
            let row = probe_row(
                &c,
                &fields,
                &parcels,
                s.time,
                last_dt,
                Default::default(),
                0,
            );
            let t = s.time;
            assert_eq!(parcels.len() as u64, n, "t = {t}: parcel array length");
            let lost = (row.elutriated_mass / parcel_mass).round() as u64;
            assert_eq!(row.parcels + lost, n, "t = {t}: parcels not conserved");
            assert_eq!(
                lost, s.parcels_removed,
                "t = {t}: elutriated count vs the backend's per-step removal counts"
            );
            let total = row.mass + row.elutriated_mass;
            // mass = count × parcel mass on both sides: equal to round-off of one product.
            assert!(
                (total - c.bed_mass()).abs() <= 1e-12 * c.bed_mass(),
                "t = {t}: mass {total} vs {}",
                c.bed_mass()
            );
            for k in 0..parcels.len() {
                let [x, y] = parcels.pos[k];
                if parcels.alive[k] != 0 {
                    assert!(
                        (0.0..=w).contains(&x) && (0.0..h).contains(&y),
                        "t = {t}: parcel {k} in the domain at ({x}, {y})"
                    );
                } else {
                    assert!(y >= h, "t = {t}: parcel {k} removed at ({x}, {y})");
                }
            }
            // The grid's εp is this step's scatter, before the gather moved the parcels: it
            // holds the parcels in the domain plus those the step removed. Per parcel the
            // fixed-point CIC weights round by at most 2 counts of the ~4e6 a parcel carries
            // (5e-7), and εp is f32 (6e-8 per cell): 1e-5 bounds both with room, and is 1/200
            // of one parcel's mass, so a parcel missing or counted twice fails.
            let on_grid = fields
                .solids_fraction
                .iter()
                .map(|&e| e as f64)
                .sum::<f64>()
                * g.cell_volume() as f64
                * c.particles.density;
            let scattered = row.mass + removed_last_step as f64 * parcel_mass;
            assert!(
                (on_grid - scattered).abs() <= 1e-5 * c.bed_mass(),
                "t = {t}: solids mass on the grid {on_grid} kg vs {scattered} kg scattered \
                 ({} in the domain, {removed_last_step} removed by the last step)",
                row.parcels
            );
            if let Some(&prev) = elutriated_by_output.last() {
                assert!(lost >= prev, "t = {t}: parcels came back ({prev} → {lost})");
            }
            elutriated_by_output.push(lost);
            next_out += c.output.interval;
            if s.time >= c.output.end_time {
                break;
            }
        }
        let r = s.step().unwrap();
        last_dt = r.dt as f64;
        removed_last_step = r.stats.parcels_removed as u64;
        assert_eq!(r.stats.non_finite, 0, "t = {}: non-finite value", s.time);
    }
    let last = *elutriated_by_output.last().unwrap();
    let rising = elutriated_by_output
        .windows(2)
        .filter(|p| p[1] > p[0])
        .count();
    println!(
        "{name}: {} steps to t = {:.3} s in {:.1} s wall; elutriated by output: {elutriated_by_output:?}",
        s.steps,
        s.time,
        start.elapsed().as_secs_f64()
    );
    assert!(
        last > 0 && last < n,
        "{last} of {n} parcels left: the test needs some to leave and some to stay"
    );
    assert!(
        rising >= 3,
        "parcels left at only {rising} outputs: {elutriated_by_output:?}"
    );
}
