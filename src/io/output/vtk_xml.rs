//! VTK XML files for ParaView time series: cell fields as image data (`.vti`) and parcels as
//! poly data (`.vtp`), binary in one raw appended block, little-endian, UInt64 block headers.
//!
//! A small writer of our own rather than `vtkio`: vtkio 0.6.3 (the last stable release, 2022)
//! writes only inline base64 (a third larger than raw), builds the whole model as a copy first
//! and depends on nom 3 and quick-xml 0.22, which rustc flags as to be rejected by a future
//! version, and its reader fails on raw appended data; its files are larger and slower to write
//! (`docs/paraview.md` has the comparison). The format is the one of VTK's "VTK XML file
//! formats" document; `tests/vtk_series.rs` reads it back with its own parser and, where
//! installed, VTK's.
//!
//! A run names itself in a comment after the XML declaration (`<!-- run_id = … -->`), which
//! every XML reader, VTK's included, skips.
//!
//! These functions only build bytes (no I/O), so the caller writes them atomically.

use super::vtk::fmt_real;

/// A 2D vector array on cells or points, written as three components (z = 0): ParaView draws
/// glyphs and stream lines only for 3-component vectors.
pub type Vectors<'a> = (&'a str, &'a [[f32; 2]]);
/// A scalar array on cells or points.
pub type Scalars<'a> = (&'a str, &'a [f32]);

/// The XML text and the appended binary block being built together: each array adds its
/// `DataArray` element (with the offset of its block) and its block (8-byte length + bytes).
struct Appended {
    xml: String,
    data: Vec<u8>,
}

impl Appended {
    fn new(kind: &str, comment: Option<&str>) -> Appended {
        Appended {
            xml: format!(
                "<?xml version=\"1.0\"?>\n{}<VTKFile type=\"{kind}\" version=\"1.0\" \
                 byte_order=\"LittleEndian\" header_type=\"UInt64\">\n",
                xml_comment(comment)
            ),
            data: Vec::new(),
        }
    }

    /// One `DataArray` of `components`-tuples; `bytes` are its little-endian values.
    fn array(&mut self, indent: &str, name: &str, ty: &str, components: usize, bytes: Vec<u8>) {
        self.xml.push_str(&format!(
            "{indent}<DataArray type=\"{ty}\" Name=\"{}\" NumberOfComponents=\"{components}\" \
             format=\"appended\" offset=\"{}\"/>\n",
            xml_name(name),
            self.data.len()
        ));
        self.data
            .extend_from_slice(&(bytes.len() as u64).to_le_bytes());
        self.data.extend_from_slice(&bytes);
    }

    fn scalars(&mut self, indent: &str, (name, v): Scalars) {
        self.array(indent, name, "Float32", 1, f32_bytes(v.iter().copied()));
    }

    fn vectors(&mut self, indent: &str, (name, v): Vectors) {
        let flat = v.iter().flat_map(|&[x, y]| [x, y, 0.0]);
        self.array(indent, name, "Float32", 3, f32_bytes(flat));
    }

    /// The simulated time as a `TimeValue` field (what ParaView shows for a single file; the
    /// `.pvd` gives the series its times).
    fn time(&mut self, time: f64) {
        self.xml.push_str(&format!(
            "    <FieldData>\n      <DataArray type=\"Float64\" Name=\"TimeValue\" \
             NumberOfTuples=\"1\" format=\"ascii\">{}</DataArray>\n    </FieldData>\n",
            fmt_real(time)
        ));
    }

    /// Close the XML and append the binary block: `_` marks its first byte.
    fn finish(mut self, closing: &str) -> Vec<u8> {
        self.xml.push_str(closing);
        self.xml.push_str("  <AppendedData encoding=\"raw\">\n   _");
        let mut out = self.xml.into_bytes();
        out.extend_from_slice(&self.data);
        out.extend_from_slice(b"\n  </AppendedData>\n</VTKFile>\n");
        out
    }
}

/// `<!-- comment -->` and a line break, or nothing; `--` (which may not appear inside an XML
/// comment) becomes `- -`.
pub fn xml_comment(comment: Option<&str>) -> String {
    comment.map_or(String::new(), |c| {
        let mut c = c.replace(['\n', '\r'], " ");
        while c.contains("--") {
            c = c.replace("--", "- -");
        }
        format!("<!-- {c} -->\n")
    })
}

fn f32_bytes(values: impl Iterator<Item = f32>) -> Vec<u8> {
    values.flat_map(f32::to_le_bytes).collect()
}

fn i32_bytes(values: impl Iterator<Item = i32>) -> Vec<u8> {
    values.flat_map(i32::to_le_bytes).collect()
}

/// Array names become XML attribute values: keep [A-Za-z0-9_-], replace the rest.
fn xml_name(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// A `.vti` file of cell data on the uniform `nx` × `ny` grid with cell size `dx` × `dy` (m),
/// its lower-left corner at the origin, one layer in z; every array has `nx*ny` entries in cell
/// order `i + j*nx` (VTK's order). The first scalar and vector arrays are the active ones.
/// `comment` (a run's id) goes in an XML comment atop the file.
pub fn image_data(
    comment: Option<&str>,
    nx: usize,
    ny: usize,
    [dx, dy]: [f32; 2],
    time: f64,
    scalars: &[Scalars],
    vectors: &[Vectors],
) -> Vec<u8> {
    let mut a = Appended::new("ImageData", comment);
    let extent = format!("0 {nx} 0 {ny} 0 0");
    a.xml.push_str(&format!(
        "  <ImageData WholeExtent=\"{extent}\" Origin=\"0 0 0\" Spacing=\"{} {} {}\">\n",
        fmt_real(dx),
        fmt_real(dy),
        fmt_real(dx)
    ));
    a.time(time);
    a.xml
        .push_str(&format!("    <Piece Extent=\"{extent}\">\n"));
    a.xml.push_str(&active("CellData", scalars, vectors));
    for s in scalars {
        a.scalars("        ", *s);
    }
    for v in vectors {
        a.vectors("        ", *v);
    }
    a.finish("      </CellData>\n    </Piece>\n  </ImageData>\n")
}

/// A `.vtp` file of points (m, z = 0) with point data, each point also a vertex cell so that
/// ParaView's default Surface representation draws it. `comment` as for [`image_data`].
pub fn poly_data(
    comment: Option<&str>,
    time: f64,
    points: &[[f32; 2]],
    scalars: &[Scalars],
    vectors: &[Vectors],
) -> Vec<u8> {
    let n = points.len();
    let mut a = Appended::new("PolyData", comment);
    a.xml.push_str("  <PolyData>\n");
    a.time(time);
    a.xml.push_str(&format!(
        "    <Piece NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\" NumberOfLines=\"0\" \
         NumberOfStrips=\"0\" NumberOfPolys=\"0\">\n"
    ));
    a.xml.push_str(&active("PointData", scalars, vectors));
    for s in scalars {
        a.scalars("        ", *s);
    }
    for v in vectors {
        a.vectors("        ", *v);
    }
    a.xml.push_str("      </PointData>\n      <Points>\n");
    a.vectors("        ", ("points", points));
    a.xml.push_str("      </Points>\n      <Verts>\n");
    // Int32 indices: 4 bytes a parcel less than Int64, and bed.parcels is far below 2^31.
    a.array(
        "        ",
        "connectivity",
        "Int32",
        1,
        i32_bytes(0..n as i32),
    );
    a.array("        ", "offsets", "Int32", 1, i32_bytes(1..=n as i32));
    a.finish("      </Verts>\n    </Piece>\n  </PolyData>\n")
}

/// The opening tag of a data section, naming its first scalar and vector arrays as active.
fn active(tag: &str, scalars: &[Scalars], vectors: &[Vectors]) -> String {
    let mut s = format!("      <{tag}");
    if let Some((name, _)) = scalars.first() {
        s.push_str(&format!(" Scalars=\"{}\"", xml_name(name)));
    }
    if let Some((name, _)) = vectors.first() {
        s.push_str(&format!(" Vectors=\"{}\"", xml_name(name)));
    }
    s.push_str(">\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The appended block starts after `_` and each array's offset points at its length word.
    #[test]
    fn offsets_point_at_length_words() {
        let eps = [0.1f32, 0.2, 0.3, 0.4, 0.5, 0.6];
        let vel = [[1.0f32, -2.0]; 6];
        let bytes = image_data(
            None,
            3,
            2,
            [0.01, 0.02],
            0.5,
            &[("eps", &eps)],
            &[("v", &vel)],
        );
        let marker = b"encoding=\"raw\">\n   _";
        let start = bytes
            .windows(marker.len())
            .position(|w| w == marker)
            .unwrap()
            + marker.len();
        let text = String::from_utf8_lossy(&bytes[..start]);
        assert!(text.contains("WholeExtent=\"0 3 0 2 0 0\""), "{text}");
        assert!(text.contains("Spacing=\"0.01 0.02 0.01\""), "{text}");
        assert!(text.contains(">0.5</DataArray>"), "{text}");
        let word = |at: usize| u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap());
        // Offset 0: six f32; then offset 8 + 24: six 3-vectors.
        assert_eq!(word(start), 24);
        assert!(text.contains("offset=\"32\""), "{text}");
        assert_eq!(word(start + 32), 72);
        let y = f32::from_le_bytes(bytes[start + 40 + 4..start + 40 + 8].try_into().unwrap());
        assert_eq!(y, -2.0);
    }

    #[test]
    fn poly_data_counts_points_and_verts() {
        let pos = [[0.1f32, 0.2], [0.3, 0.4]];
        let bytes = poly_data(
            Some("run_id = a--b"),
            1.0,
            &pos,
            &[("diameter", &[5e-4, 5e-4])],
            &[],
        );
        let text = String::from_utf8_lossy(&bytes);
        assert!(text.starts_with("<?xml version=\"1.0\"?>\n<!-- run_id = a- -b -->\n<VTKFile"));
        assert!(text.contains("NumberOfPoints=\"2\" NumberOfVerts=\"2\""));
        assert!(text.contains("<PointData Scalars=\"diameter\">"));
        assert!(text.ends_with("</AppendedData>\n</VTKFile>\n"));
    }
}
