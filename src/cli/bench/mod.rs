//! `fluidbed bench`: throughput, kernel, stability, accuracy and timestep.

use crate::analysis::report::Bed;
use crate::backend::Skips;
use crate::io::case::load_case;
use crate::run::machine;
use crate::run::BackendChoice;
use crate::{Error, Result};
use clap::builder::{PossibleValue, PossibleValuesParser};
use clap::{Args, Subcommand, ValueEnum};
use std::path::PathBuf;
use std::process::ExitCode;

mod speed;
pub(super) use speed::{bandwidth, throughput, timestep, TimestepArgs};

#[derive(Args)]
pub(super) struct BenchArgs {
    /// The case to time.
    #[arg(default_value = "cases/hernandez_bubbling.toml")]
    case: PathBuf,
    /// Override a case value (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Untimed steps first (pipelines warm, bed settled onto the limiter).
    #[arg(long, default_value_t = 20)]
    warmup: usize,
    /// Timed steps; the median is reported (as many again run with per-pass timing).
    #[arg(long, default_value_t = 10)]
    steps: usize,
    /// The timed steps are taken in this many rounds alternating between the backends, so both
    /// see the same machine load
    #[arg(long, default_value_t = 5)]
    rounds: usize,
    #[command(flatten)]
    out: BenchOutput,
    /// Start from a randomly ordered parcel array (a long-mixed bed), to measure the effect of
    /// numerics.sort_interval.
    #[arg(long)]
    shuffle: bool,
    /// Do all the work, skipping none (`Backend::set_skips(Skips::NONE)`): to measure what the
    /// skips save (docs/benchmarks.md).
    #[arg(long, hide = true)]
    no_skip: bool,
    /// Time each backend twice side by side, with every skip and without SKIP (all of them
    /// when none is named; stress-rows, model-terms, second-scatter, interpolation-rows), in
    /// the same alternating rounds, so both see the same machine load.
    #[arg(long, hide = true, conflicts_with = "no_skip", value_name = "SKIP",
          num_args = 0..=1, default_missing_value = "all",
          value_parser = PossibleValuesParser::new(std::iter::once("all").chain(Skips::NAMES)))]
    skip_both: Option<String>,
}

/// Which backends a benchmark times and where its Markdown report goes.
#[derive(Args)]
pub(super) struct BenchOutput {
    /// Which backends to time.
    #[arg(long, value_enum, default_value_t = BenchBackends::Both)]
    backend: BenchBackends,
    /// Also write the tables (with machine and command) to this Markdown file.
    #[arg(long, value_name = "FILE")]
    report: Option<PathBuf>,
    /// Replace an existing --report file.
    #[arg(long)]
    force: bool,
}

impl BenchOutput {
    /// Refuse before any work to replace a report without --force.
    fn check_report(&self) -> Result<()> {
        match &self.report {
            Some(path) if path.exists() && !self.force => Err(Error::Input(format!(
                "--report {} exists; pass --force to replace it",
                path.display()
            ))),
            _ => Ok(()),
        }
    }
}

/// `--backend` of the benchmarks: the CPU or the GPU backend, or both side by side.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum BenchBackends {
    One(BackendChoice),
    Both,
}

impl ValueEnum for BenchBackends {
    fn value_variants<'a>() -> &'a [Self] {
        &[
            Self::One(BackendChoice::Cpu),
            Self::One(BackendChoice::Gpu),
            Self::Both,
        ]
    }
    fn to_possible_value(&self) -> Option<PossibleValue> {
        match self {
            Self::One(backend) => backend.to_possible_value(),
            Self::Both => Some(PossibleValue::new("both")),
        }
    }
}

impl BenchBackends {
    /// Whether `backend` is timed.
    fn times(self, backend: BackendChoice) -> bool {
        self == Self::Both || self == Self::One(backend)
    }
}

#[derive(Subcommand)]
pub(super) enum BenchCommand {
    /// Median wall time per step, parcel-steps per second and the split by pass, on the CPU
    /// and GPU backends.
    Throughput(BenchArgs),
    /// One GPU kernel dispatched over and over on the state a case reaches: device time per
    /// dispatch (see src/bench/kernel.rs for instruction counts under callgrind).
    Kernel(KernelArgs),
    /// The stress suite (issue 12): every stress model through jets, elutriation, packed
    /// seeds, extreme restitution, grids and particles; writes stability.csv and stability.md.
    Stability(StabilityArgs),
    /// Run time against error (issue 13): each bed swept one setting at a time (grid, parcels
    /// per cell, time step, CG tolerance, stress model, convection, backend) against a
    /// reference run; writes accuracy.csv, accuracy.md (the 10 % and 3 % settings),
    /// accuracy.json and a plot per bed.
    Accuracy(AccuracyArgs),
    /// What settings do to the time step: median and smallest Δt, which bound set it, steps and
    /// wall seconds per simulated second, for each variant on each backend, side by side.
    Timestep(TimestepArgs),
    /// The memory bandwidth `bench throughput`'s traffic table is measured against: a
    /// streaming copy of 2 × 128 MiB on the GPU adapter and on one host thread (GB/s, STREAM's
    /// count: bytes read + written).
    Bandwidth,
}

#[derive(Args)]
#[command(after_help = "Example (the committed reduced sweep, docs/bench/):\n  \
    fluidbed bench accuracy --scale 0.15 --bubbling-end-time 2.5 --jet-end-time 0.3 --out docs/bench --runs out/accuracy-runs --jobs 2 --force")]
pub(super) struct AccuracyArgs {
    /// Where accuracy.csv, accuracy.md, accuracy.json and the plots go.
    #[arg(long, default_value = "out/accuracy", value_name = "DIR")]
    out: PathBuf,
    /// Where the runs go (default <OUT>/runs); a finished run of the same case is reused.
    #[arg(long, value_name = "DIR")]
    runs: Option<PathBuf>,
    /// A folder of case files to use instead of the shipped ones the binary carries
    /// (`fluidbed cases` lists them).
    #[arg(long, value_name = "DIR")]
    cases: Option<PathBuf>,
    /// Which beds: bubbling, jet or both.
    #[arg(long, value_enum, default_value_t = Beds::Both)]
    bed: Beds,
    /// Factor on the cases' nx and ny (parcels × its square: the parcels per cell stay the case's).
    #[arg(
        long,
        default_value_t = 1.0,
        value_name = "FACTOR",
        allow_negative_numbers = true
    )]
    scale: f64,
    /// Simulated time of the bubbling bed's runs (s; averaged from a third of it).
    #[arg(
        long,
        default_value_t = 6.0,
        value_name = "SECONDS",
        allow_negative_numbers = true
    )]
    bubbling_end_time: f64,
    /// Simulated time of the jet bed's runs after the jet opens (s).
    #[arg(
        long,
        default_value_t = 0.5,
        value_name = "SECONDS",
        allow_negative_numbers = true
    )]
    jet_end_time: f64,
    /// CPU runs at a time (GPU runs go one at a time after them).
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// Instead of a sweep: the sweep's errors of this finished run folder against --against's
    /// (same bed, same statistics window; --bed says which bed).
    #[arg(long, value_name = "RUN_DIR", requires = "against")]
    compare: Option<PathBuf>,
    /// The reference run folder of --compare.
    #[arg(long, value_name = "RUN_DIR", requires = "compare")]
    against: Option<PathBuf>,
    /// Leave out the GPU run of the baseline (the backend dimension).
    #[arg(long)]
    no_gpu: bool,
    /// Replace an existing accuracy.md.
    #[arg(long)]
    force: bool,
    /// No progress lines.
    #[arg(long)]
    quiet: bool,
}

/// `--bed` of `bench accuracy`: one of the paper's beds, or both.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum Beds {
    One(Bed),
    Both,
}

impl ValueEnum for Beds {
    fn value_variants<'a>() -> &'a [Self] {
        &[Self::One(Bed::Bubbling), Self::One(Bed::Jet), Self::Both]
    }
    fn to_possible_value(&self) -> Option<PossibleValue> {
        Some(PossibleValue::new(match self {
            Self::One(bed) => bed.name(),
            Self::Both => "both",
        }))
    }
}

#[derive(Args)]
pub(super) struct StabilityArgs {
    /// Where stability.csv and stability.md go (replaced if present).
    #[arg(long, default_value = "out/stability", value_name = "DIR")]
    out: PathBuf,
    /// A folder of case files to use instead of the shipped ones the binary carries
    /// (`fluidbed cases` lists them).
    #[arg(long, value_name = "DIR")]
    cases: Option<PathBuf>,
    /// Which backend computes the runs.
    #[arg(long, value_enum, default_value_t = BackendChoice::Cpu)]
    backend: BackendChoice,
    /// Simulated time of every run (s) [default: each scenario's own: 0.3 s, 5 s for no-inflow
    /// (it settles, then must be still), 20 s for the blown-out beds inflow-6 and inflow-8,
    /// which end when the column is empty]
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    end_time: Option<f64>,
    /// Runs at a time.
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// Run only this scenario (repeatable; default: all).
    #[arg(long, value_name = "NAME")]
    scenario: Vec<String>,
    /// Run only this stress model (repeatable; default: all three).
    #[arg(long, value_name = "MODEL")]
    model: Vec<String>,
    /// Override a case value in every run, after the scenario's own (repeatable), e.g.
    /// `--set numerics.packing=implicit`.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// No progress lines.
    #[arg(long)]
    quiet: bool,
}

#[derive(Args)]
pub(super) struct KernelArgs {
    /// The entry point: scatter, gather_advect, cg_apply, cg_update, mg_restrict,
    /// mg_coarse_cycle, mg_prolong_smooth, cg_direction_update, cg_start or statistics (one
    /// statistics sample).
    entry: String,
    /// The case whose state the kernel runs on.
    #[arg(default_value = "cases/hernandez_bubbling.toml")]
    case: PathBuf,
    /// Override a case value (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Steps before the kernel runs.
    #[arg(long, default_value_t = 10)]
    warmup: usize,
    /// Dispatches per timed pass (0: set up only, the baseline of an instruction count).
    #[arg(long, default_value_t = 10)]
    reps: u32,
    /// Timed passes; the median and the minimum are reported.
    #[arg(long, default_value_t = 10)]
    rounds: usize,
}

pub(super) fn accuracy(args: AccuracyArgs) -> Result<ExitCode> {
    use crate::bench::accuracy::{bench_accuracy, AccuracyOptions};
    if !(args.scale.is_finite() && args.scale > 0.0 && args.scale <= 4.0) {
        return Err(Error::Input(format!(
            "--scale {}: must be in (0, 4]",
            args.scale
        )));
    }
    for (flag, t) in [
        ("--bubbling-end-time", args.bubbling_end_time),
        ("--jet-end-time", args.jet_end_time),
    ] {
        if !(t.is_finite() && t > 0.0) {
            return Err(Error::Input(format!("{flag} {t}: must be above 0 s")));
        }
    }
    if let (Some(run), Some(reference)) = (&args.compare, &args.against) {
        let bed = match args.bed {
            Beds::One(bed) => bed,
            Beds::Both => {
                return Err(Error::Input(
                    "--compare: name the bed the runs are of with --bed bubbling or --bed jet"
                        .into(),
                ))
            }
        };
        let e = crate::bench::accuracy::compare_runs(run, reference, bed)?;
        let pct = |v: f64| format!("{:.2} %", 100.0 * v);
        outln!("{} against {}:", run.display(), reference.display());
        for (name, v) in [
            (
                "time-averaged solids fraction (RMSD / mean bed εp)",
                e.solids_fraction,
            ),
            (
                "bubble-probability profile (RMSD, probability)",
                e.bubble_profile,
            ),
            ("mean pressure drop", e.pressure_drop),
            ("pressure-drop standard deviation", e.pressure_drop_std),
            ("mean bed height", e.bed_height),
            ("largest bubble's diameter", e.bubble_diameter),
            ("combined (the largest, σ(Δp) left out)", e.combined),
        ] {
            outln!("  {name}: {}", pct(v));
        }
        return Ok(ExitCode::SUCCESS);
    }
    let beds = match args.bed {
        Beds::One(bed) => vec![bed],
        Beds::Both => vec![Bed::Bubbling, Bed::Jet],
    };
    let opts = AccuracyOptions {
        runs_dir: args.runs.unwrap_or_else(|| args.out.join("runs")),
        out_dir: args.out,
        cases: crate::io::case::CaseSet::from_option(args.cases),
        beds,
        scale: args.scale,
        bubbling_end_time: args.bubbling_end_time,
        jet_end_time: args.jet_end_time,
        jobs: args.jobs.max(1),
        gpu: !args.no_gpu,
        force: args.force,
        progress: !args.quiet,
    };
    let md = bench_accuracy(&opts)?;
    println!("wrote {}", md.display());
    Ok(ExitCode::SUCCESS)
}

/// "0.3 s", or "0.3 s (1.5 s: inflow-6, inflow-8)" where scenarios ran for different times.
fn simulated_each(results: &[crate::bench::stability::RunResult]) -> String {
    let mut times: Vec<(f64, Vec<&str>)> = Vec::new();
    for r in results {
        match times.iter_mut().find(|(t, _)| *t == r.end_time) {
            Some((_, names)) if names.contains(&r.scenario.as_str()) => {}
            Some((_, names)) => names.push(&r.scenario),
            None => times.push((r.end_time, vec![&r.scenario])),
        }
    }
    times.sort_by_key(|t| std::cmp::Reverse(t.1.len()));
    let mut it = times.iter();
    let Some((t0, _)) = it.next() else {
        return "0 s".into();
    };
    let rest: Vec<String> = it
        .map(|(t, n)| format!("{t} s: {}", n.join(", ")))
        .collect();
    if rest.is_empty() {
        format!("{t0} s")
    } else {
        format!("{t0} s ({})", rest.join("; "))
    }
}

pub(super) fn stability(args: StabilityArgs) -> Result<ExitCode> {
    use crate::bench::stability::{run_suite, table, Outcome, SuiteOptions};
    let opts = SuiteOptions {
        cases: crate::io::case::CaseSet::from_option(args.cases),
        backend: args.backend,
        end_time: args.end_time,
        jobs: args.jobs.max(1),
        scenarios: args.scenario,
        models: args.model,
        progress: !args.quiet,
        extra: args.set,
    };
    // The folder is this suite's until its table is written.
    let _lock = crate::io::output::lock_out_dir(&args.out, "bench stability")?;
    // The machine's load moves every wall time: say what it was.
    let load_before = machine::load_average();
    let start = std::time::Instant::now();
    let results = run_suite(&opts)?;
    let count = |label: &str| {
        results
            .iter()
            .filter(|r| r.outcome.label() == label)
            .count()
    };
    let overpacked = results
        .iter()
        .filter(|r| r.outcome == Outcome::Completed && r.overpacked())
        .count();
    let cores = machine::cores();
    let heading = format!(
        "# fluidbed bench stability\n\n- command: `{}`\n- {} runs, {} simulated each, {} jobs, {:.0} s wall: {} completed ({overpacked} of them with an output above εmax + 0.02), {} diverged, {} refused before start\n- machine: {cores} cores; load average (1, 5, 15 min) {load_before} at the start, {} at the end",
        machine::command_line(),
        results.len(),
        simulated_each(&results),
        opts.jobs,
        start.elapsed().as_secs_f64(),
        count("completed"),
        count("diverged"),
        count("refused"),
        machine::load_average(),
    );
    table::write(&args.out, &results, &heading)?;
    println!(
        "{}",
        heading
            .lines()
            .last()
            .unwrap_or_default()
            .trim_start_matches("- ")
    );
    println!("written to {}", args.out.join("stability.md").display());
    Ok(ExitCode::SUCCESS)
}

pub(super) fn kernel(args: KernelArgs) -> Result<ExitCode> {
    crate::bench::kernel::check_kernel(&args.entry)?;
    let case = load_case(&args.case, &args.set)?;
    if args.rounds == 0 {
        return Err(Error::Input("--rounds must be at least 1".into()));
    }
    let params = crate::params::Params::from_case(&case, &crate::solver::case_grid(&case));
    let ctx = crate::gpu::gpu_context().map_err(|e| Error::Gpu(format!("GPU backend: {e}")))?;
    let adapter = ctx.describe();
    let gpu = crate::gpu::GpuBackend::new(ctx, &params)?;
    let mut times = crate::bench::kernel::time_kernel(
        &case,
        gpu,
        &args.entry,
        args.warmup,
        args.reps,
        args.rounds,
    )?;
    if times.is_empty() {
        outln!(
            "{} on {} after {} steps: set up only (--reps 0)",
            args.entry,
            case.name,
            args.warmup
        );
        return Ok(ExitCode::SUCCESS);
    }
    times.sort_by(f64::total_cmp);
    outln!(
        "{} on {} ({adapter}) after {} steps: median {:.4} ms, min {:.4} ms per dispatch ({} passes of {} dispatches)",
        args.entry,
        case.name,
        args.warmup,
        times[times.len() / 2],
        times[0],
        args.rounds,
        args.reps
    );
    Ok(ExitCode::SUCCESS)
}
