//! `probes.csv` (SPEC §8): one row of bed-scale probes per output time, written through the
//! `csv` crate from the serde-derived [`ProbeRow`] and read back the same way.

use crate::{Error, Result};
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// Column names of `probes.csv`, in order: SPEC §8's, then `dt_limit`. They are the field names
/// of [`ProbeRow`], which serde uses to match columns when reading.
pub const PROBE_COLUMNS: [&str; 10] = [
    "time",
    "dt",
    "pressure_drop",
    "bed_height",
    "max_solids_fraction",
    "parcels",
    "mass",
    "elutriated_mass",
    "cg_iterations",
    "dt_limit",
];

/// The columns a `probes.csv` must have to be read: SPEC §8's (`dt_limit`, last, came later).
const REQUIRED_COLUMNS: &[&str] = PROBE_COLUMNS.split_at(9).0;

/// One row of `probes.csv` (SI units). Field order and names are the CSV columns.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct ProbeRow {
    /// Simulated time (s).
    pub time: f64,
    /// Current time step (s).
    pub dt: f64,
    /// Mean pressure at the bottom row minus the outlet pressure (Pa).
    pub pressure_drop: f64,
    /// Height below which 95 % of the solids mass lies (m).
    pub bed_height: f64,
    /// Largest cell solids fraction (dimensionless).
    pub max_solids_fraction: f64,
    /// Number of parcels in the domain.
    pub parcels: u64,
    /// Solids mass in the domain (kg; per metre of depth for a 2D case).
    pub mass: f64,
    /// Cumulative solids mass that left through the outlet (kg, same basis as `mass`).
    pub elutriated_mass: f64,
    /// Pressure-solver (CG) iterations of the last step.
    pub cg_iterations: u64,
    /// The bound that set the last step's Δt (`dt-max`, `gas-courant`, `solids-viscosity`, …).
    #[serde(default)]
    pub dt_limit: crate::state::DtLimit,
}

/// Writes `probes.csv` row by row and keeps the rows in memory (for `summary.json`).
pub struct ProbeWriter {
    path: PathBuf,
    csv: csv::Writer<File>,
    rows: Vec<ProbeRow>,
}

impl ProbeWriter {
    /// Create (or truncate) the CSV file at `path` and write the header line.
    pub fn create(path: &Path) -> Result<Self> {
        Self::create_with_comment(path, None)
    }

    /// [`ProbeWriter::create`] with a first line `# <comment>` before the header (a run writes
    /// its run id there; [`parse_probes_csv`] skips `#` lines).
    pub fn create_with_comment(path: &Path, comment: Option<&str>) -> Result<Self> {
        let mut file = File::create(path)
            .map_err(|e| Error::Output(format!("cannot create '{}': {e}", path.display())))?;
        if let Some(c) = comment {
            let line = format!("# {}\n", c.replace(['\n', '\r'], " "));
            file.write_all(line.as_bytes())
                .map_err(|e| Error::Output(format!("cannot write '{}': {e}", path.display())))?;
        }
        // The header is written here rather than by serde on the first row, so a run killed
        // before its first output still leaves a file that names its columns.
        let csv = csv::WriterBuilder::new()
            .has_headers(false)
            .from_writer(file);
        let mut w = ProbeWriter {
            path: path.to_path_buf(),
            csv,
            rows: Vec::new(),
        };
        let result = w.csv.write_record(PROBE_COLUMNS);
        w.finish_line(result)?;
        Ok(w)
    }

    /// Continue `path` (a restart): keep its header and `rows`, the rows of the run so far, and
    /// append from here on.
    pub fn append(path: &Path, rows: Vec<ProbeRow>) -> Result<Self> {
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .map_err(|e| Error::Output(format!("cannot open '{}': {e}", path.display())))?;
        Ok(ProbeWriter {
            path: path.to_path_buf(),
            csv: csv::WriterBuilder::new()
                .has_headers(false)
                .from_writer(file),
            rows,
        })
    }

    /// Append one row and flush it to the file, so a killed run keeps every row written.
    /// Reals are written in their shortest form that parses back to the same value.
    pub fn write_row(&mut self, row: &ProbeRow) -> Result<()> {
        let result = self.csv.serialize(row);
        self.finish_line(result)?;
        self.rows.push(*row);
        Ok(())
    }

    /// All rows written so far, in order.
    pub fn rows(&self) -> &[ProbeRow] {
        &self.rows
    }

    /// Flush the line just written (or report why writing it failed).
    fn finish_line(&mut self, written: csv::Result<()>) -> Result<()> {
        let err =
            |e: &dyn std::fmt::Display| format!("cannot write '{}': {e}", self.path.display());
        written.map_err(|e| Error::Output(err(&e)))?;
        self.csv.flush().map_err(|e| Error::Output(err(&e)))
    }
}

/// Parse the text of a `probes.csv` file. Columns are found by header name, so extra columns
/// (and another order) are accepted and cells may be padded with spaces; a missing column is an
/// error naming it, a bad number or a short row an error naming the line (and the column).
pub fn parse_probes_csv(text: &str) -> Result<Vec<ProbeRow>> {
    let mut reader = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let header = reader
        .headers()
        .map_err(|e| Error::Input(format!("probes CSV header: {e}")))?
        .clone();
    if header.iter().all(str::is_empty) {
        return Err(Error::Input("probes CSV is empty".to_string()));
    }
    if let Some(name) = REQUIRED_COLUMNS
        .iter()
        .find(|&&name| !header.iter().any(|h| h == name))
    {
        return Err(Error::Input(format!("probes CSV has no column '{name}'")));
    }
    reader
        .deserialize()
        .map(|row| row.map_err(|e| Error::Input(describe_error(&e, &header))))
        .collect()
}

/// One-line description of a read error: line number and, for a bad value, the column name.
fn describe_error(e: &csv::Error, header: &csv::StringRecord) -> String {
    match e.kind() {
        csv::ErrorKind::Deserialize { pos, err } => {
            let line = pos.as_ref().map_or(0, |p| p.line());
            match err.field().and_then(|k| header.get(k as usize)) {
                Some(column) => format!("probes CSV line {line}: bad {column}: {}", err.kind()),
                None => format!("probes CSV line {line}: {}", err.kind()),
            }
        }
        _ => super::csv_error_line("probes CSV", e),
    }
}

#[cfg(test)]
mod tests {
    use super::super::temp_dir;
    use super::*;
    use std::fs;

    fn sample_row() -> ProbeRow {
        ProbeRow {
            time: 0.1 + 0.2,
            dt: 1.234_567_890_123e-5,
            pressure_drop: 3_456.789_012_345,
            bed_height: 0.123_456_789,
            max_solids_fraction: 0.6,
            parcels: 123_456_789,
            mass: 1.5e-20,
            elutriated_mass: 0.0,
            cg_iterations: 42,
            dt_limit: crate::state::DtLimit::SolidsViscosity,
        }
    }

    #[test]
    fn probes_csv_round_trip() {
        let dir = temp_dir("csv");
        fs::create_dir_all(&dir).unwrap();
        let p = dir.join("probes.csv");
        let row = sample_row();
        let big = ProbeRow {
            time: 4415.0,
            pressure_drop: 6.02e23,
            mass: f64::MIN_POSITIVE,
            elutriated_mass: f64::MAX,
            parcels: u64::MAX,
            ..row
        };
        let mut w = ProbeWriter::create(&p).unwrap();
        w.write_row(&row).unwrap();
        w.write_row(&big).unwrap();
        assert_eq!(w.rows(), &[row, big]);
        // Flushed after each row: readable while the writer is still open.
        let text = fs::read_to_string(&p).unwrap();
        let first = text.lines().next().unwrap();
        assert_eq!(
            first,
            "time,dt,pressure_drop,bed_height,max_solids_fraction,parcels,mass,elutriated_mass,cg_iterations,dt_limit"
        );
        assert_eq!(text.lines().count(), 3);
        // Bit-identical reals, not merely close ones.
        let back = parse_probes_csv(&text).unwrap();
        assert_eq!(back, vec![row, big]);
        for (a, b) in back.iter().zip([row, big]) {
            assert_eq!(a.dt.to_bits(), b.dt.to_bits());
            assert_eq!(a.mass.to_bits(), b.mass.to_bits());
        }
        drop(w);
        // create() starts a fresh file.
        let w = ProbeWriter::create(&p).unwrap();
        assert!(w.rows().is_empty());
        assert_eq!(fs::read_to_string(&p).unwrap().lines().count(), 1);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn serde_field_names_are_the_header() {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.serialize(ProbeRow::default()).unwrap();
        let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
        assert_eq!(text.lines().next().unwrap(), PROBE_COLUMNS.join(","));
    }

    #[test]
    fn parse_finds_columns_by_name() {
        let text = "\n extra , cg_iterations,parcels,time,dt,pressure_drop,bed_height,\
                    max_solids_fraction,mass,elutriated_mass\n\
                    x, 7, 9, 0.5, 1e-4, 4415, 0.2, 0.61, 1.5, 0\n\n";
        let rows = parse_probes_csv(text).unwrap();
        let want = ProbeRow {
            time: 0.5,
            dt: 1e-4,
            pressure_drop: 4415.0,
            bed_height: 0.2,
            max_solids_fraction: 0.61,
            parcels: 9,
            mass: 1.5,
            elutriated_mass: 0.0,
            cg_iterations: 7,
            // A file from before the column: the default.
            dt_limit: crate::state::DtLimit::DtMax,
        };
        assert_eq!(rows, vec![want]);
    }

    #[test]
    fn parse_errors_name_the_column_and_line() {
        assert!(parse_probes_csv("")
            .unwrap_err()
            .to_string()
            .contains("empty"));
        // A file of SPEC's columns (no dt_limit, which is optional when reading).
        let header = REQUIRED_COLUMNS.join(",");
        let no_mass = header.replace(",mass,", ",");
        let e = parse_probes_csv(&format!("{no_mass}\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("no column 'mass'"), "{e}");

        let good = "0.1,1e-5,10,0.2,0.6,5,1.5,0,3";
        let bad = "0.2,1e-5,10,0.2,0.6,5,heavy,0,3";
        let e = parse_probes_csv(&format!("{header}\n{good}\n{bad}\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 3") && e.contains("bad mass"), "{e}");
        let e = parse_probes_csv(&format!("{header}\n{good}\n0.2,1e-5,10,0.2,0.6,-5,1,0,3\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 3") && e.contains("bad parcels"), "{e}");
        let e = parse_probes_csv(&format!("{header}\n0.1,1e-5\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2"), "{e}");
        assert!(!e.contains('\n'), "{e}");
    }
}
