//! A CSV of numbers read as columns by header name: how the report and the accuracy sweep read
//! the files a run wrote (`statistics/*.csv`, `probes.csv`, `probes/*.csv`).

use crate::{Error, Result};
use std::path::Path;

/// The rows of a numeric CSV under its header. `#` lines (the run id atop each CSV a run
/// writes) are comments; a cell that is not a number, or missing from a short row, is NaN.
pub struct Table {
    header: Vec<String>,
    rows: Vec<Vec<f64>>,
}

impl Table {
    pub fn read(path: &Path) -> Result<Table> {
        let fail =
            |e: &dyn std::fmt::Display| Error::Input(format!("reading '{}': {e}", path.display()));
        let mut r = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .flexible(true)
            .from_path(path)
            .map_err(|e| fail(&e))?;
        let header = r
            .headers()
            .map_err(|e| fail(&e))?
            .iter()
            .map(|h| h.trim().to_string())
            .collect();
        let mut rows = Vec::new();
        for rec in r.records() {
            let rec = rec.map_err(|e| fail(&e))?;
            rows.push(
                rec.iter()
                    .map(|v| v.trim().parse::<f64>().unwrap_or(f64::NAN))
                    .collect(),
            );
        }
        Ok(Table { header, rows })
    }

    /// The column under `name`; an error naming the columns there are if none is.
    pub fn column(&self, name: &str) -> Result<Vec<f64>> {
        let k =
            self.header.iter().position(|h| h == name).ok_or_else(|| {
                Error::Input(format!("no column {name} (have {:?})", self.header))
            })?;
        Ok(self
            .rows
            .iter()
            .map(|r| r.get(k).copied().unwrap_or(f64::NAN))
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_by_name_with_comments_short_rows_and_text() {
        let dir = std::env::temp_dir().join(format!("fluidbed_table_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("t.csv");
        std::fs::write(
            &path,
            "# run_id = x\ntime, value\n0.5,1\n# note\n1.0,abc\n1.5\n",
        )
        .unwrap();
        let t = Table::read(&path).unwrap();
        assert_eq!(t.column("time").unwrap(), vec![0.5, 1.0, 1.5]);
        let v = t.column("value").unwrap();
        assert_eq!(v[0], 1.0);
        assert!(v[1].is_nan() && v[2].is_nan());
        let err = t.column("pressure").unwrap_err().to_string();
        assert!(err.contains("no column pressure"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
