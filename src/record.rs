//! What a run records ([`RunRecord`]): its probe rows, counters, warnings, statistics, bubbles
//! and health, kept in every checkpoint (`crate::io::checkpoint`) and written out by `crate::run`.
//! Plain data, so the checkpoint depends on this module and not on the run loop that fills it.

use crate::analysis::stress_budget::StressBudget;
use crate::analysis::BubbleSummary;
use crate::grid::Grid;
use crate::io::output::ProbeRow;
use crate::params::PACKING_TOLERANCE;
use crate::state::{Fields, Statistics};

/// What a finished (or failed) run measured.
#[derive(Clone, Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct RunRecord {
    pub probes: Vec<ProbeRow>,
    pub steps: u64,
    pub simulated_time: f64,
    pub wall_time: f64,
    pub parcel_steps: f64,
    pub warnings: Vec<String>,
    pub failure: Option<String>,
    pub max_solids_fraction_seen: f64,
    /// The scalar statistics at the last output (`[statistics]`; the per-cell sums are in the
    /// fields of that output).
    pub statistics: Statistics,
    /// Simulated times of the first and the last statistics sample (s).
    pub statistics_window: Option<(f64, f64)>,
    /// Wall time spent taking statistics samples (s).
    pub statistics_wall_time: f64,
    /// The bubbles found at every statistics sample.
    pub bubbles: Vec<BubbleSample>,
    /// Per cell, the samples in which it was a void cell of a counted bubble (the detection's
    /// freeboard and minimum size applied), and the samples counted: the bubble probability.
    /// Empty in a checkpoint written before they existed; counting then starts at the restart.
    #[serde(default)]
    pub bubble_cells: Vec<u32>,
    #[serde(default)]
    pub bubble_cell_samples: u32,
    /// Steps whose Δt each bound set, in `DtLimit::ALL` order.
    pub dt_limits: [u64; 7],
    /// Cells past the packing limit + [`PACKING_TOLERANCE`] after the start-up.
    pub overpacking: Overpacking,
    /// The simulated time at which the run stopped on request (Ctrl-C), its checkpoint written.
    pub interrupted: Option<f64>,
    /// Steps that ran the implicit packing correction, their CG iterations, and the solves
    /// that stopped at `numerics.cg_max_iterations` unconverged.
    pub packing_solves: u64,
    pub packing_iterations: u64,
    pub packing_unconverged: u64,
    /// Corrections repeated within a step because the first left a cell more than
    /// `solver::PACKING_OVERSHOOT` past εmax, and the steps that repeated one.
    pub packing_repeats: u64,
    pub packing_repeat_steps: u64,
    /// Wall time spent writing outputs (everything a run writes at an output: probe rows,
    /// snapshots, the ParaView files; the download from the backend not included) and how
    /// many there were; the same for checkpoints (s). Across a restart, the whole run's.
    #[serde(default)]
    pub output_write_seconds: f64,
    #[serde(default)]
    pub outputs_written: u64,
    #[serde(default)]
    pub checkpoint_write_seconds: f64,
    #[serde(default)]
    pub checkpoints_written: u64,
    /// The outputs held to the physical bands (`run::health`).
    #[serde(default)]
    pub health: Health,
    /// Which stress carries the solids, summed over the statistics samples
    /// (`analysis::stress_budget`).
    #[serde(default)]
    pub stress_budget: StressBudget,
}

impl RunRecord {
    /// Add one sample's bubble cells to [`RunRecord::bubble_cells`].
    pub(crate) fn note_bubble_cells(&mut self, in_bubble: &[bool]) {
        if self.bubble_cells.len() != in_bubble.len() {
            self.bubble_cells = vec![0; in_bubble.len()];
            self.bubble_cell_samples = 0;
        }
        for (n, &b) in self.bubble_cells.iter_mut().zip(in_bubble) {
            *n += u32::from(b);
        }
        self.bubble_cell_samples += 1;
    }
}

/// Where and when a run packed a cell past εmax + [`PACKING_TOLERANCE`] (after the start-up).
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Overpacking {
    /// Steps whose largest cell εp was past the bound.
    pub steps: u64,
    /// The largest εp of those steps and when (s).
    pub worst: f64,
    pub worst_time: f64,
    /// The worst overpacked cell seen at an output: (i, j), its εp and the time.
    pub worst_cell: Option<(usize, usize, f64, f64)>,
}

impl Overpacking {
    /// Look at the cells of an output for the worst one past the bound.
    pub(crate) fn note_output(&mut self, g: &Grid, f: &Fields, emax: f64, time: f64) {
        let bound = emax + PACKING_TOLERANCE;
        for (c, &eps) in f.solids_fraction.iter().enumerate() {
            let eps = eps as f64;
            if eps > bound && self.worst_cell.is_none_or(|w| eps > w.2) {
                let (i, j) = g.cell_ij(c);
                self.worst_cell = Some((i, j, eps, time));
            }
        }
    }

    /// The one line a run prints (and summary.json keeps) when it overpacked.
    pub fn line(&self, emax: f64) -> Option<String> {
        (self.steps > 0).then(|| {
            let cell = self.worst_cell.map_or(String::new(), |(i, j, e, t)| {
                format!("; worst cell at an output: ({i}, {j}) with {e:.4} at t = {t:.4} s")
            });
            format!(
                "{} steps had a cell above the packing limit {emax} + {PACKING_TOLERANCE} (worst {:.4} at t = {:.4} s{cell})",
                self.steps, self.worst, self.worst_time
            )
        })
    }
}

/// The bubbles of one statistics sample (`analysis::bubbles`, voids connected to the top
/// left out: that is the freeboard).
#[derive(Clone, Debug, serde::Serialize, serde::Deserialize)]
pub struct BubbleSample {
    pub time: f64,
    pub summary: BubbleSummary,
}

/// What a run's outputs showed against its bands (`run::health::Bands`; kept in the checkpoint,
/// so a restart goes on counting). `run::health` holds them to the bands.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Health {
    /// Outputs after the start-up whose Δp was outside its band.
    pub pressure_outside: u64,
    /// The first and the farthest of them: (time s, Δp Pa).
    pub pressure_first: Option<(f64, f64)>,
    pub pressure_worst: Option<(f64, f64)>,
    /// The first output whose mass out exceeded what the inflow can carry: (time s, share of
    /// the bed mass).
    pub elutriation_exceeded: Option<(f64, f64)>,
    /// The first output whose mass out exceeded the allowance within what the inflow can carry
    /// (a bed being blown out by an inflow above the terminal velocity): (time s, share).
    pub elutriating_from: Option<(f64, f64)>,
    /// The share of the bed mass out of the column at the last output.
    pub elutriated_share: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn overpacking_names_the_count_the_worst_and_the_cell() {
        let g = Grid::new(3, 2, 0.3, 0.2, 0.01);
        let mut f = Fields::new(&g);
        let mut o = Overpacking::default();
        assert_eq!(o.line(0.6), None);
        f.solids_fraction = vec![0.5, 0.63, 0.6, 0.61, 0.5, 0.5];
        o.note_output(&g, &f, 0.6, 0.25);
        // 0.61 is within the tolerance; 0.63 (cell 1 = (1, 0)) is past it.
        assert_eq!(o.worst_cell, Some((1, 0, 0.63f32 as f64, 0.25)));
        f.solids_fraction[5] = 0.65;
        o.note_output(&g, &f, 0.6, 0.5);
        assert_eq!(o.worst_cell, Some((2, 1, 0.65f32 as f64, 0.5)));
        (o.steps, o.worst, o.worst_time) = (7, 0.66, 0.4);
        let line = o.line(0.6).unwrap();
        assert!(
            line.starts_with("7 steps had a cell above the packing limit 0.6 + 0.02")
                && line.contains("worst 0.6600 at t = 0.4000 s")
                && line.contains("(2, 1) with 0.6500 at t = 0.5000 s"),
            "{line}"
        );
    }
}
