//! The files of the case's `[[probe]]`s: `probes/<name>.csv`, a time series with one row per
//! output and probe point (solids fraction, vertical solids velocity, gas pressure), appended
//! and flushed as the run goes; and `probes/<name>_profile.csv`, the time-averaged profile along
//! the probe (solids fraction, bubble probability, emulsion-phase vertical solids velocity, gas
//! pressure) at the end. These are the columns to compare with measurements
//! (`fluidbed compare`).

use super::averages::TimeAverages;
use super::lines::Probe;
use crate::grid::Grid;
use crate::io::output::write_csv_with_comment;
use crate::state::Fields;
use crate::{Error, Result};
use std::fs::File;
use std::path::{Path, PathBuf};

/// Columns of a probe's time series.
pub const SERIES_COLUMNS: [&str; 7] = [
    "time",
    "s",
    "x",
    "y",
    "solids_fraction",
    "solids_velocity_y",
    "pressure",
];

/// One probe and its open time-series file.
struct Series {
    name: String,
    probe: Probe,
    path: PathBuf,
    csv: csv::Writer<File>,
}

/// The time-series files of every probe of a run.
pub struct ProbeFiles {
    dir: PathBuf,
    series: Vec<Series>,
    /// The first line of every file, after `# ` (a run's id).
    comment: Option<String>,
}

fn io(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Output(format!("cannot write '{}': {e}", path.display()))
}

impl ProbeFiles {
    /// Create `dir` and one time-series file per probe (a `# <comment>` line, the header),
    /// replacing old ones.
    pub fn create(
        dir: &Path,
        probes: &[(String, Probe)],
        comment: Option<&str>,
    ) -> Result<ProbeFiles> {
        if !probes.is_empty() {
            std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
        }
        let mut series = Vec::new();
        for (name, probe) in probes {
            let path = dir.join(format!("{name}.csv"));
            let mut file = File::create(&path).map_err(|e| io(&path, e))?;
            if let Some(c) = comment {
                use std::io::Write;
                writeln!(file, "# {}", c.replace(['\n', '\r'], " ")).map_err(|e| io(&path, e))?;
            }
            let mut csv = csv::Writer::from_writer(file);
            csv.write_record(SERIES_COLUMNS).map_err(|e| io(&path, e))?;
            csv.flush().map_err(|e| io(&path, e))?;
            series.push(Series {
                name: name.clone(),
                probe: *probe,
                path,
                csv,
            });
        }
        Ok(ProbeFiles {
            dir: dir.to_path_buf(),
            series,
            comment: comment.map(str::to_string),
        })
    }

    /// Continue the existing files of a run (a restart): rows after `until` (s) are dropped,
    /// then new rows are appended; profiles written later carry `comment`.
    pub fn resume(
        dir: &Path,
        probes: &[(String, Probe)],
        comment: Option<&str>,
        until: f64,
    ) -> Result<ProbeFiles> {
        let mut series = Vec::new();
        for (name, probe) in probes {
            let path = dir.join(format!("{name}.csv"));
            crate::io::output::truncate_csv_after(&path, until)?;
            let file = std::fs::OpenOptions::new()
                .append(true)
                .open(&path)
                .map_err(|e| io(&path, e))?;
            series.push(Series {
                name: name.clone(),
                probe: *probe,
                path,
                csv: csv::WriterBuilder::new()
                    .has_headers(false)
                    .from_writer(file),
            });
        }
        Ok(ProbeFiles {
            dir: dir.to_path_buf(),
            series,
            comment: comment.map(str::to_string),
        })
    }

    /// Append the fields at `time` (s) to every probe's series (flushed: a killed run keeps
    /// every row written).
    pub fn append(&mut self, g: &Grid, f: &Fields, time: f64) -> Result<()> {
        let vy: Vec<f32> = f.solids_velocity.iter().map(|v| v[1]).collect();
        for s in &mut self.series {
            let eps = s.probe.sample(&f.solids_fraction, g)?;
            let v = s.probe.sample(&vy, g)?;
            let p = s.probe.sample(&f.pressure, g)?;
            for ((a, b), c) in eps.iter().zip(&v).zip(&p) {
                s.csv
                    .serialize((time, a.s, a.x, a.y, a.value, b.value, c.value))
                    .map_err(|e| io(&s.path, e))?;
            }
            s.csv.flush().map_err(|e| io(&s.path, e))?;
        }
        Ok(())
    }

    /// Write every probe's time-averaged profile (`<name>_profile.csv`) atomically.
    pub fn write_profiles(&self, g: &Grid, a: &TimeAverages) -> Result<()> {
        for s in &self.series {
            let path = self.dir.join(format!("{}_profile.csv", s.name));
            let mut header = vec!["s", "x", "y"];
            header.extend(a.columns().iter().map(|c| c.0));
            let sampled: Vec<_> = a
                .columns()
                .iter()
                .map(|c| s.probe.sample(c.2, g))
                .collect::<Result<_>>()?;
            let rows = (0..sampled[0].len()).map(|k| {
                let at = &sampled[0][k];
                let mut row = vec![at.s, at.x, at.y];
                row.extend(sampled.iter().map(|q| q[k].value));
                row
            });
            write_csv_with_comment(&path, self.comment.as_deref(), &header, rows)?;
        }
        Ok(())
    }
}
