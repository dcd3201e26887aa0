//! `fluidbed bench stability` (issue 12): every stress model through the stress scenarios of
//! [`scenarios`], each run in-process with [`crate::run::simulate`], and what each run shows —
//! its outcome, the peak cell solids fraction at the outputs, the mass checks, Δt and wall time.
//! [`table`] writes the CSV and the Markdown table.

mod recorder;
pub mod scenarios;
pub mod table;

pub use recorder::{Recorded, Tally};
pub use scenarios::{Base, Scenario, MODELS};

use crate::analysis::probes;
use crate::io::case::Case;
use crate::params::PACKING_TOLERANCE;
use crate::run::{create_backend, simulate, BackendChoice};
use crate::state::{Fields, Parcels};
use crate::{Error, Result};
use std::path::PathBuf;
use std::time::Instant;

/// Time between the outputs at which a run's fields are checked (s): 30 looks in the 0.3 s the
/// suite runs by default, fine enough to catch a transient over-packing of a few 10 ms.
pub const OUTPUT_INTERVAL: f64 = 0.01;

/// How a run ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Outcome {
    /// Reached its end time, or the moment its last parcel left the column.
    Completed,
    /// Stopped midway: NaN, a cell past εmax + 0.1, a collapsed Δt or an error after the first
    /// step (the reason).
    Diverged(String),
    /// Refused before its first step, with the one line it gave (a case value outside what the
    /// code accepts): a valid outcome, distinct from a divergence.
    Refused(String),
}

impl Outcome {
    /// `completed`, `diverged` or `refused`.
    pub fn label(&self) -> &'static str {
        match self {
            Outcome::Completed => "completed",
            Outcome::Diverged(_) => "diverged",
            Outcome::Refused(_) => "refused",
        }
    }
    /// The reason of a divergence or refusal ("" for a completed run).
    pub fn reason(&self) -> &str {
        match self {
            Outcome::Completed => "",
            Outcome::Diverged(r) | Outcome::Refused(r) => r,
        }
    }
}

/// What one run of one scenario with one model showed. Quantities NaN where the run gave none
/// (a refused run; a mass error with no parcels left).
#[derive(Clone, Debug)]
pub struct RunResult {
    pub scenario: String,
    pub model: String,
    /// The case file the overrides apply to.
    pub case_file: PathBuf,
    /// Every `--set` of the run, in order (the reduction, the scenario, the model, the end time
    /// and output interval).
    pub overrides: Vec<String>,
    pub outcome: Outcome,
    /// εmax of the case.
    pub packing_limit: f64,
    /// The largest cell solids fraction at any output (the start included).
    pub peak_solids_fraction: f64,
    /// Outputs with a cell above εmax + [`PACKING_TOLERANCE`].
    pub overpacked_outputs: usize,
    /// The largest cell solids fraction after any step's scatter (the run loop's reduction).
    pub peak_step_solids_fraction: f64,
    /// The worst over the outputs of |Σ εp V ρp − alive parcels' mass| / alive parcels' mass
    /// (outputs with parcels left). The grid's εp is one step behind: it also holds the parcels
    /// the last step removed through the outlet.
    pub grid_mass_error: f64,
    /// The same against the parcels the grid's εp was scattered from: the alive ones and those
    /// the last step removed (the scatter's own conservation).
    pub grid_mass_error_scattered: f64,
    /// The worst over the outputs of |parcels' mass + mass removed through the outlet − start
    /// mass| / start mass.
    pub parcel_mass_error: f64,
    /// Smallest and median Δt over every step (s).
    pub dt_min: f64,
    pub dt_median: f64,
    pub steps: u64,
    /// Simulated time reached (s) and asked for.
    pub simulated_time: f64,
    pub end_time: f64,
    /// Wall time of the run (s), set-up included.
    pub wall_time: f64,
    /// When the last parcel left through the outlet (s), if it did.
    pub emptied_at: Option<f64>,
    /// The largest and the median parcel speed at the last output (m/s).
    pub max_parcel_speed: f64,
    pub median_parcel_speed: f64,
    /// Bed height (95 % of the solids below) at the last output minus at the start (m).
    pub bed_height_change: f64,
    /// How far the parcels moved from the start to the last output (m): the largest and the
    /// 99th percentile of |x − x₀| over the parcels alive at both. Only where the run keeps each
    /// parcel at its index (`numerics.sort_interval = 0`, the `no-inflow` scenario); NaN else.
    pub max_parcel_displacement: f64,
    pub p99_parcel_displacement: f64,
    /// The same over the run's last [`scenarios::STILL_WINDOW`] seconds (from the first output
    /// at or after `end_time − STILL_WINDOW` to the last): how still the bed is once it has
    /// settled. NaN where displacements are not tracked or the run is shorter than the window.
    pub max_window_displacement: f64,
    pub p99_window_displacement: f64,
}

impl RunResult {
    /// Any output had a cell above εmax + [`PACKING_TOLERANCE`].
    pub fn overpacked(&self) -> bool {
        self.overpacked_outputs > 0
    }
    /// The command that repeats this run with `fluidbed run` on the CPU backend.
    pub fn command(&self) -> String {
        let sets: Vec<String> = self
            .overrides
            .iter()
            .map(|s| format!("--set {s}"))
            .collect();
        format!(
            "fluidbed run {} --backend cpu {}",
            self.case_file.display(),
            sets.join(" ")
        )
    }
}

/// What the suite runs and on what.
#[derive(Clone, Debug)]
pub struct SuiteOptions {
    /// Where the shipped cases come from (the binary's copies, or `--cases DIR`).
    pub cases: crate::io::case::CaseSet,
    pub backend: BackendChoice,
    /// Simulated time of every run (s); `None`: each scenario's own ([`Scenario::end_time`]).
    pub end_time: Option<f64>,
    /// Runs at a time (each uses one thread on the CPU backend).
    pub jobs: usize,
    /// Scenario names to run (empty: all).
    pub scenarios: Vec<String>,
    /// Stress models to run (empty: all three).
    pub models: Vec<String>,
    /// One line per finished run on stderr.
    pub progress: bool,
    /// `--set` overrides applied to every run after the scenario's own (e.g.
    /// `numerics.packing=implicit`, to compare treatments side by side).
    pub extra: Vec<String>,
}

/// The (scenario, model) pairs `o` selects, in table order; an unknown name is an error naming
/// the valid ones.
pub fn selected_runs(o: &SuiteOptions) -> Result<Vec<(Scenario, &'static str)>> {
    let all = scenarios::all();
    for name in &o.scenarios {
        if !all.iter().any(|s| s.name == name) {
            let names: Vec<&str> = all.iter().map(|s| s.name).collect();
            return Err(Error::Input(format!(
                "--scenario {name}: unknown (valid: {})",
                names.join(", ")
            )));
        }
    }
    for name in &o.models {
        if !MODELS.contains(&name.as_str()) {
            return Err(Error::Input(format!(
                "--model {name}: unknown (valid: {})",
                MODELS.join(", ")
            )));
        }
    }
    let keep = |list: &[String], name: &str| list.is_empty() || list.iter().any(|n| n == name);
    Ok(all
        .into_iter()
        .filter(|s| keep(&o.scenarios, s.name))
        .flat_map(|s| {
            MODELS
                .iter()
                .filter(|m| keep(&o.models, m))
                .map(move |m| (s.clone(), *m))
        })
        .collect())
}

/// Run every selected (scenario, model) pair, `jobs` at a time; results in table order.
pub fn run_suite(o: &SuiteOptions) -> Result<Vec<RunResult>> {
    if let Some(t) = o.end_time {
        if !(t.is_finite() && t > 0.0) {
            return Err(Error::Input(format!(
                "--end-time = {t}: must be a positive number of seconds"
            )));
        }
    }
    o.cases
        .require(&[Base::Bubbling.file(), Base::Jet.file()])?;
    let runs = selected_runs(o)?;
    let total = runs.len();
    let next = std::sync::Mutex::new(0usize);
    let results = std::sync::Mutex::new(vec![None; total]);
    let start = Instant::now();
    std::thread::scope(|scope| {
        for _ in 0..o.jobs.clamp(1, total.max(1)) {
            scope.spawn(|| loop {
                let k = {
                    let mut n = next.lock().expect("queue");
                    *n += 1;
                    *n - 1
                };
                let Some((scenario, model)) = runs.get(k) else {
                    return;
                };
                let r = run_scenario(
                    &o.cases,
                    scenario,
                    model,
                    o.end_time.unwrap_or(scenario.end_time),
                    o.backend,
                    &o.extra,
                );
                if o.progress {
                    eprintln!(
                        "stability: {} {model}: {} in {:.0} s (suite {:.0} s){}",
                        scenario.name,
                        r.outcome.label(),
                        r.wall_time,
                        start.elapsed().as_secs_f64(),
                        match &r.outcome {
                            Outcome::Completed => String::new(),
                            o => format!(": {}", o.reason()),
                        }
                    );
                }
                results.lock().expect("results")[k] = Some(r);
            });
        }
    });
    Ok(results
        .into_inner()
        .expect("results")
        .into_iter()
        .flatten()
        .collect())
}

/// One run of `scenario` with `model` for `end_time` seconds. Never fails: a case that does not
/// load or start is a refusal, an error midway a divergence.
pub fn run_scenario(
    cases: &crate::io::case::CaseSet,
    scenario: &Scenario,
    model: &str,
    end_time: f64,
    backend: BackendChoice,
    extra: &[String],
) -> RunResult {
    let case_file = cases.path(scenario.base.file());
    let mut overrides = scenario.all_overrides(model);
    overrides.extend(extra.iter().cloned());
    overrides.push(format!("output.end_time={end_time}"));
    overrides.push(format!("output.interval={OUTPUT_INTERVAL}"));
    let mut r = RunResult {
        scenario: scenario.name.to_string(),
        model: model.to_string(),
        case_file: case_file.clone(),
        overrides,
        outcome: Outcome::Completed,
        packing_limit: f64::NAN,
        peak_solids_fraction: f64::NAN,
        overpacked_outputs: 0,
        peak_step_solids_fraction: f64::NAN,
        grid_mass_error: f64::NAN,
        grid_mass_error_scattered: f64::NAN,
        parcel_mass_error: f64::NAN,
        dt_min: f64::NAN,
        dt_median: f64::NAN,
        steps: 0,
        simulated_time: 0.0,
        end_time,
        wall_time: 0.0,
        emptied_at: None,
        max_parcel_speed: f64::NAN,
        median_parcel_speed: f64::NAN,
        max_parcel_displacement: f64::NAN,
        p99_parcel_displacement: f64::NAN,
        max_window_displacement: f64::NAN,
        p99_window_displacement: f64::NAN,
        bed_height_change: f64::NAN,
    };
    let start = Instant::now();
    match cases.load(scenario.base.file(), &r.overrides) {
        Ok(case) => measure(&case, backend, &mut r),
        Err(e) => r.outcome = Outcome::Refused(e.to_string()),
    }
    r.wall_time = start.elapsed().as_secs_f64();
    r
}

/// Run a loaded case and fill `r` with what it showed.
fn measure(case: &Case, backend: BackendChoice, r: &mut RunResult) {
    let grid = crate::solver::case_grid(case);
    let params = crate::params::Params::from_case(case, &grid);
    let inner = match create_backend(backend, &params, false) {
        Ok(b) => b,
        Err(e) => {
            r.outcome = Outcome::Refused(e.to_string());
            return;
        }
    };
    let (recorded, tally) = Recorded::new(inner);
    let emax = case.particles.packing_limit;
    r.packing_limit = emax;
    let mut look = OutputChecks::new(case);
    let result = simulate(case, recorded, false, |_, row, parcels, fields| {
        look.output(row.bed_height, row.time, parcels, fields, &tally.borrow());
        Ok(())
    });
    let tally = tally.borrow();
    r.steps = tally.dts.len() as u64;
    r.peak_solids_fraction = look.peak;
    r.overpacked_outputs = look.overpacked;
    r.grid_mass_error = look.grid_mass_error;
    r.grid_mass_error_scattered = look.grid_mass_error_scattered;
    r.parcel_mass_error = look.parcel_mass_error;
    (r.max_parcel_speed, r.median_parcel_speed) = look.last_speeds;
    (r.max_parcel_displacement, r.p99_parcel_displacement) = look.last_displacements;
    (r.max_window_displacement, r.p99_window_displacement) = look.last_window_displacements;
    r.bed_height_change = look.last_bed_height - look.first_bed_height;
    r.emptied_at = look.emptied_at;
    let mut dts: Vec<f64> = tally.dts.iter().map(|&d| d as f64).collect();
    dts.sort_by(f64::total_cmp);
    if !dts.is_empty() {
        r.dt_min = dts[0];
        r.dt_median = dts[dts.len() / 2];
    }
    // Folded from +0: an empty float sum is −0, which would print as "-0.000".
    r.simulated_time = tally.dts.iter().fold(0.0, |t, &d| t + d as f64);
    r.outcome = match result {
        // An error before the first step (the seeded bed refused, a backend that cannot take
        // the case) is a refusal; after it, a divergence.
        Err(e) if !tally.stepping => Outcome::Refused(e.to_string()),
        Err(e) => Outcome::Diverged(e.to_string()),
        Ok(rec) => {
            r.simulated_time = rec.simulated_time;
            r.peak_step_solids_fraction = rec.max_solids_fraction_seen;
            match rec.failure {
                Some(f) => Outcome::Diverged(f),
                None if look.non_finite => {
                    Outcome::Diverged("a non-finite value at an output".into())
                }
                None => Outcome::Completed,
            }
        }
    };
}

/// The largest and the 99th-percentile |x − x₀| (m) over the parcels alive in `p`, x₀ from
/// `start` (same indices: the run does not sort); NaN if none is alive.
fn displacements(p: &Parcels, start: &[[f32; 2]]) -> (f64, f64) {
    let mut moved: Vec<f64> = (0..p.len().min(start.len()))
        .filter(|&k| p.alive[k] != 0)
        .map(|k| {
            let ([x, y], [x0, y0]) = (p.pos[k], start[k]);
            ((x - x0) as f64).hypot((y - y0) as f64)
        })
        .collect();
    moved.sort_by(f64::total_cmp);
    match moved.last() {
        Some(&max) => (max, moved[moved.len() * 99 / 100]),
        None => (f64::NAN, f64::NAN),
    }
}

/// What the suite checks at each output of a run.
struct OutputChecks {
    emax: f64,
    cell_volume: f64,
    density: f64,
    parcel_mass: f64,
    start_mass: f64,
    peak: f64,
    overpacked: usize,
    non_finite: bool,
    grid_mass_error: f64,
    grid_mass_error_scattered: f64,
    parcel_mass_error: f64,
    first_bed_height: f64,
    last_bed_height: f64,
    /// Largest and median parcel speed (m/s).
    last_speeds: (f64, f64),
    /// The parcels' start positions, where the run keeps their order (no sort).
    start_positions: Option<Vec<[f32; 2]>>,
    track_displacements: bool,
    /// Largest and 99th-percentile displacement from the start (m).
    last_displacements: (f64, f64),
    /// The time from which the still window runs (s), and the positions at its first output.
    window_from: f64,
    window_positions: Option<Vec<[f32; 2]>>,
    /// Largest and 99th-percentile displacement over the window (m).
    last_window_displacements: (f64, f64),
    emptied_at: Option<f64>,
    outputs: usize,
}

impl OutputChecks {
    fn new(case: &Case) -> Self {
        let d = &case.domain;
        OutputChecks {
            emax: case.particles.packing_limit,
            cell_volume: d.width / d.nx as f64 * d.height / d.ny as f64 * d.depth,
            density: case.particles.density,
            parcel_mass: case.bed_mass() / case.bed.parcels as f64,
            start_mass: case.bed_mass(),
            peak: f64::NAN,
            overpacked: 0,
            non_finite: false,
            grid_mass_error: f64::NAN,
            grid_mass_error_scattered: f64::NAN,
            parcel_mass_error: f64::NAN,
            first_bed_height: f64::NAN,
            last_bed_height: f64::NAN,
            last_speeds: (f64::NAN, f64::NAN),
            start_positions: None,
            track_displacements: case.numerics.sort_interval == 0,
            last_displacements: (f64::NAN, f64::NAN),
            window_from: case.output.end_time - scenarios::STILL_WINDOW,
            window_positions: None,
            last_window_displacements: (f64::NAN, f64::NAN),
            emptied_at: None,
            outputs: 0,
        }
    }

    fn output(&mut self, bed_height: f64, time: f64, p: &Parcels, f: &Fields, tally: &Tally) {
        let eps = &f.solids_fraction;
        self.non_finite |= eps.iter().any(|e| !e.is_finite())
            || p.pos.iter().chain(&p.vel).flatten().any(|v| !v.is_finite());
        let peak = probes::max_solids_fraction(f);
        self.peak = self.peak.max(peak);
        if peak > self.emax + PACKING_TOLERANCE {
            self.overpacked += 1;
        }
        let alive = p.alive_count() as u64;
        let parcels_mass = alive as f64 * self.parcel_mass;
        if alive > 0 {
            let grid = eps.iter().map(|&e| e as f64).sum::<f64>() * self.cell_volume * self.density;
            let err = (grid - parcels_mass).abs() / parcels_mass;
            self.grid_mass_error = self.grid_mass_error.max(err);
            let scattered = parcels_mass + tally.removed_by_last_step as f64 * self.parcel_mass;
            let err = (grid - scattered).abs() / scattered;
            self.grid_mass_error_scattered = self.grid_mass_error_scattered.max(err);
        } else if self.emptied_at.is_none() {
            self.emptied_at = Some(time);
        }
        let accounted = parcels_mass + tally.parcels_removed as f64 * self.parcel_mass;
        let err = (accounted - self.start_mass).abs() / self.start_mass;
        self.parcel_mass_error = self.parcel_mass_error.max(err);
        let mut speeds: Vec<f64> = (0..p.len())
            .filter(|&k| p.alive[k] != 0)
            .map(|k| (p.vel[k][0] as f64).hypot(p.vel[k][1] as f64))
            .collect();
        speeds.sort_by(f64::total_cmp);
        if let (Some(&max), Some(&median)) = (speeds.last(), speeds.get(speeds.len() / 2)) {
            self.last_speeds = (max, median);
        }
        if self.track_displacements {
            let start = self.start_positions.get_or_insert_with(|| p.pos.clone());
            self.last_displacements = displacements(p, start);
            // Half an output interval early: the output times are sums of f32 steps.
            if self.window_from > 0.0 && time >= self.window_from - 0.5 * OUTPUT_INTERVAL {
                let from = self.window_positions.get_or_insert_with(|| p.pos.clone());
                self.last_window_displacements = displacements(p, from);
            }
        }
        if self.outputs == 0 {
            self.first_bed_height = bed_height;
        }
        self.last_bed_height = bed_height;
        self.outputs += 1;
    }
}
