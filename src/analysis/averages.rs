//! The time averages of a run (SPEC §6, paper eq. 13–15) from the running sums the backends
//! accumulate (`Fields::*_sum`, `*_count` and [`Statistics`]), and their files: one CSV of every
//! cell (centre x, y and the averages) and a PNG map with a colour bar per quantity.

use crate::grid::Grid;
use crate::io::output::{png_with_text, write_atomic, write_csv_with_comment};
use crate::state::{Fields, Statistics};
use crate::{Error, Result};
use std::path::Path;

/// Time-averaged cell fields over `samples` samples.
#[derive(Clone, Debug, PartialEq)]
pub struct TimeAverages {
    pub samples: u32,
    /// ε̄p = Σ εp / N (eq. 14).
    pub solids_fraction: Vec<f32>,
    /// B̄ = Σ (1 − C) / N (eq. 15): the fraction of samples the cell spent inside a bubble.
    /// From the sums alone ([`Self::from_sums`]) every cell below the threshold counts, the
    /// freeboard included; [`Self::with_bubble_cells`] puts in the detection's bubbles instead.
    pub bubble_probability: Vec<f32>,
    /// V̄py = Σ C v̄p,y / Σ C (eq. 13, m/s); NaN where the cell was never in the emulsion.
    pub emulsion_solids_velocity_y: Vec<f32>,
    /// Mean gas pressure (Pa).
    pub pressure: Vec<f32>,
    /// Mean and standard deviation of the sampled pressure drop (Pa).
    pub pressure_drop_mean: f64,
    pub pressure_drop_std: f64,
    /// Mean bubble threshold of the samples (solids fraction).
    pub mean_threshold: f64,
}

impl TimeAverages {
    /// The averages of the sums in `f` and `s`; `None` before the first sample.
    pub fn from_sums(f: &Fields, s: &Statistics) -> Option<TimeAverages> {
        if s.samples == 0 {
            return None;
        }
        let n = s.samples as f32;
        let per_sample = |v: &[f32]| v.iter().map(|x| x / n).collect::<Vec<f32>>();
        let emulsion = f
            .emulsion_solids_velocity_y_sum
            .iter()
            .zip(&f.emulsion_count)
            .map(|(v, c)| if *c > 0.0 { v / c } else { f32::NAN })
            .collect();
        Some(TimeAverages {
            samples: s.samples,
            solids_fraction: per_sample(&f.solids_fraction_sum),
            bubble_probability: per_sample(&f.bubble_count),
            emulsion_solids_velocity_y: emulsion,
            pressure: per_sample(&f.pressure_sum),
            pressure_drop_mean: s.pressure_drop_mean as f64,
            pressure_drop_std: s.pressure_drop_std(),
            mean_threshold: s.threshold_sum as f64 / s.samples as f64,
        })
    }

    /// The bubble probability from the bubbles the detection counted
    /// (`analysis::bubbles::detect_bubbles_with_cells`): `cells[c]` of `samples` samples
    /// had cell c in a bubble, so the freeboard and the voids below the minimum size are left
    /// out as in bubbles.csv. Without such counts (a checkpoint from before them, `samples` 0
    /// or a length that is not the grid's) the averages are returned as they were.
    pub fn with_bubble_cells(mut self, cells: &[u32], samples: u32) -> TimeAverages {
        if samples > 0 && cells.len() == self.bubble_probability.len() {
            let n = samples as f32;
            self.bubble_probability = cells.iter().map(|&c| c as f32 / n).collect();
        }
        self
    }

    /// The quantities by name, in CSV column order, with their units.
    pub fn columns(&self) -> [(&'static str, &'static str, &[f32]); 4] {
        [
            ("solids_fraction", "", &self.solids_fraction),
            ("bubble_probability", "", &self.bubble_probability),
            (
                "emulsion_solids_velocity_y",
                "m/s",
                &self.emulsion_solids_velocity_y,
            ),
            ("pressure", "Pa", &self.pressure),
        ]
    }

    /// `time_averages.csv` (x, y of each cell centre, then [`Self::columns`]) and one PNG map per
    /// quantity into `dir`, atomically. `packing_limit` tops the solids-fraction colour scale.
    /// Each file names the run `run_id` (the CSV's `#` line, the PNGs' text chunk).
    pub fn write(
        &self,
        dir: &Path,
        run_id: &str,
        g: &Grid,
        packing_limit: f32,
        window: (f64, f64),
    ) -> Result<()> {
        std::fs::create_dir_all(dir)
            .map_err(|e| Error::Output(format!("cannot create '{}': {e}", dir.display())))?;
        let mut header = vec!["x", "y"];
        header.extend(self.columns().iter().map(|c| c.0));
        let rows = (0..g.n_cells()).map(|c| {
            let (i, j) = g.cell_ij(c);
            let (x, y) = g.cell_centre(i, j);
            let mut row = vec![x, y];
            row.extend(self.columns().iter().map(|col| col.2[c]));
            row
        });
        let comment = crate::io::output::run_id_comment(run_id);
        write_csv_with_comment(
            &dir.join("time_averages.csv"),
            Some(&comment),
            &header,
            rows,
        )?;
        let title = format!(
            "{} samples, t = {:.2} to {:.2} s",
            self.samples, window.0, window.1
        );
        for (name, unit, values) in self.columns() {
            let (lo, hi) = match name {
                "solids_fraction" => (0.0, packing_limit),
                "bubble_probability" => (0.0, 1.0),
                "emulsion_solids_velocity_y" => {
                    let m = values
                        .iter()
                        .filter(|v| v.is_finite())
                        .fold(0.0f32, |m, v| m.max(v.abs()));
                    (-m.max(1e-3), m.max(1e-3))
                }
                _ => {
                    let finite = values.iter().filter(|v| v.is_finite());
                    let lo = finite.clone().fold(f32::MAX, |a, &b| a.min(b));
                    let hi = finite.fold(f32::MIN, |a, &b| a.max(b));
                    (lo.min(0.0), hi.max(lo + 1.0))
                }
            };
            let caption = if unit.is_empty() {
                name.replace('_', " ")
            } else {
                format!("{} ({unit})", name.replace('_', " "))
            };
            let path = dir.join(format!("{name}.png"));
            let png = crate::analysis::plot::field_map_png(
                &path,
                &crate::analysis::plot::FieldMap {
                    title: title.clone(),
                    nx: g.nx,
                    ny: g.ny,
                    dx: g.dx as f64,
                    dy: g.dy as f64,
                    values,
                    vmin: lo as f64,
                    vmax: hi as f64,
                    colour_bar_label: caption,
                },
            )?;
            let png = png_with_text(&png, crate::io::output::RUN_ID_KEYWORD, run_id);
            write_atomic(&path, &png)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cpu::statistics::{statistics_pressure_drop, statistics_sample};
    use crate::params::Params;

    /// A 2 × 2 grid sampled three times with known fields.
    #[test]
    fn averages_of_known_samples() {
        let g = Grid::new(2, 2, 0.2, 0.2, 0.01);
        let mut p: Params = bytemuck::Zeroable::zeroed();
        (p.nx, p.ny, p.dx, p.dy, p.lz) = (2, 2, 0.1, 0.1, 0.01);
        let mut f = Fields::new(&g);
        let mut s = Statistics::default();
        // Cell 0 dense in every sample; cell 1 a bubble in the second sample only; cell 2 always
        // dilute; cell 3 dense with a velocity that changes sign.
        let samples: [([f32; 4], [f32; 4], [f32; 4]); 3] = [
            (
                [0.5, 0.5, 0.1, 0.5],
                [1.0, 2.0, 5.0, 3.0],
                [1000.0, 900.0, 100.0, 50.0],
            ),
            (
                [0.5, 0.1, 0.1, 0.5],
                [1.0, 9.0, 5.0, -3.0],
                [1100.0, 1000.0, 200.0, 60.0],
            ),
            (
                [0.5, 0.5, 0.0, 0.5],
                [1.0, 4.0, 5.0, 6.0],
                [1200.0, 1100.0, 300.0, 70.0],
            ),
        ];
        for (eps, vy, pr) in samples {
            f.solids_fraction = eps.to_vec();
            f.solids_velocity = vy.iter().map(|&v| [0.0, v]).collect();
            f.pressure = pr.to_vec();
            s.threshold = 0.3;
            statistics_sample(&p, &mut f, 0.3);
            statistics_pressure_drop(&p, &f, &mut s);
        }
        let a = TimeAverages::from_sums(&f, &s).unwrap();
        assert_eq!(a.samples, 3);
        let close = |x: f32, y: f32| (x - y).abs() <= 1e-6 * y.abs().max(1.0);
        for (got, want) in a
            .solids_fraction
            .iter()
            .zip([0.5, 1.1 / 3.0, 0.2 / 3.0, 0.5])
        {
            assert!(close(*got, want), "{got} vs {want}");
        }
        assert_eq!(a.bubble_probability, vec![0.0, 1.0 / 3.0, 1.0, 0.0]);
        // Emulsion velocity averages only the emulsion samples: cell 1 skips the 9 m/s bubble.
        assert!(close(a.emulsion_solids_velocity_y[0], 1.0));
        assert!(close(a.emulsion_solids_velocity_y[1], 3.0));
        assert!(a.emulsion_solids_velocity_y[2].is_nan());
        assert!(close(a.emulsion_solids_velocity_y[3], 2.0));
        assert!(close(a.pressure[0], 1100.0));
        // Pressure drop per sample: mean over the bottom row of p0 + (p0 − p1)/2 with p1 the row
        // above: ((1000 + 450) + (900 + 425))/2 = 1387.5, then 1510, 1632.5: mean 1510, sample
        // standard deviation 122.5.
        assert!(
            (a.pressure_drop_mean - 1510.0).abs() < 1e-3,
            "{}",
            a.pressure_drop_mean
        );
        assert!(
            (a.pressure_drop_std - 122.5).abs() < 1e-3,
            "{}",
            a.pressure_drop_std
        );
        assert!((a.mean_threshold - 0.3).abs() < 1e-6);
        assert!(TimeAverages::from_sums(&Fields::new(&g), &Statistics::default()).is_none());
        // The detection's bubble cells replace the threshold count: cell 2, always dilute, was
        // the freeboard there (in no bubble), cell 1 in a bubble in one sample of three.
        let b = a.clone().with_bubble_cells(&[0, 1, 0, 0], 3);
        assert_eq!(b.bubble_probability, vec![0.0, 1.0 / 3.0, 0.0, 0.0]);
        assert_eq!(b.solids_fraction, a.solids_fraction);
        // No counts, or counts of another grid: unchanged.
        let unchanged = |b: TimeAverages| b.bubble_probability == a.bubble_probability;
        assert!(unchanged(a.clone().with_bubble_cells(&[], 0)));
        assert!(unchanged(a.clone().with_bubble_cells(&[1, 1], 3)));
    }
}
