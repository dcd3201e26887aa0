//! `fluidbed run`: drive a case to its end time, writing probes, snapshots and the summary.

use crate::case::Case;
use std::path::PathBuf;

/// Which backend a run asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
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
}

/// Run a validated case. Err is a one-line reason (the CLI prints it and exits non-zero).
pub fn run_case(case: &Case, opts: &RunOptions) -> Result<(), String> {
    let _ = (case, opts);
    Err("run is not implemented yet".into())
}
