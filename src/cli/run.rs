//! `fluidbed run`, `check`, `new`, `cases` and `info`.

use super::{end_time_override, load, CaseArgs};
use crate::io::case::Case;
use crate::run::memory::MemoryEstimate;
use crate::run::{run_case, BackendChoice, RunOptions};
use crate::{Error, Result};
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

pub(super) const RUN_EXAMPLES: &str = "\
Examples:
  fluidbed run cases/hernandez_bubbling.toml --end-time 2
  fluidbed run my_bed.toml --backend cpu --set model.stress=mppic --out out/mppic
  fluidbed run my_bed.toml --restart out/my_bed/checkpoint.bin --end-time 10

Every case key: docs/cases.md. ParaView: open out/<name>/fields.pvd.";

pub(super) const CHECK_EXAMPLES: &str = "\
Examples:
  fluidbed check cases/hernandez_bubbling.toml
  fluidbed check my_bed.toml --set domain.nx=60 --set bed.parcels=80000 --backend cpu --end-time 5
  fluidbed check my_bed.toml --no-estimate

Prints `<name>: valid`, the derived quantities (Umf, terminal velocity, parcels per cell, ...), the
memory estimate, a wall-time estimate from a few timed steps on the chosen backend, and a warning
for each setting outside what the tests cover; or one line naming the key, its value and the
valid range.";

pub(super) const NEW_EXAMPLES: &str = "\
Examples:
  fluidbed new my_bed.toml && fluidbed check my_bed.toml && fluidbed run my_bed.toml
  fluidbed new --from kuipers_single_bubble jet.toml     (a copy of a shipped case: `fluidbed cases`)";

/// The template `fluidbed new` writes: the rendering of `case::schema` (`tests/case_reference.rs`
/// holds it to that; `tests/new_case.rs` checks it names every key and that `check` accepts it).
const NEW_CASE: &str = include_str!("../new_case.toml");

#[derive(Args)]
pub(super) struct NewArgs {
    /// The case file to write.
    #[arg(value_name = "CASE.toml")]
    path: PathBuf,
    /// Write a copy of this shipped case (`fluidbed cases` lists them) instead of the template.
    #[arg(long, value_name = "NAME")]
    from: Option<String>,
    /// Replace an existing file.
    #[arg(long)]
    force: bool,
}

#[derive(Args)]
pub(super) struct CheckArgs {
    #[command(flatten)]
    case: CaseArgs,
    /// The backend whose wall time is estimated (as `run --backend`).
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    backend: BackendChoice,
    /// Simulated end time in seconds (as `run --end-time`).
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    end_time: Option<f64>,
    /// Timed steps of the wall-time estimate, after 3 untimed ones (0: no estimate).
    #[arg(long, default_value_t = crate::run::estimate::TIMED_STEPS, value_name = "N")]
    estimate_steps: usize,
    /// No wall-time estimate (the same as --estimate-steps 0): check without starting a backend.
    #[arg(long)]
    no_estimate: bool,
}

#[derive(Args)]
pub(super) struct RunArgs {
    #[command(flatten)]
    case: CaseArgs,
    /// Which backend computes the run.
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    backend: BackendChoice,
    /// Simulated end time in seconds (same as `--set output.end_time=SECONDS`, applied last).
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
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
    /// Continue a stopped or killed run from its checkpoint (`checkpoint.bin`, written every
    /// `output.checkpoint_interval` and at the end) with the same case, into the checkpoint's
    /// folder unless --out says otherwise; `--end-time` may extend a finished run.
    #[arg(long, value_name = "CHECKPOINT")]
    restart: Option<PathBuf>,
}

pub(super) fn check(args: CheckArgs) -> Result<ExitCode> {
    let backend = args.backend;
    let case = load(&args.case, &end_time_override(args.end_time)?)?;
    // Every refusal `run` would make before its first output, cheapest first: the memory
    // estimate before anything is allocated, then the seeded bed.
    let memory = MemoryEstimate::of(&case);
    memory.refuse_above_available(
        &case,
        memory.host_bytes_gpu,
        "with the GPU backend, the least either backend needs",
    )?;
    crate::run::check_seeded_bed(&case)?;
    default_out_dir(&case)?;
    outln!("{}: valid", case.name);
    out!("{}", case.derived_report());
    outln!("{:<38}{}", "memory (estimate):", memory.line());
    if memory
        .refuse_above_available(&case, memory.host_bytes_cpu, "with the CPU backend")
        .is_err()
    {
        outln!("warning: the CPU backend would need more host memory than is available: run with --backend gpu");
    }
    for warning in case.untested_settings() {
        outln!("warning: {warning}");
    }
    let steps = if args.no_estimate {
        0
    } else {
        args.estimate_steps
    };
    let warmup = crate::run::estimate::WARMUP_STEPS;
    if let Some(e) = crate::run::estimate::estimate_wall_time(&case, backend, warmup, steps)? {
        outln!("{:<38}{}", "wall time (estimate):", e.line());
    }
    for line in crate::bench::accuracy::guide::placement(
        &case,
        crate::bench::accuracy::guide::COMMITTED_SWEEP,
    ) {
        outln!("{line}");
    }
    Ok(ExitCode::SUCCESS)
}

pub(super) fn new_case(args: NewArgs) -> Result<ExitCode> {
    let path = &args.path;
    if path.exists() && !args.force {
        return Err(Error::Input(format!(
            "'{}' exists; pass --force to overwrite it",
            path.display()
        )));
    }
    let text = match &args.from {
        Some(name) => {
            crate::io::case::shipped::find(name)
                .ok_or_else(|| {
                    Error::Input(format!(
                        "--from {name}: no such shipped case (shipped: {})",
                        crate::io::case::shipped::names()
                    ))
                })?
                .1
        }
        None => NEW_CASE,
    };
    crate::io::output::write_atomic(path, text.as_bytes())?;
    println!(
        "wrote {}: edit it, then `fluidbed check {}` and `fluidbed run {}`",
        path.display(),
        path.display(),
        path.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// `fluidbed cases`: each shipped case's name and description.
pub(super) fn list_cases() {
    use crate::io::case::shipped;
    let width = shipped::SHIPPED
        .iter()
        .map(|(f, _)| f.len() - ".toml".len())
        .max()
        .unwrap_or(0);
    for (file, text) in shipped::SHIPPED {
        let name = file.trim_end_matches(".toml");
        outln!("{name:<width$}  {}", shipped::description(text));
    }
    outln!();
    outln!(
        "`fluidbed new --from NAME FILE` writes a copy; `fluidbed run NAME` runs one as shipped."
    );
}

pub(super) fn run(args: RunArgs) -> Result<ExitCode> {
    // The adapter is chosen when the run starts (`run::create_backend`).
    let backend = args.backend;
    let case = load(&args.case, &end_time_override(args.end_time)?)?;
    let out_dir = match (args.out, &args.restart) {
        (Some(dir), _) => dir,
        (None, Some(checkpoint)) => checkpoint
            .parent()
            .filter(|p| !p.as_os_str().is_empty())
            .map_or_else(|| PathBuf::from("."), |p| p.to_path_buf()),
        (None, None) => default_out_dir(&case)?,
    };
    let opts = RunOptions {
        backend,
        out_dir,
        force: args.force,
        progress: !args.quiet,
        restart: args.restart,
        label: None,
    };
    run_case(&case, &opts)?;
    Ok(ExitCode::SUCCESS)
}

/// `out/<case name>/`. The name becomes one folder name, so it must not be able to point elsewhere.
fn default_out_dir(case: &Case) -> Result<PathBuf> {
    let name = case.name.trim();
    if name == "." || name == ".." || name.contains(['/', '\\']) {
        return Err(Error::Input(format!(
            "case name `{name}` cannot be used as a folder name under out/: pass --out DIR"
        )));
    }
    Ok(PathBuf::from("out").join(name))
}

pub(super) fn info() {
    outln!("fluidbed {}", env!("CARGO_PKG_VERSION"));
    outln!("backends:");
    outln!("  cpu   available (reference implementation of every pass)");
    outln!("  gpu   every pass in WGSL (wgpu); adapters, the preferred one marked:");
    let adapters = crate::gpu::list_adapters();
    if adapters.is_empty() {
        outln!("        none found (install Mesa's lavapipe: apt-get install mesa-vulkan-drivers)");
    }
    for a in &adapters {
        outln!("        {a}");
    }
    match adapters.iter().find(|a| a.preferred) {
        Some(a) => outln!("auto would pick: gpu on {} ({})", a.name, a.backend),
        None => outln!("auto would pick: cpu (no compute-capable adapter)"),
    }
}
