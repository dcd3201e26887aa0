//! The `fluidbed` command line (SPEC §8): `run`, `check`, `info`, `bench`.
//!
//! Every failure prints one line, `error: <reason>`, on stderr and exits with status 1; clap's own
//! usage errors keep clap's multi-line help and status 2.

use clap::{Args, Parser, Subcommand, ValueEnum};
use fluidbed::case::{load_case, one_line, Case};
use fluidbed::run::{run_case, BackendChoice, RunOptions};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "fluidbed",
    version,
    about = "DDPM / MP-PIC solver for bubbling fluidized beds with KTGF solid stress"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a case to its end time, writing probes.csv, snapshots and summary.json.
    Run(RunArgs),
    /// Validate a case and print its derived quantities.
    Check(CaseArgs),
    /// List the backends (and, later, the GPU adapters) and the one `--backend auto` picks.
    Info,
    /// Benchmarks.
    Bench {
        #[command(subcommand)]
        which: BenchCommand,
    },
}

/// A case file and its overrides, shared by `run` and `check`.
#[derive(Args)]
struct CaseArgs {
    /// The case file (TOML).
    case: PathBuf,
    /// Override a case value, e.g. `--set model.stress=ktgf-pressure` (repeatable, applied in order).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
}

#[derive(Args)]
struct RunArgs {
    #[command(flatten)]
    case: CaseArgs,
    /// Which backend computes the run.
    #[arg(long, value_enum, default_value_t = Backend::Auto)]
    backend: Backend,
    /// Simulated end time in seconds (same as `--set output.end_time=SECONDS`, applied last).
    #[arg(long, value_name = "SECONDS")]
    end_time: Option<f64>,
    /// Output folder [default: out/<case name>/].
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Write into a non-empty output folder.
    #[arg(long)]
    force: bool,
    /// No progress output.
    #[arg(long)]
    quiet: bool,
}

#[derive(Clone, Copy, ValueEnum)]
enum Backend {
    Auto,
    Gpu,
    Cpu,
}

#[derive(Args)]
struct BenchArgs {
    /// The case to time.
    #[arg(default_value = "cases/hernandez_bubbling.toml")]
    case: PathBuf,
    /// Override a case value (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Untimed steps first (pipelines warm, bed settled onto the limiter).
    #[arg(long, default_value_t = 20)]
    warmup: usize,
    /// Timed steps; the median is reported.
    #[arg(long, default_value_t = 10)]
    steps: usize,
}

#[derive(Subcommand)]
enum BenchCommand {
    /// Median wall time per step and parcel-steps per second (CPU backend; the GPU time step is
    /// not complete yet).
    Throughput(BenchArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli.command) {
        Ok(code) => code,
        Err(reason) => {
            // Reasons are meant to be one line already; collapse anyway so scripts can rely on it.
            eprintln!("error: {}", one_line(&reason));
            ExitCode::from(1)
        }
    }
}

fn dispatch(command: Command) -> Result<ExitCode, String> {
    match command {
        Command::Run(args) => run(args),
        Command::Check(args) => check(args),
        Command::Info => {
            info();
            Ok(ExitCode::SUCCESS)
        }
        Command::Bench {
            which: BenchCommand::Throughput(args),
        } => bench_throughput(args),
    }
}

fn bench_throughput(args: BenchArgs) -> Result<ExitCode, String> {
    let case = load_case(&args.case, &args.set).map_err(|e| e.to_string())?;
    if args.steps == 0 {
        return Err("--steps must be at least 1".into());
    }
    let params = fluidbed::params::Params::from_case(&case, &fluidbed::solver::case_grid(&case));
    let t = fluidbed::bench::throughput(
        &case,
        fluidbed::cpu::CpuBackend::new(params),
        args.warmup,
        args.steps,
    );
    println!(
        "case {} ({} parcels, {} cells), {} warm-up + {} timed steps",
        case.name, t.parcels, t.cells, args.warmup, t.steps_timed
    );
    println!("| backend | median step (ms) | min (ms) | max (ms) | parcel-steps/s | median CG iterations |");
    println!("|---|---|---|---|---|---|");
    println!(
        "| {} | {:.1} | {:.1} | {:.1} | {:.3e} | {} |",
        t.backend,
        1e3 * t.median_step,
        1e3 * t.min_step,
        1e3 * t.max_step,
        t.parcel_steps_per_second(),
        t.median_cg_iterations
    );
    Ok(ExitCode::SUCCESS)
}

fn load(args: &CaseArgs, extra: &[String]) -> Result<Case, String> {
    let overrides: Vec<String> = args.set.iter().chain(extra).cloned().collect();
    load_case(&args.case, &overrides).map_err(|e| e.to_string())
}

fn check(args: CaseArgs) -> Result<ExitCode, String> {
    let case = load(&args, &[])?;
    println!("{}: valid", case.name);
    print!("{}", case.derived_report());
    Ok(ExitCode::SUCCESS)
}

fn run(args: RunArgs) -> Result<ExitCode, String> {
    // Resolve the backend before loading anything, so an unavailable backend fails fast.
    let backend = resolve_backend(args.backend)?;
    // `--end-time` goes through the same override path, so it is validated like any case value.
    let end_time: Vec<String> = args
        .end_time
        .map(|t| format!("output.end_time={t}"))
        .into_iter()
        .collect();
    let case = load(&args.case, &end_time)?;
    let out_dir = match args.out {
        Some(dir) => dir,
        None => default_out_dir(&case)?,
    };
    let opts = RunOptions {
        backend,
        out_dir,
        force: args.force,
        progress: !args.quiet,
    };
    run_case(&case, &opts)?;
    Ok(ExitCode::SUCCESS)
}

/// Map the requested backend onto what this build has.
// GPU: when `fluidbed::gpu` exists, pass `Gpu` through and let `Auto` pick an adapter (SPEC §4:
// GPU, then lavapipe, then the CPU with a notice).
fn resolve_backend(requested: Backend) -> Result<BackendChoice, String> {
    match requested {
        Backend::Cpu => Ok(BackendChoice::Cpu),
        Backend::Gpu => {
            Err("GPU backend not available yet: this build has only the CPU backend (use --backend cpu or auto)".into())
        }
        // No notice here: a failing run must print exactly one line on stderr. `fluidbed info`
        // says what `auto` picks.
        Backend::Auto => Ok(BackendChoice::Cpu),
    }
}

/// `out/<case name>/`. The name becomes one folder name, so it must not be able to point elsewhere.
fn default_out_dir(case: &Case) -> Result<PathBuf, String> {
    let name = case.name.trim();
    if name == "." || name == ".." || name.contains(['/', '\\']) {
        return Err(format!(
            "case name `{name}` cannot be used as a folder name under out/: pass --out DIR"
        ));
    }
    Ok(PathBuf::from("out").join(name))
}

fn info() {
    println!("fluidbed {}", env!("CARGO_PKG_VERSION"));
    println!("backends:");
    println!("  cpu   available (reference implementation of every pass)");
    println!("  gpu   scatter pass only so far (the full GPU time step is issue 3); adapters:");
    let adapters = fluidbed::gpu::list_adapters();
    if adapters.is_empty() {
        println!(
            "        none found (install Mesa's lavapipe: apt-get install mesa-vulkan-drivers)"
        );
    }
    for a in &adapters {
        println!("        {a}");
    }
    println!("auto would pick: cpu (until the GPU time step is complete)");
}
