//! Legacy ASCII VTK (`STRUCTURED_POINTS`) files of cell fields for ParaView and VisIt, and the
//! round-trip number formatting they need.

use crate::{Error, Result};
use std::fmt::{Display, LowerExp};
use std::path::Path;

use super::write_atomic;

/// Write cell data on the uniform `nx` x `ny` grid as a legacy ASCII VTK `STRUCTURED_POINTS`
/// file (ParaView, VisIt), atomically.
///
/// * `dx`, `dy`: cell size (m); the grid starts at the origin, `z` is one flat layer.
/// * `fields`: named scalar cell fields, `vectors`: named 2D cell vectors (written with z = 0),
///   each of length `nx*ny`, index `i + j*nx` (the VTK cell order). Characters that VTK does not
///   accept in names (spaces, ...) become '_'.
pub fn write_vtk_cells(
    path: &Path,
    nx: usize,
    ny: usize,
    dx: f32,
    dy: f32,
    fields: &[(&str, &[f32])],
    vectors: &[(&str, &[[f32; 2]])],
) -> Result<()> {
    write_vtk_cells_titled(path, "fluidbed cell data", nx, ny, dx, dy, fields, vectors)
}

/// [`write_vtk_cells`] with `title` as the header's title line (one line, at most 256
/// characters in the format; a run puts its run id there).
#[allow(clippy::too_many_arguments)]
pub fn write_vtk_cells_titled(
    path: &Path,
    title: &str,
    nx: usize,
    ny: usize,
    dx: f32,
    dy: f32,
    fields: &[(&str, &[f32])],
    vectors: &[(&str, &[[f32; 2]])],
) -> Result<()> {
    let err = |msg: String| format!("cannot write '{}': {msg}", path.display());
    if nx == 0 || ny == 0 || !(dx > 0.0 && dy > 0.0 && dx.is_finite() && dy.is_finite()) {
        return Err(Error::Output(err(format!(
            "bad grid {nx}x{ny}, dx = {dx}, dy = {dy}"
        ))));
    }
    let n = nx * ny;
    let lengths = fields.iter().map(|(name, f)| (*name, f.len()));
    let lengths = lengths.chain(vectors.iter().map(|(name, v)| (*name, v.len())));
    for (name, len) in lengths {
        if len != n {
            return Err(Error::Output(err(format!(
                "field '{name}' has {len} values, expected {n}"
            ))));
        }
    }
    let mut out = vtk_header(title, nx, ny, dx, dy);
    for (name, values) in fields {
        out.push_str(&format!(
            "SCALARS {} float 1\nLOOKUP_TABLE default\n",
            vtk_name(name)
        ));
        for &v in values.iter() {
            out.push_str(&fmt_real(v));
            out.push('\n');
        }
    }
    for (name, values) in vectors {
        out.push_str(&format!("VECTORS {} float\n", vtk_name(name)));
        for &[vx, vy] in values.iter() {
            out.push_str(&format!("{} {} 0\n", fmt_real(vx), fmt_real(vy)));
        }
    }
    write_atomic(path, out.as_bytes())
}

/// Header through `CELL_DATA`: nx*ny cells need (nx+1) x (ny+1) points.
fn vtk_header(title: &str, nx: usize, ny: usize, dx: f32, dy: f32) -> String {
    let title: String = title.replace(['\n', '\r'], " ").chars().take(256).collect();
    format!(
        "# vtk DataFile Version 3.0\n\
         {title}\n\
         ASCII\n\
         DATASET STRUCTURED_POINTS\n\
         DIMENSIONS {} {} 1\n\
         ORIGIN 0 0 0\n\
         SPACING {} {} 1\n\
         CELL_DATA {}\n",
        nx + 1,
        ny + 1,
        fmt_real(dx),
        fmt_real(dy),
        nx * ny
    )
}

/// VTK array names are whitespace-delimited tokens: keep [A-Za-z0-9_-], replace the rest.
fn vtk_name(name: &str) -> String {
    let s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() {
        "field".to_string()
    } else {
        s
    }
}

/// Format a real number so it parses back to the same value (Rust's shortest round-trip
/// representation), plain in the usual range and in exponent notation for very small or large
/// magnitudes (plain notation would print hundreds of digits there).
pub(super) fn fmt_real<T: Display + LowerExp + Copy + Into<f64>>(x: T) -> String {
    let a = x.into().abs();
    if a == 0.0 || !a.is_finite() || (1e-4..1e15).contains(&a) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

#[cfg(test)]
mod tests {
    use super::super::temp_dir;
    use super::*;
    use std::fs;

    #[test]
    fn vtk_header_and_counts() {
        let dir = temp_dir("vtk");
        fs::create_dir_all(&dir).unwrap();
        let p = dir.join("cells.vtk");
        let (nx, ny) = (3, 2);
        let eps: Vec<f32> = (0..6).map(|k| k as f32 * 0.1).collect();
        let vel = vec![[1.0f32, -2.0]; 6];
        let fields: [(&str, &[f32]); 1] = [("solids fraction", &eps)];
        let vectors: [(&str, &[[f32; 2]]); 1] = [("gas_velocity", &vel)];
        write_vtk_cells(&p, nx, ny, 0.01, 0.02, &fields, &vectors).unwrap();
        let text = fs::read_to_string(&p).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "# vtk DataFile Version 3.0");
        assert_eq!(lines[2], "ASCII");
        assert_eq!(lines[3], "DATASET STRUCTURED_POINTS");
        assert_eq!(lines[4], "DIMENSIONS 4 3 1");
        assert_eq!(lines[6], "SPACING 0.01 0.02 1");
        assert_eq!(lines[7], "CELL_DATA 6");
        assert_eq!(lines[8], "SCALARS solids_fraction float 1");
        assert_eq!(lines[9], "LOOKUP_TABLE default");
        assert_eq!(lines[10].parse::<f32>().unwrap(), 0.0);
        assert_eq!(lines[15].parse::<f32>().unwrap(), eps[5]);
        assert_eq!(lines[16], "VECTORS gas_velocity float");
        assert_eq!(&lines[17..], &["1 -2 0"; 6]);
        let short: [(&str, &[f32]); 1] = [("eps", &eps[..5])];
        assert!(write_vtk_cells(&p, nx, ny, 0.01, 0.02, &short, &[]).is_err());
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn reals_round_trip_and_stay_short() {
        for x in [0.0, 1.0, -2.5, 1e-30, 6.02e23, 0.1 + 0.2, f64::MIN_POSITIVE] {
            let s = fmt_real(x);
            assert_eq!(s.parse::<f64>().unwrap(), x, "{s}");
            assert!(s.len() < 30, "{s}");
        }
        assert_eq!(fmt_real(1.5e-7f32), "1.5e-7");
        assert_eq!(fmt_real(0.25f32), "0.25");
    }
}
