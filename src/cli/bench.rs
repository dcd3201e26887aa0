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
#[command(
    after_help = "Example (docs/benchmarks.md, issue 12: explicit packing against the shipped implicit one):\n  \
    fluidbed bench timestep --variant before=numerics.packing=explicit,model.free_path_limit=false --variant after --warmup-time 0.25 --time 0.1 --rounds 5"
)]
pub(super) struct TimestepArgs {
    /// The case.
    #[arg(default_value = "cases/hernandez_bubbling.toml")]
    case: PathBuf,
    /// Override a case value for every variant (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// A variant: NAME, or NAME=KEY=VALUE[,KEY=VALUE...] (repeatable; default: the case as it is).
    #[arg(long = "variant", value_name = "NAME[=KEY=VALUE,...]")]
    variants: Vec<String>,
    /// Start every run from this checkpoint (`checkpoint.bin` of a run of the case's grid and
    /// parcels: the developed bed) instead of the seeded bed; --warmup-time and --time count
    /// from its time.
    #[arg(long, value_name = "CHECKPOINT")]
    from: Option<PathBuf>,
    /// Simulated time every run reaches untimed first (s).
    #[arg(
        long,
        default_value_t = 0.3,
        value_name = "SECONDS",
        allow_negative_numbers = true
    )]
    warmup_time: f64,
    /// Simulated time of the timed window (s).
    #[arg(
        long,
        default_value_t = 0.1,
        value_name = "SECONDS",
        allow_negative_numbers = true
    )]
    time: f64,
    /// The window is taken in this many rounds alternating between the runs.
    #[arg(long, default_value_t = 5)]
    rounds: usize,
    #[command(flatten)]
    out: BenchOutput,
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

pub(super) fn throughput(args: BenchArgs) -> Result<ExitCode> {
    use crate::backend::Backend;
    use crate::bench::throughput::{report_tables, throughput_interleaved, Timer};
    let case = load_case(&args.case, &args.set)?;
    if args.steps == 0 {
        return Err(Error::Input("--steps must be at least 1".into()));
    }
    args.out.check_report()?;
    let params = crate::params::Params::from_case(&case, &crate::solver::case_grid(&case));
    outln!(
        "case {} ({} parcels, {} x {} cells), {} warm-up + {} timed (in {} alternating rounds) + {} profiled steps",
        case.name,
        case.bed.parcels,
        case.domain.nx,
        case.domain.ny,
        args.warmup,
        args.steps,
        args.rounds.clamp(1, args.steps),
        args.steps
    );
    let mut timers: Vec<(Timer<Box<dyn Backend>>, &'static str)> = Vec::new();
    let mut gpu_buffers = None;
    // Skipping settings to time: the default, --no-skip, or the default and one skip (or all)
    // off side by side.
    let without = match args.skip_both.as_deref() {
        Some("all") => Some(Skips::NONE),
        Some(name) => Some(Skips::all_but(name).expect("clap checks the name")),
        None => None,
    };
    let skips: Vec<Skips> = match (without, args.no_skip) {
        (Some(off), _) => vec![Skips::ALL, off],
        (None, true) => vec![Skips::NONE],
        (None, false) => vec![Skips::ALL],
    };
    let skip_name = args.skip_both.clone();
    let mut add = |mut backend: Box<dyn Backend>, skips: Skips, source| -> Result<()> {
        backend.set_skips(skips);
        let mut timer = Timer::new(&case, backend, args.warmup, args.shuffle)?;
        if let Some(name) = &skip_name {
            let base = timer.name().to_string();
            timer.rename(match (skips == Skips::ALL, name.as_str()) {
                (true, _) => format!("{base}, skipping"),
                (false, "all") => format!("{base}, no skip"),
                (false, name) => format!("{base}, no {name} skip"),
            });
        }
        timers.push((timer, source));
        Ok(())
    };
    if args.out.backend.times(BackendChoice::Gpu) {
        for &skip in &skips {
            let ctx =
                crate::gpu::gpu_context().map_err(|e| Error::Gpu(format!("GPU backend: {e}")))?;
            // On lavapipe the timestamps miss part of some passes' work (docs/benchmarks.md).
            let source = if ctx.adapter_info.device_type == wgpu::DeviceType::Cpu {
                "GPU timestamp queries; on this CPU adapter they miss part of some passes' work, \
                 which falls in the host row: `fluidbed bench kernel` times one kernel"
            } else {
                "GPU timestamp queries"
            };
            let gpu = crate::gpu::GpuBackend::new(ctx, &params)?;
            gpu_buffers = Some(gpu.buffers.total_bytes);
            add(Box::new(gpu), skip, source)?;
        }
    }
    if args.out.backend.times(BackendChoice::Cpu) {
        for &skip in &skips {
            add(
                Box::new(crate::cpu::CpuBackend::new(params)),
                skip,
                "host timers",
            )?;
        }
    }
    let results = throughput_interleaved(timers, args.steps, args.rounds)?;
    let mut tables = report_tables(&results);
    if results.iter().any(|t| !t.pass_bytes.is_empty()) {
        // After the timed steps, so the copies load none of them.
        let ctx = crate::gpu::gpu_context().map_err(|e| Error::Gpu(format!("GPU backend: {e}")))?;
        let device = crate::bench::bandwidth::device_copy(&ctx, 10, 5).map_err(Error::Gpu)?;
        let host = crate::bench::bandwidth::host_copy(1, 5);
        let cores = crate::bench::bandwidth::cores();
        let machine = crate::bench::bandwidth::host_copy(cores, 5);
        tables.push_str(&crate::bench::throughput::traffic_table(
            &results,
            device,
            &format!("a streaming copy on {}", ctx.adapter_info.name),
        ));
        tables.push_str(&format!(
            "\nhost memory, a streaming copy: {:.1} GB/s on one thread (the CPU backend's), {:.1} GB/s on {cores}\n",
            host / 1e9,
            machine / 1e9
        ));
    }
    if let Some(bytes) = gpu_buffers {
        tables.push_str(&format!(
            "\nGPU state buffers: {:.1} MiB\n",
            bytes as f64 / (1 << 20) as f64
        ));
    }
    if let Some(bytes) = crate::bench::throughput::peak_resident_bytes() {
        tables.push_str(&format!(
            "\npeak resident memory of the benchmark process: {:.0} MiB\n",
            bytes as f64 / (1 << 20) as f64
        ));
    }
    out!("{tables}");
    if let Some(path) = &args.out.report {
        let cpu_model = machine::cpu_model();
        let cores = machine::cores();
        let doc = format!(
            "# fluidbed bench throughput\n\n- case: `{}` ({} parcels, {} × {} cells, stress model {})\n- machine: {cpu_model}, {cores} cores available\n- command: `{}`\n- {} warm-up steps, then {} timed steps (medians; taken in {} rounds alternating between the backends, so both see the same machine load), then {} profiled steps for the split{}{}\n\n{tables}",
            args.case.display(),
            case.bed.parcels,
            case.domain.nx,
            case.domain.ny,
            case.model.stress.as_str(),
            machine::command_line(),
            args.warmup,
            args.steps,
            args.rounds.clamp(1, args.steps),
            args.steps,
            if args.shuffle { "; parcels shuffled at the start" } else { "" },
            match (args.skip_both.as_deref(), args.no_skip) {
                (Some("all"), _) => "; each backend with and without skipping (--skip-both)".into(),
                (Some(name), _) =>
                    format!("; each backend with every skip and without the {name} skip (--skip-both {name})"),
                (None, true) => "; no work skipped (--no-skip)".to_string(),
                _ => String::new(),
            },
        );
        crate::io::output::write_atomic(path, doc.as_bytes())?;
        outln!("written to {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}

pub(super) fn bandwidth() -> Result<ExitCode> {
    use crate::bench::bandwidth::{cores, device_copy, host_copy};
    outln!("host, one thread: {:.1} GB/s", host_copy(1, 5) / 1e9);
    outln!(
        "host, {} threads: {:.1} GB/s",
        cores(),
        host_copy(cores(), 5) / 1e9
    );
    let ctx = crate::gpu::gpu_context().map_err(|e| Error::Gpu(format!("GPU backend: {e}")))?;
    let device = device_copy(&ctx, 10, 5).map_err(Error::Gpu)?;
    outln!("{}: {:.1} GB/s", ctx.adapter_info.name, device / 1e9);
    Ok(ExitCode::SUCCESS)
}

pub(super) fn timestep(args: TimestepArgs) -> Result<ExitCode> {
    use crate::bench::timestep::{timestep_bench, timestep_table, TimestepBench, Variant};
    for (flag, v) in [("--warmup-time", args.warmup_time), ("--time", args.time)] {
        if !(v.is_finite() && v >= 0.0) || (flag == "--time" && v == 0.0) {
            return Err(Error::Input(format!(
                "{flag} = {v}: must be a positive number"
            )));
        }
    }
    args.out.check_report()?;
    let variants = if args.variants.is_empty() {
        vec![Variant::parse("case")?]
    } else {
        args.variants
            .iter()
            .map(|v| Variant::parse(v))
            .collect::<Result<Vec<_>>>()?
    };
    // GPU first, as `bench throughput`.
    let backends: Vec<&str> = [(BackendChoice::Gpu, "gpu"), (BackendChoice::Cpu, "cpu")]
        .into_iter()
        .filter(|&(backend, _)| args.out.backend.times(backend))
        .map(|(_, name)| name)
        .collect();
    let make =
        |b: &str, params: &crate::params::Params| -> Result<Box<dyn crate::backend::Backend>> {
            Ok(if b == "gpu" {
                let ctx = crate::gpu::gpu_context()
                    .map_err(|e| Error::Gpu(format!("GPU backend: {e}")))?;
                Box::new(crate::gpu::GpuBackend::new(ctx, params)?)
            } else {
                Box::new(crate::cpu::CpuBackend::new(*params))
            })
        };
    let from = args
        .from
        .as_deref()
        .map(crate::io::checkpoint::Checkpoint::read)
        .transpose()?;
    let bench = TimestepBench {
        case: &args.case,
        from: from.as_ref(),
        sets: &args.set,
        variants: &variants,
        backends: &backends,
        warmup_time: args.warmup_time,
        time: args.time,
        rounds: args.rounds,
    };
    let results = timestep_bench(&bench, &make, &|line| eprintln!("{line}"))?;
    let table = timestep_table(&results);
    out!("{table}");
    if let Some(path) = &args.out.report {
        let doc = format!(
            "# fluidbed bench timestep\n\n- case: `{}`\n- command: `{}`\n- every run from {}, untimed for {} s, then {} s timed in {} rounds alternating between the runs\n\n{table}",
            args.case.display(),
            machine::command_line(),
            match (&args.from, &from) {
                (Some(path), Some(c)) =>
                    format!("the checkpoint `{}` (t = {} s)", path.display(), c.header.solver.time),
                _ => "the seeded bed".to_string(),
            },
            args.warmup_time,
            args.time,
            args.rounds.max(1),
        );
        crate::io::output::write_atomic(path, doc.as_bytes())?;
        outln!("written to {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}
