//! The ParaView time series (issue 14): `fluidbed run` writes `fields.pvd` / `parcels.pvd` and
//! their `.vti` / `.vtp` files; read back here with a parser of the VTK XML format written for
//! this test (not the writer's code), they have the grid's dimensions, the outputs' times and
//! the values of the state the run ended with (its final checkpoint). A restarted run's
//! collections list each output once and equal the uninterrupted run's, byte for byte.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;

mod common;

fn case_text() -> String {
    common::small_column_case(
        "vtk_series",
        r#"[output]
interval = 0.01
snapshots = false
checkpoint_interval = 0.05
vtk_parcels = true
"#,
    )
}

fn fluidbed(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_fluidbed"))
        .args(args)
        .output()
        .expect("fluidbed runs")
}

/// `fluidbed run` of `case` on the CPU to `end` s into `out` (optionally from a checkpoint).
fn run(case: &Path, end: &str, out: &Path, extra: &[&str]) {
    let mut args = vec!["run", case.to_str().unwrap(), "--backend", "cpu", "--quiet"];
    args.extend(["--end-time", end, "--out", out.to_str().unwrap(), "--force"]);
    args.extend(extra);
    let o = fluidbed(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn case_file(dir: &Path, text: &str) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let case = dir.join("case.toml");
    std::fs::write(&case, text).unwrap();
    case
}

/// The value of attribute `key` in the XML element text `elem`.
fn attr<'a>(elem: &'a str, key: &str) -> Option<&'a str> {
    let pat = format!(" {key}=\"");
    let start = elem.find(&pat)? + pat.len();
    Some(&elem[start..start + elem[start..].find('"')?])
}

/// A VTK XML file with one raw appended block: its header text, and each appended
/// `DataArray` by name as (type, components, bytes).
struct VtkFile {
    header: String,
    arrays: HashMap<String, (String, usize, Vec<u8>)>,
}

fn read_vtk(path: &Path) -> VtkFile {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let marker = b"<AppendedData encoding=\"raw\">";
    let at = bytes
        .windows(marker.len())
        .position(|w| w == marker)
        .expect("a raw AppendedData element");
    let underscore = at + bytes[at..].iter().position(|&b| b == b'_').unwrap();
    let data = &bytes[underscore + 1..];
    let header = String::from_utf8(bytes[..at].to_vec()).unwrap();
    assert!(header.contains("byte_order=\"LittleEndian\" header_type=\"UInt64\""));
    let mut arrays = HashMap::new();
    for elem in header.split("<DataArray").skip(1) {
        let elem = &elem[..elem.find("/>").or(elem.find('>')).unwrap()];
        if attr(elem, "format") != Some("appended") {
            continue;
        }
        let offset: usize = attr(elem, "offset").unwrap().parse().unwrap();
        let len = u64::from_le_bytes(data[offset..offset + 8].try_into().unwrap()) as usize;
        let name = attr(elem, "Name").unwrap_or("").to_string();
        let ty = attr(elem, "type").unwrap().to_string();
        let comps = attr(elem, "NumberOfComponents").unwrap().parse().unwrap();
        let values = data[offset + 8..offset + 8 + len].to_vec();
        arrays.insert(name, (ty, comps, values));
    }
    VtkFile { header, arrays }
}

impl VtkFile {
    fn f32s(&self, name: &str, comps: usize) -> Vec<f32> {
        let (ty, c, bytes) = &self.arrays[name];
        assert_eq!((ty.as_str(), *c), ("Float32", comps), "{name}");
        bytes
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes(b.try_into().unwrap()))
            .collect()
    }
    fn time(&self) -> f64 {
        let s = self.header.split("Name=\"TimeValue\"").nth(1).unwrap();
        let s = &s[s.find('>').unwrap() + 1..];
        s[..s.find('<').unwrap()].trim().parse().unwrap()
    }
}

/// (timestep, file) of each DataSet of a `.pvd`.
fn read_pvd(path: &Path) -> Vec<(f64, String)> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(text.contains("<VTKFile type=\"Collection\""));
    text.split("<DataSet")
        .skip(1)
        .map(|e| {
            let t = attr(e, "timestep").unwrap().parse().unwrap();
            (t, attr(e, "file").unwrap().to_string())
        })
        .collect()
}

fn probe_times(out: &Path) -> Vec<f64> {
    let text = std::fs::read_to_string(out.join("probes.csv")).unwrap();
    let rows = fluidbed::io::output::parse_probes_csv(&text).unwrap();
    rows.iter().map(|r| r.time).collect()
}

#[test]
fn series_parse_back_with_dimensions_times_and_values() {
    let dir = common::temp_out_dir("vtk_series");
    let case = case_file(&dir, &case_text());
    let out = dir.join("out");
    run(&case, "0.05", &out, &[]);
    let fields = read_pvd(&out.join("fields.pvd"));
    let parcels = read_pvd(&out.join("parcels.pvd"));
    // One entry per output (every output: vtk_interval = 0), at the probes' times exactly.
    let times = probe_times(&out);
    assert_eq!(times.len(), 6, "outputs at 0, 0.01, ..., 0.05 s");
    assert_eq!(fields.iter().map(|e| e.0).collect::<Vec<_>>(), times);
    assert_eq!(parcels.iter().map(|e| e.0).collect::<Vec<_>>(), times);
    assert_eq!(fields[2].1, "vtk/fields_000002.vti");
    for (t, file) in fields.iter().chain(&parcels) {
        assert_eq!(read_vtk(&out.join(file)).time(), *t, "{file}");
    }
    // The last files hold the state of the final checkpoint (written at the same output).
    let c = fluidbed::io::checkpoint::Checkpoint::read(&out.join("checkpoint.bin")).unwrap();
    let (f, p) = (&c.fields, &c.parcels);
    let vti = read_vtk(&out.join(&fields.last().unwrap().1));
    assert!(vti.header.contains("WholeExtent=\"0 10 0 20 0 0\""));
    assert!(vti.header.contains("Spacing=\"0.01 0.01 0.01\""));
    assert_eq!(vti.f32s("solids_fraction", 1), f.solids_fraction);
    assert_eq!(vti.f32s("pressure", 1), f.pressure);
    assert_eq!(vti.f32s("granular_temperature", 1), f.granular_temperature);
    assert_eq!(
        vti.f32s("isotropic_solid_stress", 1),
        f.isotropic_solid_stress
    );
    let vp = vti.f32s("solids_velocity", 3);
    assert_eq!(vp.len(), 3 * 200);
    for (c, v) in f.solids_velocity.iter().enumerate() {
        assert_eq!([vp[3 * c], vp[3 * c + 1], vp[3 * c + 2]], [v[0], v[1], 0.0]);
    }
    // Gas velocity at cell (i, j): the mean of its west/east and south/north faces.
    let ug = vti.f32s("gas_velocity", 3);
    let (i, j) = (4, 3);
    let c = i + 10 * j;
    let u = 0.5 * (f.gas_velocity_x[i + 11 * j] + f.gas_velocity_x[i + 1 + 11 * j]);
    let v = 0.5 * (f.gas_velocity_y[i + 10 * j] + f.gas_velocity_y[i + 10 * (j + 1)]);
    assert_eq!([ug[3 * c], ug[3 * c + 1]], [u, v]);
    assert!(
        u != 0.0 || v != 0.0,
        "a fluidized bed has gas moving at cell (4, 3)"
    );
    // Parcels: the alive ones, in order, with position, velocity and the particle diameter.
    let vtp = read_vtk(&out.join(&parcels.last().unwrap().1));
    let alive: Vec<usize> = (0..p.pos.len()).filter(|&k| p.alive[k] != 0).collect();
    let n = alive.len();
    assert!(vtp
        .header
        .contains(&format!("NumberOfPoints=\"{n}\" NumberOfVerts=\"{n}\"")));
    let pos = vtp.f32s("points", 3);
    let vel = vtp.f32s("velocity", 3);
    for (q, &k) in alive.iter().enumerate() {
        assert_eq!([pos[3 * q], pos[3 * q + 1]], p.pos[k]);
        assert_eq!([vel[3 * q], vel[3 * q + 1]], p.vel[k]);
    }
    assert!(vtp.f32s("diameter", 1).iter().all(|&d| d == 500e-6));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// VTK's own readers (python3-vtk9, where installed) open every file of the series: the check
/// that ParaView, which uses the same readers, will. Skipped with a note where the module is
/// missing (it is a Debian package, not a Rust dependency), unless FLUIDBED_REQUIRE_VTK=1.
#[test]
fn vtk_readers_accept_the_series() {
    let python = "/usr/bin/python3";
    let has_vtk = Command::new(python)
        .args(["-c", "import vtkmodules.vtkIOXML, numpy"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !has_vtk {
        // CI installs the module and sets FLUIDBED_REQUIRE_VTK=1 (.ci/run): there a missing
        // module is a failure, not a skip.
        let required = std::env::var("FLUIDBED_REQUIRE_VTK").is_ok_and(|v| v == "1");
        assert!(
            !required,
            "FLUIDBED_REQUIRE_VTK=1 but {python} cannot import vtkmodules and numpy"
        );
        eprintln!("skipped: no python3-vtk9 (apt-get install python3-vtk9 python3-numpy)");
        return;
    }
    let dir = common::temp_out_dir("vtk_readers");
    let case = case_file(&dir, &case_text());
    let out = dir.join("out");
    run(&case, "0.02", &out, &[]);
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/vtk_read.py");
    let o = Command::new(python)
        .arg(&script)
        .arg(&out)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{text}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert_eq!(text.matches("dims (11, 21, 1)").count(), 3, "{text}");
    assert_eq!(text.matches("n 2000 verts 2000").count(), 3, "{text}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn vtk_interval_thins_the_series_and_parcels_are_off_by_default() {
    let dir = common::temp_out_dir("vtk_interval");
    let text = case_text().replace("vtk_parcels = true", "vtk_interval = 0.02");
    let case = case_file(&dir, &text);
    let out = dir.join("out");
    run(&case, "0.05", &out, &[]);
    let times: Vec<f64> = read_pvd(&out.join("fields.pvd"))
        .iter()
        .map(|e| e.0)
        .collect();
    let all = probe_times(&out);
    // Outputs 0, 0.01, ..., 0.05: the first, then the first at or after 0.02 and 0.04.
    assert_eq!(times, [all[0], all[2], all[4]]);
    assert!(!out.join("parcels.pvd").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn restart_continues_the_collections_without_duplicates() {
    let dir = common::temp_out_dir("vtk_restart");
    let case = case_file(&dir, &case_text());
    let (a, b) = (dir.join("a"), dir.join("b"));
    run(&case, "0.05", &a, &[]);
    let saved = dir.join("checkpoint_0.05.bin");
    std::fs::copy(a.join("checkpoint.bin"), &saved).unwrap();
    // A run that went on to 0.08 s and was lost: its later .pvd entries must go.
    run(
        &case,
        "0.08",
        &a,
        &["--restart", a.join("checkpoint.bin").to_str().unwrap()],
    );
    std::fs::copy(&saved, a.join("checkpoint.bin")).unwrap();
    run(
        &case,
        "0.1",
        &a,
        &["--restart", a.join("checkpoint.bin").to_str().unwrap()],
    );
    run(&case, "0.1", &b, &[]);
    // Two runs: each file names its own run (an XML comment), which is all that may differ.
    let id = |dir: &Path| -> String {
        let s = std::fs::read_to_string(dir.join("summary.json")).unwrap();
        let v: serde_json::Value = serde_json::from_str(&s).unwrap();
        v["run_id"].as_str().unwrap().to_string()
    };
    let (id_a, id_b) = (id(&a), id(&b));
    assert_ne!(id_a, id_b);
    let without_id = |bytes: Vec<u8>, id: &str| -> Vec<u8> {
        let at = bytes
            .windows(id.len())
            .position(|w| w == id.as_bytes())
            .expect("the file names its run");
        [&bytes[..at], &bytes[at + id.len()..]].concat()
    };
    for pvd in ["fields.pvd", "parcels.pvd"] {
        let (x, y) = (read_pvd(&a.join(pvd)), read_pvd(&b.join(pvd)));
        assert_eq!(
            x.len(),
            11,
            "{pvd}: outputs at 0, 0.01, ..., 0.1 s, each once"
        );
        assert_eq!(x, y, "{pvd}");
        for (_, file) in &x {
            let same = without_id(std::fs::read(a.join(file)).unwrap(), &id_a)
                == without_id(std::fs::read(b.join(file)).unwrap(), &id_b);
            assert!(
                same,
                "{file} differs after the restart (CPU runs are bit for bit)"
            );
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Size and write time of one full-size output of the bubbling bed (90 × 140 cells, 250 000
/// parcels, the state after the start-up), fields and parcels, through the atomic write the
/// run uses (fsync included). A measurement, not a check:
/// `cargo test --release --test vtk_series -- --ignored --nocapture`.
#[test]
#[ignore]
fn full_size_output_size_and_write_time() {
    use fluidbed::io::output::{vtk_series, write_atomic};
    use fluidbed::solver::{case_grid, Solver};
    use std::time::Instant;
    let case = common::shipped_case("hernandez_bubbling.toml", &[]);
    let g = case_grid(&case);
    let params = fluidbed::params::Params::from_case(&case, &g);
    let backend = fluidbed::cpu::CpuBackend::new(params);
    let mut solver = Solver::new(&case, backend, &fluidbed::init::seed_parcels(&case)).unwrap();
    let (mut p, mut f) = Default::default();
    solver.download(&mut p, &mut f).unwrap();
    let dir = common::temp_out_dir("vtk_full_size");
    std::fs::create_dir_all(&dir).unwrap();
    let d = case.particles.diameter as f32;
    let time = |what: &str, write: &dyn Fn() -> PathBuf| {
        let mut best = f64::INFINITY;
        for _ in 0..5 {
            let t = Instant::now();
            let path = write();
            best = best.min(t.elapsed().as_secs_f64());
            if best.is_finite() {
                let size = std::fs::metadata(&path).unwrap().len();
                println!("{what}: {size} bytes");
            }
        }
        println!("{what}: best of 5 {:.1} ms", 1e3 * best);
    };
    time("fields .vti", &|| {
        let path = dir.join("f.vti");
        write_atomic(
            &path,
            &vtk_series::fields_vti(Some("run_id = bench"), &g, &f, 0.0),
        )
        .unwrap();
        path
    });
    time("parcels .vtp", &|| {
        let path = dir.join("p.vtp");
        write_atomic(
            &path,
            &vtk_series::parcels_vtp(Some("run_id = bench"), &p, d, 0.0),
        )
        .unwrap();
        path
    });
    time("legacy ASCII fields.vtk", &|| {
        let path = dir.join("fields.vtk");
        fluidbed::run::write_fields_vtk(&path, &case, &f, "bench").unwrap();
        path
    });
    std::fs::remove_dir_all(&dir).unwrap();
}
