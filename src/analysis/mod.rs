//! Analysis: what is read off a run (issue 28 groups it here). Host-side post-processing for
//! reproducing the paper (SPEC §6): pure functions on fields and profiles the run has already
//! downloaded or averaged, so each can be tested on small synthetic inputs with known answers;
//! the probes, the plots and the paper's report built on them.
//!
//! - [`probes`]: pressure drop, bed height and the largest solids fraction of the fields.
//! - [`averages`]: the time averages (eq. 13–15) from the sums the backends accumulate, and
//!   their CSV and PNG files.
//! - [`compare`]: RMSD and CV between a predicted and a measured profile (paper eq. 16–17), the
//!   profile type read from CSV and the linear interpolation that puts both on the same points.
//! - [`bubbles`]: the bubble indicator of one εp snapshot (the C of eq. 15) and its connected
//!   voids: count, areas, equivalent diameters, centroids, mean εp over the void and over the
//!   bubble's interior; the freeboard and voids below a minimum size left out.
//! - [`lines`]: point and line probes, bilinear interpolation of a cell-centred field (how the
//!   paper's lateral profiles at a height, e.g. Fig. 4 at y = 0.25 m, are taken).
//! - [`probe_files`]: the case's `[[probe]]` time series and time-averaged profiles as CSV.
//! - [`stress_budget`]: which stress carries the solids: each term's acceleration magnitude
//!   over the bed's cells at the statistics samples, and its `stress_budget.csv`.
//! - [`table`]: a numeric CSV a run wrote, read as columns by header name.
//! - [`plot`]: line plots, stacked panels, field maps and the stress budget's bar chart.
//! - [`report`]: the paper's matrix and report.md (figures, findings, the stress budget).

pub mod averages;
pub mod bubbles;
pub mod compare;
pub mod lines;
pub mod plot;
pub mod probe_files;
pub mod probes;
pub mod report;
pub mod stress_budget;
pub mod table;

pub use bubbles::{
    detect_bubbles, detect_bubbles_with_cells, emulsion_indicator, find_voids,
    interior_solids_fraction, mean_of_extremes_threshold, BubbleOptions, BubbleSummary, Void,
};
pub use compare::{compare_profiles, cv, rmsd, Comparison, Profile, ValueColumn};
pub use lines::{sample_cell_field, Probe, Sample};
pub use table::Table;

use crate::grid::Grid;
use crate::{Error, Result};

/// A cell field must have one value per cell of `grid` (row-major, `i + j·nx`).
pub(crate) fn check_cell_field(what: &str, len: usize, grid: &Grid) -> Result<()> {
    if grid.nx == 0 || grid.ny == 0 {
        return Err(Error::Input(format!(
            "{what}: the grid has no cells ({} x {})",
            grid.nx, grid.ny
        )));
    }
    if len != grid.n_cells() {
        return Err(Error::Input(format!(
            "{what}: {len} values for a {} x {} grid of {} cells",
            grid.nx,
            grid.ny,
            grid.n_cells()
        )));
    }
    Ok(())
}
