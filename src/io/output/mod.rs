//! Output writers (SPEC §8): the output folder, atomic whole-file writes and `summary.json`
//! here; the snapshot PNGs, the probes CSV, the legacy VTK file and the ParaView time series
//! (`vtk_xml` the `.vti`/`.vtp` bytes, `pvd` the collections, `vtk_series` what a run writes)
//! each in their own module, re-exported so callers name them as `output::...`.
//!
//! Every whole-file write goes through [`write_atomic`] (temporary file in the same folder, then
//! rename), so a run killed mid-write never leaves a truncated PNG, JSON or VTK file behind. The
//! probes CSV is the exception: it grows row by row and is flushed after each row, so a killed
//! run keeps every row written so far.

pub mod lock;
mod probes_csv;
pub mod pvd;
mod vtk;
pub mod vtk_series;
pub mod vtk_xml;

pub use self::lock::{lock_out_dir, OutDirLock, LOCK_FILE};
pub use self::probes_csv::{parse_probes_csv, ProbeRow, ProbeWriter, PROBE_COLUMNS};
pub use self::vtk::{write_vtk_cells, write_vtk_cells_titled};
pub use self::vtk_series::{VtkSeries, VtkSettings, VTK_DIR};

/// Drop the rows of a CSV file whose first column (a time, s) is after `until` (a restart: what
/// a killed run wrote after its checkpoint), atomically; the header stays. A missing file is
/// left missing.
pub fn truncate_csv_after(path: &Path, until: f64) -> Result<()> {
    let Ok(text) = std::fs::read_to_string(path) else {
        return Ok(());
    };
    let mut kept = String::with_capacity(text.len());
    let mut header_seen = false;
    for line in text.lines() {
        let time = line
            .split(',')
            .next()
            .and_then(|t| t.trim().parse::<f64>().ok());
        // `#` lines (the run id) come before the header and stay with it.
        let head = line.starts_with('#') || !header_seen;
        if head || time.is_some_and(|t| t <= until + 1e-12) {
            header_seen |= !line.starts_with('#');
            kept.push_str(line);
            kept.push('\n');
        }
    }
    write_atomic(path, kept.as_bytes())
}

/// The name under which a run's id appears in its files: `run_id = "…"` in a `#` comment of
/// case.toml (and of the checkpoint's case), a `# run_id = …` first line of every CSV file,
/// `"run_id"` in summary.json, a `<!-- run_id = … -->` comment of every VTK XML file (`.vti`,
/// `.vtp`, `.pvd`), the title line of fields.vtk and a PNG `tEXt` keyword of each PNG.
pub const RUN_ID_KEYWORD: &str = "run_id";

/// The text of a run-id comment line: `run_id = <id>` (a CSV writes it after `# `, a VTK XML
/// file inside `<!-- -->`).
pub fn run_id_comment(run_id: &str) -> String {
    format!("{RUN_ID_KEYWORD} = {run_id}")
}

/// A cell field as CSV, atomically: an optional `# <comment>` line (a run's id), then
/// `x,y,<name>` with one row per cell centre (m), in cell order.
pub fn write_cell_field_csv(
    path: &Path,
    comment: Option<&str>,
    g: &crate::grid::Grid,
    name: &str,
    values: &[f32],
) -> Result<()> {
    let rows = (0..g.n_cells()).map(|c| {
        let (i, j) = g.cell_ij(c);
        let (x, y) = g.cell_centre(i, j);
        (x, y, values[c])
    });
    write_csv_with_comment(path, comment, &["x", "y", name], rows)
}

/// A CSV read error as one line: a row of the wrong width names its line and both widths.
pub fn csv_error_line(source: &str, e: &csv::Error) -> String {
    match e.kind() {
        csv::ErrorKind::UnequalLengths {
            pos,
            expected_len,
            len,
        } => {
            let line = pos.as_ref().map_or(0, |p| p.line());
            format!("{source} line {line}: {len} cells, the header has {expected_len}")
        }
        _ => format!("{source}: {e}"),
    }
}

/// A whole CSV file, atomically: `header`, then one line per row (a tuple or a vector of
/// values, serialized by the `csv` crate: reals in their shortest exact form).
pub fn write_csv<R: serde::Serialize>(
    path: &Path,
    header: &[&str],
    rows: impl IntoIterator<Item = R>,
) -> Result<()> {
    write_csv_with_comment(path, None, header, rows)
}

/// [`write_csv`] with a first line `# <comment>` before the header (a run writes its run id
/// there; the crate's CSV readers, `fluidbed compare` and pandas with `comment="#"` skip it).
pub fn write_csv_with_comment<R: serde::Serialize>(
    path: &Path,
    comment: Option<&str>,
    header: &[&str],
    rows: impl IntoIterator<Item = R>,
) -> Result<()> {
    let fail = |e: &dyn std::fmt::Display| {
        Error::Output(format!("cannot write '{}': {e}", path.display()))
    };
    let mut bytes = Vec::new();
    if let Some(c) = comment {
        bytes.extend_from_slice(format!("# {}\n", c.replace(['\n', '\r'], " ")).as_bytes());
    }
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .from_writer(bytes);
    w.write_record(header).map_err(|e| fail(&e))?;
    for row in rows {
        w.serialize(row).map_err(|e| fail(&e))?;
    }
    write_atomic(path, &w.into_inner().map_err(|e| fail(&e))?)
}

use crate::{Error, Result};
use std::ffi::OsString;
use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Name of the snapshot subfolder inside the output folder.
pub const SNAPSHOT_DIR: &str = "snapshots";

/// Refuse an output folder a run cannot use, without touching it: a path that is not a folder,
/// or a non-empty folder without `force` (SPEC §8: no silent overwrite).
pub fn check_out_dir(dir: &Path, force: bool) -> Result<()> {
    if !dir.exists() {
        return Ok(());
    }
    if !dir.is_dir() {
        return Err(Error::Output(format!(
            "output path '{}' exists and is not a folder",
            dir.display()
        )));
    }
    let entries = fs::read_dir(dir).map_err(|e| {
        Error::Output(format!(
            "cannot read output folder '{}': {e}",
            dir.display()
        ))
    })?;
    // The lock file is the folder's owner (this run, by now), not an earlier run's output.
    let mut others = entries.flatten().filter(|e| e.file_name() != LOCK_FILE);
    if others.next().is_some() && !force {
        return Err(Error::Output(format!(
            "output folder '{}' exists and is not empty; pass --force to overwrite it",
            dir.display()
        )));
    }
    Ok(())
}

/// Files a run writes at the top of its folder (besides `fields.*`, the final fields in any
/// format, and hidden temporary files): what `--force` clears.
pub const RUN_FILES: &[&str] = &[
    "probes.csv",
    "summary.json",
    "case.toml",
    "checkpoint.bin",
    "fields.pvd",
    "parcels.pvd",
];

/// Subfolders a run writes, with the extensions of the files it writes there.
pub const RUN_FOLDERS: &[(&str, &[&str])] = &[
    (SNAPSHOT_DIR, &["png", "csv"]),
    ("probes", &["csv"]),
    ("statistics", &["csv", "png"]),
    (vtk_series::VTK_DIR, &["vti", "vtp"]),
];

/// Whether `name` is a temporary file of [`write_atomic`]: `.NAME.PID.N.tmp`.
pub fn is_temp_file(name: &str) -> bool {
    let Some(inner) = name.strip_prefix('.').and_then(|n| n.strip_suffix(".tmp")) else {
        return false;
    };
    let mut parts = inner.rsplitn(3, '.');
    let (n, pid, rest) = (parts.next(), parts.next(), parts.next());
    let digits =
        |s: Option<&str>| s.is_some_and(|s| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit()));
    digits(n) && digits(pid) && rest.is_some_and(|r| !r.is_empty())
}

/// Remove what an earlier run wrote in `dir` (a run owns its folder: a shorter rerun must not
/// leave the old run's later snapshots, nor a killed one the old summary beside new probes).
/// Only files a run writes go: [`RUN_FILES`], `fields.*`, the files of [`RUN_FOLDERS`] with
/// their extensions (the folder too once empty) and temporary files; anything else the user
/// keeps there stays. Returns how many files were removed.
pub fn clear_run_outputs(dir: &Path) -> Result<usize> {
    let mut removed = 0;
    let fail = |p: &Path, e: std::io::Error| {
        Error::Output(format!(
            "cannot clear the earlier run's '{}': {e}",
            p.display()
        ))
    };
    let mut remove = |p: &Path| -> Result<()> {
        match fs::remove_file(p) {
            Ok(()) => {
                removed += 1;
                Ok(())
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
            Err(e) => Err(fail(p, e)),
        }
    };
    for (name, path) in files_of(dir)? {
        let ours = RUN_FILES.contains(&name.as_str())
            || (name.starts_with("fields.") && path.is_file())
            || is_temp_file(&name);
        if ours {
            remove(&path)?;
        }
    }
    for (folder, extensions) in RUN_FOLDERS {
        let sub = dir.join(folder);
        if !sub.is_dir() {
            continue;
        }
        for (name, path) in files_of(&sub)? {
            let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
            if is_temp_file(&name) || (path.is_file() && extensions.contains(&ext)) {
                remove(&path)?;
            }
        }
        // Kept where the user left something there.
        let _ = fs::remove_dir(&sub);
    }
    Ok(removed)
}

/// Remove the temporary files of [`write_atomic`] that a killed run left in `dir` and its
/// [`RUN_FOLDERS`] (a restart: the folder's own writer is gone, so none is in use). Files of
/// this process are kept.
pub fn remove_stale_temp_files(dir: &Path) -> Result<usize> {
    let own = format!(".{}.", std::process::id());
    let mut removed = 0;
    let folders =
        std::iter::once(dir.to_path_buf()).chain(RUN_FOLDERS.iter().map(|(f, _)| dir.join(f)));
    for folder in folders.filter(|f| f.is_dir()) {
        for (name, path) in files_of(&folder)? {
            if is_temp_file(&name) && !name.contains(&own) && fs::remove_file(&path).is_ok() {
                removed += 1;
            }
        }
    }
    Ok(removed)
}

/// The entries of a folder as (file name, path); names that are not UTF-8 are skipped (a run
/// writes none).
fn files_of(dir: &Path) -> Result<Vec<(String, PathBuf)>> {
    let entries = fs::read_dir(dir)
        .map_err(|e| Error::Output(format!("cannot read '{}': {e}", dir.display())))?;
    Ok(entries
        .filter_map(|e| e.ok())
        .filter_map(|e| Some((e.file_name().into_string().ok()?, e.path())))
        .collect())
}

/// A PNG with a `tEXt` chunk (`keyword`, `text`: Latin-1) after its header, where image
/// viewers and `identify -verbose` show it.
pub fn png_with_text(png: &[u8], keyword: &str, text: &str) -> Vec<u8> {
    // Signature (8 bytes), then IHDR: length (4), type (4), 13 data bytes, CRC (4).
    const AFTER_IHDR: usize = 8 + 4 + 4 + 13 + 4;
    let mut data = Vec::with_capacity(4 + keyword.len() + 1 + text.len());
    data.extend_from_slice(b"tEXt");
    data.extend_from_slice(keyword.as_bytes());
    data.push(0);
    data.extend_from_slice(text.as_bytes());
    let mut out = Vec::with_capacity(png.len() + data.len() + 8);
    out.extend_from_slice(&png[..AFTER_IHDR.min(png.len())]);
    out.extend_from_slice(&((data.len() - 4) as u32).to_be_bytes());
    out.extend_from_slice(&data);
    out.extend_from_slice(&crc32(&data).to_be_bytes());
    out.extend_from_slice(&png[AFTER_IHDR.min(png.len())..]);
    out
}

/// CRC-32 (ISO 3309, the PNG chunk checksum), bit by bit: a chunk of a few dozen bytes.
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &b in bytes {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// Create the output folder `dir` and its `snapshots/` subfolder.
///
/// An existing non-empty folder is refused unless `force` is set (SPEC §8: no silent
/// overwrite). With `force`, existing files are left in place here: a new run clears what an
/// earlier one wrote with [`clear_run_outputs`] once it is known to start; a restart appends.
pub fn prepare_out_dir(dir: &Path, force: bool) -> Result<()> {
    check_out_dir(dir, force)?;
    let snapshots = dir.join(SNAPSHOT_DIR);
    fs::create_dir_all(&snapshots).map_err(|e| {
        Error::Output(format!(
            "cannot create output folder '{}': {e}",
            snapshots.display()
        ))
    })
}

/// Path of snapshot number `index` inside the output folder:
/// `snapshots/solids_fraction_NNNNNN.png` (SPEC §8).
pub fn snapshot_png_path(out_dir: &Path, index: usize) -> PathBuf {
    out_dir
        .join(SNAPSHOT_DIR)
        .join(format!("solids_fraction_{index:06}.png"))
}

/// Write `bytes` to `path` atomically: write a temporary file in the same folder, sync it, then
/// rename it over `path` (a rename within one file system is atomic). Readers see either the old
/// file or the complete new one, never a partial file. The temporary file is removed on failure.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = temp_path(path)?;
    let result = write_synced(&tmp, bytes).and_then(|()| fs::rename(&tmp, path));
    if let Err(e) = result {
        // Best effort: the temporary file may not even exist if creating it failed.
        let _ = fs::remove_file(&tmp);
        return Err(Error::Output(format!(
            "cannot write '{}': {e}",
            path.display()
        )));
    }
    Ok(())
}

/// A unique hidden sibling of `path`: `.NAME.PID.N.tmp`. The process id and a counter keep
/// concurrent writers (other processes, other threads) from sharing a temporary file.
fn temp_path(path: &Path) -> Result<PathBuf> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let name = path.file_name().ok_or_else(|| {
        Error::Output(format!(
            "cannot write '{}': not a file path",
            path.display()
        ))
    })?;
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let mut tmp_name = OsString::from(".");
    tmp_name.push(name);
    tmp_name.push(format!(".{}.{n}.tmp", std::process::id()));
    Ok(path.with_file_name(tmp_name))
}

fn write_synced(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let mut file = File::create(path)?;
    file.write_all(bytes)?;
    // Sync before the rename so a crash cannot leave a renamed but empty file.
    file.sync_all()
}

/// Write `value` as pretty-printed JSON (with a final newline) to `path`, atomically.
pub fn write_summary_json(path: &Path, value: &serde_json::Value) -> Result<()> {
    let mut text = serde_json::to_string_pretty(value)
        .map_err(|e| Error::Output(format!("cannot serialise '{}': {e}", path.display())))?;
    text.push('\n');
    write_atomic(path, text.as_bytes())
}

/// A fresh, unique folder under the system temp dir for one test (removed by the test when
/// done); shared by the tests of the submodules.
#[cfg(test)]
fn temp_dir(tag: &str) -> PathBuf {
    static N: AtomicU64 = AtomicU64::new(0);
    let n = N.fetch_add(1, Ordering::Relaxed);
    let dir =
        std::env::temp_dir().join(format!("fluidbed_output_{tag}_{}_{n}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    dir
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn out_dir_refuses_non_empty_without_force() {
        let dir = temp_dir("outdir");
        prepare_out_dir(&dir, false).expect("fresh folder");
        assert!(dir.join(SNAPSHOT_DIR).is_dir());
        // Holds only snapshots/ now: non-empty, so a second run needs --force.
        let err = prepare_out_dir(&dir, false).unwrap_err().to_string();
        assert!(
            err.contains("--force") && err.contains(&dir.display().to_string()),
            "{err}"
        );
        assert!(!err.contains('\n'));
        write_atomic(&dir.join("probes.csv"), b"old").unwrap();
        prepare_out_dir(&dir, true).expect("force accepts a non-empty folder");
        assert_eq!(fs::read(dir.join("probes.csv")).unwrap(), b"old");
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn temp_files_are_told_from_outputs() {
        assert!(is_temp_file(".summary.json.1234.0.tmp"));
        assert!(is_temp_file(".solids_fraction_000003.png.7.12.tmp"));
        for name in [
            "summary.json",
            ".summary.json.tmp",
            ".x.a.0.tmp",
            "..1.2.tmp",
            "a.1.2.tmp",
        ] {
            assert!(!is_temp_file(name), "{name}");
        }
    }

    /// A restart drops rows after its checkpoint; the `# run_id` line and the header stay.
    #[test]
    fn truncate_keeps_the_comment_and_the_header() {
        let dir = temp_dir("truncate");
        fs::create_dir_all(&dir).unwrap();
        let p = dir.join("probes.csv");
        fs::write(&p, "# run_id = x\ntime,a\n0,1\n0.5,2\n1,3\n").unwrap();
        truncate_csv_after(&p, 0.5).unwrap();
        assert_eq!(
            fs::read_to_string(&p).unwrap(),
            "# run_id = x\ntime,a\n0,1\n0.5,2\n"
        );
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn snapshot_path_is_numbered_inside_snapshots() {
        let p = snapshot_png_path(Path::new("out"), 42);
        assert_eq!(p, Path::new("out/snapshots/solids_fraction_000042.png"));
    }

    #[test]
    fn atomic_write_replaces_and_leaves_no_temp_files() {
        let dir = temp_dir("atomic");
        fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.json");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(fs::read(&p).unwrap(), b"two");
        assert_eq!(
            fs::read_dir(&dir).unwrap().count(),
            1,
            "temporary file left behind"
        );
        let missing = dir.join("no_such_folder").join("b.json");
        assert!(write_atomic(&missing, b"x")
            .unwrap_err()
            .to_string()
            .contains("b.json"));
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn summary_json_is_pretty_and_parses() {
        let dir = temp_dir("json");
        fs::create_dir_all(&dir).unwrap();
        let p = dir.join("summary.json");
        let v = serde_json::json!({ "case": "demo", "steps": 10, "warnings": [] });
        write_summary_json(&p, &v).unwrap();
        let text = fs::read_to_string(&p).unwrap();
        assert!(text.contains("\n  \"case\": \"demo\""));
        assert_eq!(serde_json::from_str::<serde_json::Value>(&text).unwrap(), v);
        fs::remove_dir_all(&dir).unwrap();
    }
}
