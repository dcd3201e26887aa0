//! `fluidbed report` and `fluidbed compare`.

use crate::run::BackendChoice;
use crate::{Error, Result};
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args)]
pub(super) struct ReportArgs {
    /// The report folder (report.md and figures/).
    #[arg(long, default_value = "out/report", value_name = "DIR")]
    out: PathBuf,
    /// Where the runs are written and looked for [default: <out>/runs].
    #[arg(long, value_name = "DIR")]
    runs: Option<PathBuf>,
    /// A folder of case files to use instead of the shipped ones the binary carries
    /// (`fluidbed cases` lists them).
    #[arg(long, value_name = "DIR")]
    cases: Option<PathBuf>,
    /// Which backend computes the runs.
    #[arg(long, value_enum, default_value_t = BackendChoice::Auto)]
    backend: BackendChoice,
    /// Simulated time of the bubbling bed (s); the paper averages over 20-30 s.
    #[arg(
        long,
        default_value_t = 30.0,
        value_name = "SECONDS",
        allow_negative_numbers = true
    )]
    bubbling_end_time: f64,
    /// Simulated time of the jet bed after its jet opens (s).
    #[arg(
        long,
        default_value_t = 0.5,
        value_name = "SECONDS",
        allow_negative_numbers = true
    )]
    jet_end_time: f64,
    /// Factor on the cases' cells in x and y.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    resolution: f64,
    /// Factor on the cases' parcel counts.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
    parcels: f64,
    /// A measured lateral bubble-probability profile at 0.25 m (CSV: x, probability) for
    /// Table 2 [default: the ktgf-stress, e = 0.99 run].
    #[arg(long, value_name = "CSV")]
    reference: Option<PathBuf>,
    /// Override a case value in every run, after the report's own (repeatable), e.g. `--set
    /// model.limiter_threshold=1 --set numerics.packing_projection=true` for the guard at εmax.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
    /// Runs at a time.
    #[arg(long, default_value_t = 1)]
    jobs: usize,
    /// Replace an existing report.
    #[arg(long)]
    force: bool,
    /// No progress lines.
    #[arg(long)]
    quiet: bool,
}

/// `fluidbed compare PROFILE.csv MEASURED.csv`: both CSV files with a header row.
#[derive(Args)]
pub(super) struct CompareArgs {
    /// The predicted profile; it is interpolated linearly onto MEASURED's points.
    #[arg(value_name = "PROFILE.csv")]
    profile: PathBuf,
    /// The measured (reference) profile; its points outside PROFILE's range are skipped.
    #[arg(value_name = "MEASURED.csv")]
    measured: PathBuf,
    /// Coordinate column of both files [default: the first column].
    #[arg(long, value_name = "NAME")]
    coordinate: Option<String>,
    /// Value column of PROFILE [default: the first column that is not the coordinate].
    #[arg(long, value_name = "NAME")]
    column: Option<String>,
    /// Value column of MEASURED [default: the --column name if MEASURED has that column or,
    /// failing that, in a two-column file, the one that is not the coordinate; without
    /// --column, the first column that is not the coordinate].
    #[arg(long, value_name = "NAME")]
    measured_column: Option<String>,
}

pub(super) fn report(args: ReportArgs) -> Result<ExitCode> {
    for (flag, v) in [
        ("--bubbling-end-time", args.bubbling_end_time),
        ("--jet-end-time", args.jet_end_time),
        ("--resolution", args.resolution),
        ("--parcels", args.parcels),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(Error::Input(format!(
                "{flag} = {v}: must be a positive number"
            )));
        }
    }
    let opts = crate::analysis::report::ReportOptions {
        runs_dir: args.runs.unwrap_or_else(|| args.out.join("runs")),
        out_dir: args.out,
        cases: crate::io::case::CaseSet::from_option(args.cases),
        backend: args.backend,
        bubbling_end_time: args.bubbling_end_time,
        jet_end_time: args.jet_end_time,
        resolution: args.resolution,
        parcels: args.parcels,
        reference: args.reference,
        sets: args.sets,
        jobs: args.jobs.max(1),
        force: args.force,
        progress: !args.quiet,
    };
    let path = crate::analysis::report::report(&opts)?;
    outln!("report written to {}", path.display());
    Ok(ExitCode::SUCCESS)
}

pub(super) fn compare(args: CompareArgs) -> Result<ExitCode> {
    use crate::analysis::{compare_profiles, Profile, ValueColumn};
    let coordinate = args.coordinate.as_deref();
    let column = args.column.as_deref();
    let predicted = Profile::read_csv(
        &args.profile,
        coordinate,
        column.map_or(ValueColumn::Default, ValueColumn::Named),
    )?;
    let measured_column = match (args.measured_column.as_deref(), column) {
        (Some(name), _) => ValueColumn::Named(name),
        (None, Some(name)) => ValueColumn::NamedOrOnly(name),
        (None, None) => ValueColumn::Default,
    };
    let measured = Profile::read_csv(&args.measured, coordinate, measured_column)?;
    let comparison = compare_profiles(&predicted, &measured)?;
    outln!(
        "{}",
        comparison.summary(&predicted.source, &measured.source)
    );
    Ok(ExitCode::SUCCESS)
}
