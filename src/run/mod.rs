//! `fluidbed run`: the run loop ([`simulate_from`]: steps, outputs, statistics samples,
//! bubble tracking, checkpoints, failure checks) and what it records; [`outputs`] gives a run
//! its folder and files.

pub mod batch;
pub mod estimate;
pub mod health;
pub mod machine;
pub mod memory;
mod outputs;
mod progress;
mod summary;
pub use crate::params::PACKING_TOLERANCE;
pub use crate::record::RunRecord;
pub use outputs::{
    case_toml_with_run_id, checkpoint_path, kill_now, load_checkpoint_for, new_run_id, run_case,
    run_id_of, without_run_id, write_fields_vtk, RUN_ID_KEYWORD,
};
pub use summary::write_bubbles;

use crate::analysis::detect_bubbles_with_cells;
use crate::analysis::probes;
use crate::analysis::stress_budget as budget;
use crate::backend::Backend;
use crate::cpu::CpuBackend;
use crate::init::seed_parcels;
use crate::io::case::Case;
use crate::io::checkpoint::{self, Checkpoint, LoopState};
use crate::io::output::{self, ProbeRow, ProbeWriter};
use crate::params::Params;
use crate::record::BubbleSample;
use crate::solver::{case_grid, Solver};
use crate::state::{DtLimit, Fields, Parcels, Statistics, StepStats};
use crate::{Error, Result};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Which backend a run asks for; also the values of the command line's `--backend`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum BackendChoice {
    Auto,
    Gpu,
    Cpu,
}

/// Options of `fluidbed run` beyond the case file.
#[derive(Clone, Debug)]
pub struct RunOptions {
    pub backend: BackendChoice,
    /// Output folder (created; must be empty unless `force`).
    pub out_dir: PathBuf,
    pub force: bool,
    /// Print progress to stderr.
    pub progress: bool,
    /// Continue from this checkpoint (written by a run of the same case) into `out_dir`.
    pub restart: Option<PathBuf>,
    /// Names the run in its warning lines on stderr (a run of a batch); `None` for a lone run.
    pub label: Option<String>,
}

/// Above εmax by more than this the run is declared diverged.
pub const PACKING_FAILURE: f64 = 0.1;
/// A time step below this (s) means the run has stalled.
pub const DT_FLOOR: f32 = 1e-9;

/// Warnings shown on stderr as the run meets them, one line each (issue 30: they reached only
/// summary.json), in every progress mode: the first [`LISTED_WARNINGS`], then only counted,
/// with one closing line giving the count. `prefix` names the run in a batch.
pub struct WarningLines {
    enabled: bool,
    prefix: String,
    shown: u64,
    held_back: u64,
}

impl WarningLines {
    /// Lines on stderr (`None`: none), each `warning: PREFIX: ...` (`warning: ...` for an empty
    /// prefix).
    pub fn new(prefix: Option<&str>) -> WarningLines {
        WarningLines {
            enabled: prefix.is_some(),
            prefix: prefix
                .filter(|p| !p.is_empty())
                .map_or(String::new(), |p| format!("{p}: ")),
            shown: 0,
            held_back: 0,
        }
    }

    /// The line of `warning` (shown through the progress bar, if one is drawn, so it stays).
    fn line(&self, warning: &str) -> String {
        format!("warning: {}{warning}", self.prefix)
    }

    /// Whether the next warning is shown (the first [`LISTED_WARNINGS`]); the rest are counted.
    fn admit(&mut self) -> bool {
        if !self.enabled {
            return false;
        }
        if self.shown < LISTED_WARNINGS {
            self.shown += 1;
            true
        } else {
            self.held_back += 1;
            false
        }
    }

    /// Show `warning` now, or count it once [`LISTED_WARNINGS`] have been shown.
    fn say(&mut self, shown: &progress::Progress, warning: &str) {
        if self.admit() {
            shown.println(&self.line(warning));
        }
    }

    /// Count a warning that is not listed (beyond its kind's own list).
    fn count(&mut self) {
        self.held_back += u64::from(self.enabled);
    }

    /// The closing count of what was not shown.
    fn finish(&self, shown: &progress::Progress) {
        if self.enabled && self.held_back > 0 {
            shown.println(&self.line(&format!(
                "{} more warnings not shown ({LISTED_WARNINGS} shown; summary.json lists the run's warnings)",
                self.held_back
            )));
        }
    }

    /// Show a closing warning of the run (its counts), past the cap.
    fn closing(&self, shown: &progress::Progress, warning: &str) {
        if self.enabled {
            shown.println(&self.line(warning));
        }
    }
}

/// Set by [`request_stop`] (the CLI's Ctrl-C handler): the run loop writes a checkpoint at the
/// next step boundary and stops.
static STOP_REQUESTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Ask a running [`simulate_from`] to checkpoint and stop (safe to call from a signal handler's
/// thread).
pub fn request_stop() {
    STOP_REQUESTED.store(true, std::sync::atomic::Ordering::SeqCst);
}

fn stop_requested() -> bool {
    STOP_REQUESTED.load(std::sync::atomic::Ordering::SeqCst)
}

/// Run loops ([`simulate_from`]) under way in this process: a stop request means something only
/// while one is (the CLI's handler ends any other command at once).
static LOOPS_RUNNING: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// Whether a run loop is under way, so that a stop request will be seen at its next step.
pub fn run_loop_active() -> bool {
    LOOPS_RUNNING.load(std::sync::atomic::Ordering::SeqCst) > 0
}

/// Counts a run loop as under way while it lives.
struct LoopRunning;

impl LoopRunning {
    fn new() -> LoopRunning {
        LOOPS_RUNNING.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
        LoopRunning
    }
}

impl Drop for LoopRunning {
    fn drop(&mut self) {
        LOOPS_RUNNING.fetch_sub(1, std::sync::atomic::Ordering::SeqCst);
    }
}

/// The start-up of a run (s): while the bed first settles onto the limiter, the packing
/// tolerance and the pressure-drop band are not held.
pub fn settle_time(case: &Case) -> f64 {
    0.05f64.min(0.1 * case.output.end_time)
}

/// Warnings of one kind listed one by one; the rest are counted.
pub const LISTED_WARNINGS: u64 = 20;

/// The bubble threshold of a statistics sample: the case's, or the mean of the sample's largest
/// and smallest cell solids fraction (the paper's choice; both come from the step's reductions).
pub fn bubble_threshold(case: &Case, stats: &StepStats) -> f32 {
    match case.statistics.bubble_threshold {
        Some(t) => t as f32,
        None => 0.5 * (stats.max_solids_fraction + (1.0 - stats.max_gas_fraction)),
    }
}

/// Sample the probes of the current state.
pub fn probe_row(
    case: &Case,
    f: &Fields,
    parcels: &Parcels,
    time: f64,
    dt: f64,
    dt_limit: DtLimit,
    cg: u64,
) -> ProbeRow {
    let g = case_grid(case);
    let parcel_mass = case.bed_mass() / case.bed.parcels as f64;
    let alive = parcels.alive_count() as u64;
    ProbeRow {
        time,
        dt,
        pressure_drop: probes::pressure_drop(&g, f),
        bed_height: probes::bed_height(&g, f, 0.95),
        max_solids_fraction: probes::max_solids_fraction(f),
        parcels: alive,
        mass: alive as f64 * parcel_mass,
        elutriated_mass: (parcels.len() as u64 - alive) as f64 * parcel_mass,
        cg_iterations: cg,
        dt_limit,
    }
}

/// Run a case on a backend, calling `on_output` at every output interval (and at the end) with
/// the downloaded state. Stops early, with `failure` set, on NaN/Inf, a packing bound violated
/// or a collapsed time step, and, with a last output, once every parcel has left through the
/// outlet. No files are written here.
pub fn simulate<B: Backend>(
    case: &Case,
    backend: B,
    progress: bool,
    on_output: impl FnMut(usize, &ProbeRow, &Parcels, &Fields) -> Result<()>,
) -> Result<RunRecord> {
    simulate_from(case, backend, progress, None, None, None, on_output)
}

/// Where and how often [`simulate_from`] writes checkpoints.
#[derive(Clone, Debug)]
pub struct Checkpointing {
    pub path: PathBuf,
    /// Simulated time between checkpoints (s); one is also written at the end.
    pub interval: f64,
    /// The run's id, kept in the checkpoint (a comment atop its case) so a restart keeps it.
    pub run_id: String,
}

/// [`simulate`], started from `resume` (a checkpoint of this case) or from the seeded bed, and
/// writing a checkpoint at the first output after every `checkpointing.interval` and at the
/// end; with `warnings` (a prefix naming the run, or ""), each warning is also shown on stderr
/// as it happens ([`WarningLines`]).
pub fn simulate_from<B: Backend>(
    case: &Case,
    backend: B,
    progress: bool,
    resume: Option<Checkpoint>,
    checkpointing: Option<&Checkpointing>,
    warnings: Option<&str>,
    mut on_output: impl FnMut(usize, &ProbeRow, &Parcels, &Fields) -> Result<()>,
) -> Result<RunRecord> {
    let _running = LoopRunning::new();
    let grid = case_grid(case);
    let sampling = &case.statistics;
    let (mut solver, mut lp) = match resume {
        Some(c) => {
            let solver = Solver::resume(
                case,
                backend,
                &c.parcels,
                &c.fields,
                &c.header.solver,
                &c.header.statistics,
            )?;
            (solver, c.header.run)
        }
        None => {
            let solver = Solver::new(case, backend, &seed_parcels(case))?;
            let lp = LoopState {
                next_sample: sampling.start,
                next_checkpoint: checkpointing.map_or(f64::INFINITY, |c| c.interval),
                ..Default::default()
            };
            (solver, lp)
        }
    };
    let mut parcels = Parcels::default();
    let mut fields = Fields::new(&grid);
    let emax = case.particles.packing_limit;
    let start = Instant::now();
    let wall_before = lp.wall_time;
    let end = case.output.end_time;
    let first = progress::ProgressSample {
        time: solver.time,
        steps: solver.steps,
        parcel_steps: lp.record.parcel_steps,
        dt: lp.last_dt,
        cg_iterations: 0,
    };
    let mut shown = progress::Progress::new(progress, end, first);
    let mut said = WarningLines::new(warnings);
    // Ignore the packing tolerance while the bed first settles onto the limiter.
    let settle_time = settle_time(case);
    // Δp and the mass out against their physical bands, from the same start-up.
    let bands = health::Bands::of(case, settle_time);
    // The first unconverged pressure or packing solve and the first capped parcel are shown
    // when they happen (the counts close the run); a restart has seen them already if counted.
    let (mut first_unconverged, mut first_packing, mut first_capped) = (
        lp.unconverged == 0,
        lp.record.packing_unconverged == 0,
        lp.capped == 0,
    );
    loop {
        if stop_requested() {
            // Only the checkpoint: no output row at this odd time, so a restart continues
            // exactly as the uninterrupted run would have.
            if let Some(c) = checkpointing {
                solver.download(&mut parcels, &mut fields)?;
                lp.wall_time = wall_before + start.elapsed().as_secs_f64();
                let statistics = solver.backend.statistics()?;
                let writing = Instant::now();
                lp.record.checkpoints_written += 1;
                write_checkpoint(c, case, &solver, statistics, &lp, parcels, fields)?;
                lp.record.checkpoint_write_seconds += writing.elapsed().as_secs_f64();
            }
            lp.record.interrupted = Some(solver.time);
            break;
        }
        // A bed blown out of the column has nothing left to compute: end with an output.
        let empty = solver.parcels_removed >= case.bed.parcels as u64;
        if solver.time >= lp.next_out - 1e-12 || solver.time >= end || empty {
            solver.download(&mut parcels, &mut fields)?;
            let row = probe_row(
                case,
                &fields,
                &parcels,
                solver.time,
                lp.last_dt,
                lp.last_dt_limit,
                lp.cg_since,
            );
            lp.cg_since = 0;
            if lp.out_index == 0 {
                crate::init::refuse_overpacked_seed(row.max_solids_fraction, emax)?;
            }
            let statistics = solver.backend.statistics()?;
            lp.record.statistics = statistics;
            for line in lp.record.health.note_output(&bands, &row) {
                said.say(&shown, &line);
                lp.record.warnings.push(line);
            }
            if solver.time > settle_time {
                lp.record
                    .overpacking
                    .note_output(&grid, &fields, emax, solver.time);
            }
            let writing = Instant::now();
            on_output(lp.out_index, &row, &parcels, &fields)?;
            lp.record.output_write_seconds += writing.elapsed().as_secs_f64();
            lp.record.outputs_written += 1;
            lp.record.probes.push(row);
            lp.out_index += 1;
            lp.next_out += case.output.interval;
            let finished = solver.time >= end || empty;
            if empty && solver.time < end {
                let line = format!(
                    "every parcel left through the outlet by t = {:.4} s: the run ended there",
                    solver.time
                );
                said.say(&shown, &line);
                lp.record.warnings.push(line);
            }
            if let Some(c) = checkpointing {
                if finished || solver.time >= lp.next_checkpoint - 1e-12 {
                    while lp.next_checkpoint <= solver.time + 1e-12 {
                        lp.next_checkpoint += c.interval;
                    }
                    lp.wall_time = wall_before + start.elapsed().as_secs_f64();
                    let (p, f) = (
                        std::mem::take(&mut parcels),
                        std::mem::replace(&mut fields, Fields::new(&grid)),
                    );
                    // Counted before the write: the checkpoint holds the record, so a restart
                    // from it has this write in its totals too (its duration is the last one's).
                    let writing = Instant::now();
                    lp.record.checkpoints_written += 1;
                    (parcels, fields) = write_checkpoint(c, case, &solver, statistics, &lp, p, f)?;
                    lp.record.checkpoint_write_seconds += writing.elapsed().as_secs_f64();
                }
            }
            if finished {
                break;
            }
        }
        lp.record.parcel_steps += (case.bed.parcels as u64 - solver.parcels_removed) as f64;
        let r = solver.step()?;
        lp.last_dt = r.dt as f64;
        lp.last_dt_limit = r.dt_limit;
        let k = DtLimit::ALL
            .iter()
            .position(|l| *l == r.dt_limit)
            .unwrap_or(0);
        lp.record.dt_limits[k] += 1;
        lp.cg_since += r.cg.iterations as u64;
        lp.capped += r.stats.parcels_speed_capped as u64;
        if r.stats.parcels_speed_capped > 0 && first_capped {
            first_capped = false;
            said.say(&shown, &format!(
                "t = {:.4} s: {} parcels had their speed capped at numerics.max_parcel_speed = {} m/s (the run's count closes it)",
                solver.time, r.stats.parcels_speed_capped, case.numerics.max_parcel_speed
            ));
        }
        if !r.cg.converged {
            lp.unconverged += 1;
            if first_unconverged {
                first_unconverged = false;
                said.say(&shown, &format!(
                    "t = {:.4} s: a pressure solve stopped at numerics.cg_max_iterations = {} before converging (relative residual {:.2e}; the run's count closes it)",
                    solver.time, case.numerics.cg_max_iterations, r.cg.relative_residual
                ));
            }
        }
        let rec = &mut lp.record;
        if r.packing.iterations > 0 {
            rec.packing_solves += 1;
            rec.packing_iterations += r.packing.iterations as u64;
            if !r.packing.converged {
                rec.packing_unconverged += 1;
                if first_packing {
                    first_packing = false;
                    said.say(&shown, &format!(
                        "t = {:.4} s: a packing solve stopped at numerics.cg_max_iterations = {} before converging (the run's count closes it)",
                        solver.time, case.numerics.cg_max_iterations
                    ));
                }
            }
        }
        if r.packing_repeats > 0 {
            rec.packing_repeats += r.packing_repeats as u64;
            rec.packing_repeat_steps += 1;
        }
        let eps_max = r.stats.max_solids_fraction as f64;
        rec.max_solids_fraction_seen = rec.max_solids_fraction_seen.max(eps_max);
        let failure = if r.stats.non_finite != 0
            || !r.cg.relative_residual.is_finite()
            || !r.packing.relative_residual.is_finite()
        {
            Some(format!(
                "diverged at t = {:.6} s (step {}): non-finite value",
                solver.time, solver.steps
            ))
        } else if eps_max > emax + PACKING_FAILURE {
            Some(format!(
                "diverged at t = {:.6} s (step {}): solids fraction {eps_max:.4} exceeds the packing limit {emax} by more than {PACKING_FAILURE}",
                solver.time, solver.steps
            ))
        } else if r.dt < DT_FLOOR {
            Some(format!(
                "stalled at t = {:.6} s (step {}): time step {:.3e} s below {DT_FLOOR:e} s",
                solver.time, solver.steps, r.dt
            ))
        } else {
            None
        };
        if let Some(f) = failure {
            rec.failure = Some(f);
            break;
        }
        if solver.time > settle_time && eps_max > emax + PACKING_TOLERANCE {
            // Every such step is counted; the first few are also listed with their time.
            let o = &mut rec.overpacking;
            o.steps += 1;
            if eps_max > o.worst {
                (o.worst, o.worst_time) = (eps_max, solver.time);
            }
            if o.steps <= LISTED_WARNINGS {
                let line = format!("t = {:.4} s: solids fraction {eps_max:.4} above packing limit + {PACKING_TOLERANCE}", solver.time);
                said.say(&shown, &line);
                rec.warnings.push(line);
            } else {
                said.count();
            }
        }
        if solver.time >= lp.next_sample - 1e-9 {
            // The stress budget of the sample, from the fields alone. The step's u_c counts only
            // where its correction moved the parcels (otherwise the fields hold an older one).
            let t = Instant::now();
            solver.backend.download_fields(&mut fields)?;
            let p = &solver.params;
            let projected = p.packing_projection != 0;
            let moved = p.packing_implicit != 0
                && (r.packing.iterations > 0 || !solver.backend.skips().second_scatter);
            let threshold = budget::bed_threshold(p);
            let sample = budget::budget_sample(
                p,
                &fields,
                moved.then_some(p.dt_prev),
                projected.then_some(p.dt),
                threshold,
            );
            rec.stress_budget
                .add(&sample, threshold, r.packing_repeats > 0);
            rec.statistics_wall_time += t.elapsed().as_secs_f64();
        }
        if solver.time >= lp.next_sample - 1e-9 {
            let t = Instant::now();
            let threshold = bubble_threshold(case, &r.stats);
            solver.backend.sample_statistics(threshold)?;
            let eps = solver.backend.solids_fraction()?;
            let options = case.statistics.bubble_options(threshold as f64);
            let (summary, in_bubble) = detect_bubbles_with_cells(&eps, &grid, &options)?;
            rec.note_bubble_cells(&in_bubble);
            rec.bubbles.push(BubbleSample {
                time: solver.time,
                summary,
            });
            rec.statistics_wall_time += t.elapsed().as_secs_f64();
            let first = rec.statistics_window.map_or(solver.time, |w| w.0);
            rec.statistics_window = Some((first, solver.time));
            // The next sample time after now (a step longer than the interval skips samples).
            // The same 1e-9 s slack as the test above, or a step that lands 1e-9 s short of a
            // sample time would take that sample again at the next step.
            let k = ((solver.time - sampling.start + 1e-9) / sampling.interval).floor() + 1.0;
            lp.next_sample = sampling.start + k * sampling.interval;
        }
        shown.update(progress::ProgressSample {
            time: solver.time,
            steps: solver.steps,
            parcel_steps: rec.parcel_steps,
            dt: r.dt as f64,
            cg_iterations: r.cg.iterations,
        });
    }
    let mut rec = lp.record;
    let warned_before = rec.warnings.len();
    if rec.overpacking.steps > LISTED_WARNINGS {
        rec.warnings.push(format!(
            "{} steps in all had a cell above packing limit + {PACKING_TOLERANCE} (the first {LISTED_WARNINGS} are listed above)",
            rec.overpacking.steps
        ));
    }
    rec.steps = solver.steps;
    rec.simulated_time = solver.time;
    rec.wall_time = wall_before + start.elapsed().as_secs_f64();
    if lp.capped > 0 {
        rec.warnings.push(format!(
            "{} parcel-steps had their speed capped at numerics.max_parcel_speed",
            lp.capped
        ));
    }
    if lp.unconverged > 0 {
        rec.warnings.push(format!(
            "{} pressure solves stopped at numerics.cg_max_iterations before converging",
            lp.unconverged
        ));
    }
    if rec.packing_unconverged > 0 {
        rec.warnings.push(format!(
            "{} packing solves stopped at numerics.cg_max_iterations before converging",
            rec.packing_unconverged
        ));
    }
    // The cap's count, then the run's closing counts (each one line, after the bar is gone).
    said.finish(&shown);
    for line in &rec.warnings[warned_before..] {
        said.closing(&shown, line);
    }
    shown.finish();
    Ok(rec)
}

/// Write the checkpoint of the current state; hands the arrays back (no copy).
fn write_checkpoint<B: Backend>(
    c: &Checkpointing,
    case: &Case,
    solver: &Solver<B>,
    statistics: Statistics,
    lp: &LoopState,
    parcels: Parcels,
    fields: Fields,
) -> Result<(Parcels, Fields)> {
    let checkpoint = Checkpoint {
        header: checkpoint::Header {
            case_toml: case_toml_with_run_id(case, &c.run_id)?,
            solver: solver.state(),
            statistics,
            run: lp.clone(),
        },
        parcels,
        fields,
    };
    checkpoint.write(&c.path)?;
    Ok((checkpoint.parcels, checkpoint.fields))
}

/// What `run` refuses at its first output, found before any run (`fluidbed check`): the bed
/// seeded and started up (`Solver::new`: scatter, gather at Δt = 0, scatter) on the CPU
/// backend, whose scatter sums the GPU's equal bit for bit, so the verdict holds for either
/// backend. It lives with the run, not with the seeding, because it picks the backend.
pub fn check_seeded_bed(case: &Case) -> Result<()> {
    let grid = case_grid(case);
    let backend = CpuBackend::new(Params::from_case(case, &grid));
    let mut solver = Solver::new(case, backend, &seed_parcels(case))?;
    let (mut parcels, mut fields) = (Parcels::default(), Fields::new(&grid));
    solver.download(&mut parcels, &mut fields)?;
    crate::init::refuse_overpacked_seed(
        probes::max_solids_fraction(&fields),
        case.particles.packing_limit,
    )
}

/// The backend a run asks for, built for `params`. `Auto` takes the preferred GPU adapter
/// (discrete, then any GPU, then lavapipe) and falls back to the CPU backend, printing a one-line
/// notice on stderr when `notice` is set, where no adapter exists or the case does not fit it.
pub fn create_backend(
    choice: BackendChoice,
    params: &Params,
    notice: bool,
) -> Result<Box<dyn Backend>> {
    let gpu = || -> Result<Box<dyn Backend>> {
        let ctx = crate::gpu::gpu_context()?;
        Ok(Box::new(crate::gpu::GpuBackend::new(ctx, params)?))
    };
    match choice {
        BackendChoice::Cpu => Ok(Box::new(CpuBackend::new(*params))),
        BackendChoice::Gpu => gpu().map_err(|e| Error::Gpu(format!("--backend gpu: {e}"))),
        BackendChoice::Auto => match gpu() {
            Ok(b) => Ok(b),
            Err(e) => {
                if notice {
                    eprintln!("note: no usable GPU adapter ({e}); running on the CPU backend");
                }
                Ok(Box::new(CpuBackend::new(*params)))
            }
        },
    }
}

/// The case as TOML with every value explicit.
pub fn case_toml(case: &Case) -> Result<String> {
    toml::to_string(case).map_err(|e| Error::Output(format!("cannot write the case as TOML: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn warning_lines_show_the_first_twenty_then_count() {
        let mut w = WarningLines::new(Some(""));
        let shown = (0..25).filter(|_| w.admit()).count();
        assert_eq!((shown, w.held_back), (LISTED_WARNINGS as usize, 5));
        w.count();
        assert_eq!(w.held_back, 6);
        assert_eq!(w.line("x"), "warning: x");
        let w = WarningLines::new(Some("report run a"));
        assert_eq!(w.line("x"), "warning: report run a: x");
        // Off (the stress suite's runs): nothing shown, nothing counted.
        let mut off = WarningLines::new(None);
        assert!(!off.admit());
        off.count();
        assert_eq!(off.held_back, 0);
    }
}
