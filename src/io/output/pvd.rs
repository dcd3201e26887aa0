//! ParaView collection files (`.pvd`): one `DataSet` entry per output (its simulated time and
//! file), so ParaView opens a whole series at once with the right times. The file is rewritten
//! whole, atomically, after each output, so a killed run leaves a complete collection of the
//! files written so far.

use super::vtk::fmt_real;
use super::write_atomic;
use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// A `.pvd` collection and its entries, in time order.
#[derive(Clone, Debug)]
pub struct Collection {
    path: PathBuf,
    /// An XML comment atop the file (a run's id).
    comment: Option<String>,
    /// (simulated time (s), file path relative to the `.pvd`'s folder).
    entries: Vec<(f64, String)>,
}

impl Collection {
    /// A new, empty collection at `path` (nothing is written until the first [`push`]),
    /// headed by the XML comment `comment` (a run's id).
    ///
    /// [`push`]: Collection::push
    pub fn create(path: &Path, comment: Option<&str>) -> Collection {
        Collection {
            path: path.to_path_buf(),
            comment: comment.map(str::to_string),
            entries: Vec::new(),
        }
    }

    /// The collection at `path` as a restart finds it: entries after `until` (s; what a killed
    /// run wrote after its checkpoint) are dropped, so the continued run adds each time once.
    /// A missing file is an empty collection (the earlier run wrote none).
    pub fn resume(path: &Path, comment: Option<&str>, until: f64) -> Result<Collection> {
        let mut c = Collection::create(path, comment);
        let Ok(text) = std::fs::read_to_string(path) else {
            return Ok(c);
        };
        c.entries = parse_pvd(&text)
            .map_err(|e| Error::Output(format!("cannot continue '{}': {e}", path.display())))?;
        // The same slack as probes.csv's truncation: times are written in full (round-trip)
        // precision, so only an entry written after the checkpoint is past it.
        c.entries.retain(|(t, _)| *t <= until + 1e-12);
        Ok(c)
    }

    /// The time of the last entry (s).
    pub fn last_time(&self) -> Option<f64> {
        self.entries.last().map(|e| e.0)
    }

    pub fn entries(&self) -> &[(f64, String)] {
        &self.entries
    }

    /// Add an entry and rewrite the file atomically.
    pub fn push(&mut self, time: f64, file: &str) -> Result<()> {
        self.entries.push((time, file.to_string()));
        write_atomic(&self.path, self.text().as_bytes())
    }

    fn text(&self) -> String {
        let mut s = format!(
            "<?xml version=\"1.0\"?>\n{}<VTKFile type=\"Collection\" version=\"0.1\" \
             byte_order=\"LittleEndian\">\n  <Collection>\n",
            super::vtk_xml::xml_comment(self.comment.as_deref())
        );
        for (t, file) in &self.entries {
            s.push_str(&format!(
                "    <DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{file}\"/>\n",
                fmt_real(*t)
            ));
        }
        s.push_str("  </Collection>\n</VTKFile>\n");
        s
    }
}

/// The (timestep, file) of every `<DataSet .../>` of a collection this module wrote (one per
/// line); anything else on a `DataSet` line is an error naming the line.
pub fn parse_pvd(text: &str) -> std::result::Result<Vec<(f64, String)>, String> {
    let attr = |line: &str, key: &str| -> Option<String> {
        let start = line.find(&format!(" {key}=\""))? + key.len() + 3;
        let len = line[start..].find('"')?;
        Some(line[start..start + len].to_string())
    };
    let mut entries = Vec::new();
    for (k, line) in text.lines().enumerate() {
        if !line.trim_start().starts_with("<DataSet") {
            continue;
        }
        let time = attr(line, "timestep").and_then(|t| t.parse::<f64>().ok());
        match (time, attr(line, "file")) {
            (Some(t), Some(f)) => entries.push((t, f)),
            _ => {
                return Err(format!(
                    "line {}: a DataSet without a numeric timestep and a file",
                    k + 1
                ))
            }
        }
    }
    Ok(entries)
}

#[cfg(test)]
mod tests {
    use super::super::temp_dir;
    use super::*;

    #[test]
    fn push_rewrites_and_resume_drops_later_entries() {
        let dir = temp_dir("pvd");
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("fields.pvd");
        let mut c = Collection::create(&path, Some("run_id = x"));
        for (k, t) in [0.0, 0.1, 0.1 + 0.2, 0.4].iter().enumerate() {
            c.push(*t, &format!("vtk/fields_{k:06}.vti")).unwrap();
        }
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains("\n<!-- run_id = x -->\n<VTKFile"), "{text}");
        let back = parse_pvd(&text).unwrap();
        assert_eq!(back, c.entries(), "times round-trip exactly");
        let r = Collection::resume(&path, None, 0.1 + 0.2).unwrap();
        assert_eq!(r.entries(), &c.entries()[..3]);
        assert_eq!(r.last_time(), Some(0.1 + 0.2));
        let missing = Collection::resume(&dir.join("none.pvd"), None, 1.0).unwrap();
        assert!(missing.entries().is_empty());
        std::fs::write(&path, "<DataSet timestep=\"x\" file=\"a\"/>\n").unwrap();
        let e = Collection::resume(&path, None, 1.0)
            .unwrap_err()
            .to_string();
        assert!(e.contains("fields.pvd") && e.contains("line 1"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
