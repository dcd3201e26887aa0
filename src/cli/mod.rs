//! The `fluidbed` command line (SPEC §8): `run`, `check`, `new`, `cases`, `info`, `bench`,
//! `compare`, `report`. `src/main.rs` parses it, installs the signal handler and turns the
//! result into the exit status; each command group is one file here.
//!
//! Every failure prints one line, `error: <reason>`, on stderr and exits with status 1; clap's own
//! usage errors keep clap's multi-line help and status 2.

use crate::io::case::{load_case_shown, Case};
use crate::{Error, Result};
use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// `print!` to stdout through [`write_stdout`]: a closed stdout ends the process quietly.
macro_rules! out {
    ($($arg:tt)*) => { $crate::cli::write_stdout(format_args!($($arg)*)) };
}

/// `println!` to stdout through [`write_stdout`].
macro_rules! outln {
    () => { $crate::cli::write_stdout(format_args!("\n")) };
    ($($arg:tt)*) => { $crate::cli::write_stdout(format_args!("{}\n", format_args!($($arg)*))) };
}

/// Write to stdout and flush. A reader that stopped reading (`fluidbed check CASE | head -1`)
/// closes the pipe: that asks for no more output, so the process ends at once with status 0,
/// where `println!` would panic on EPIPE. Any other write failure is one `error:` line.
pub(crate) fn write_stdout(args: std::fmt::Arguments) {
    use std::io::Write;
    let mut stdout = std::io::stdout().lock();
    if let Err(e) = stdout.write_fmt(args).and_then(|()| stdout.flush()) {
        if e.kind() == std::io::ErrorKind::BrokenPipe {
            std::process::exit(0);
        }
        eprintln!("error: cannot write to stdout: {e}");
        std::process::exit(1);
    }
}

mod bench;
mod report;
mod run;

use bench::BenchCommand;
use report::{CompareArgs, ReportArgs};
use run::{CheckArgs, NewArgs, RunArgs, CHECK_EXAMPLES, NEW_EXAMPLES, RUN_EXAMPLES};

#[derive(Parser)]
#[command(
    name = "fluidbed",
    version,
    about = "DDPM / MP-PIC solver for bubbling fluidized beds with KTGF solid stress"
)]
pub struct Cli {
    #[command(subcommand)]
    command: Command,
}

impl Cli {
    /// Run the command.
    pub fn run(self) -> Result<ExitCode> {
        dispatch(self.command)
    }
}

#[derive(Subcommand)]
enum Command {
    /// Run a case to its end time, writing probes.csv, snapshots, the ParaView series and
    /// summary.json.
    #[command(after_help = RUN_EXAMPLES)]
    Run(RunArgs),
    /// Validate a case and print its derived quantities.
    #[command(after_help = CHECK_EXAMPLES)]
    Check(CheckArgs),
    /// Write a commented case file with every section and key (a small bubbling bed) to edit,
    /// or with --from a copy of a shipped case.
    #[command(after_help = NEW_EXAMPLES)]
    New(NewArgs),
    /// List the shipped cases the binary carries (`new --from NAME` writes a copy; `run`,
    /// `check` and the benchmarks take NAME or cases/NAME.toml where no such file exists).
    Cases,
    /// List the backends, the GPU adapters with their limits, and what `--backend auto` picks.
    Info,
    /// Benchmarks.
    Bench {
        #[command(subcommand)]
        which: BenchCommand,
    },
    /// RMSD and CV (paper eq. 16-17) of a predicted profile against a measured one.
    Compare(CompareArgs),
    /// Run (or reuse) the paper's matrix — mppic, ktgf-pressure, ktgf-stress × e = 0.90, 0.99
    /// on both beds — and write report.md with the equivalents of its Fig. 1–6 and Table 2.
    ///
    /// Example (a reduced report in a few minutes on two cores):
    /// `fluidbed report --out docs/report-reduced --resolution 0.34 --parcels 0.08
    /// --bubbling-end-time 3 --jet-end-time 0.4 --backend cpu --jobs 2`
    Report(ReportArgs),
}

/// A case file and its overrides, shared by `run` and `check`.
#[derive(Args)]
pub(super) struct CaseArgs {
    /// The case file (TOML).
    case: PathBuf,
    /// Override a case value, e.g. `--set model.stress=ktgf-pressure` (repeatable, applied in order).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
}

fn dispatch(command: Command) -> Result<ExitCode> {
    match command {
        Command::Run(args) => run::run(args),
        Command::Check(args) => run::check(args),
        Command::New(args) => run::new_case(args),
        Command::Cases => {
            run::list_cases();
            Ok(ExitCode::SUCCESS)
        }
        Command::Info => {
            run::info();
            Ok(ExitCode::SUCCESS)
        }
        Command::Bench {
            which: BenchCommand::Throughput(args),
        } => bench::throughput(args),
        Command::Bench {
            which: BenchCommand::Kernel(args),
        } => bench::kernel(args),
        Command::Bench {
            which: BenchCommand::Stability(args),
        } => bench::stability(args),
        Command::Bench {
            which: BenchCommand::Accuracy(args),
        } => bench::accuracy(args),
        Command::Bench {
            which: BenchCommand::Timestep(args),
        } => bench::timestep(args),
        Command::Bench {
            which: BenchCommand::Bandwidth,
        } => bench::bandwidth(),
        Command::Compare(args) => report::compare(args),
        Command::Report(args) => report::report(args),
    }
}

/// The case with its `--set` overrides, then `extra` (an override and how the user gave it).
pub(super) fn load(args: &CaseArgs, extra: &[(String, String)]) -> Result<Case> {
    let overrides: Vec<(String, String)> = args
        .set
        .iter()
        .map(|s| (s.clone(), s.clone()))
        .chain(extra.iter().cloned())
        .collect();
    Ok(load_case_shown(&args.case, &overrides)?)
}

/// `--end-time` as an override: it goes through the same path as `--set`, so it is validated
/// like any case value and errors about it name the flag. `{t:?}` always reads back as a TOML
/// float ("1.0"); a non-finite one has no TOML spelling clap would accept, so it is refused
/// here.
pub(super) fn end_time_override(end_time: Option<f64>) -> Result<Vec<(String, String)>> {
    Ok(match end_time {
        Some(t) if !t.is_finite() => {
            return Err(Error::Input(format!(
                "--end-time {t}: must be a finite number of seconds"
            )))
        }
        Some(t) => vec![(format!("output.end_time={t:?}"), format!("--end-time {t}"))],
        None => Vec::new(),
    })
}
