//! `fluidbed bench accuracy` end to end on a tiny sweep (the bubbling bed at 0.08 × its
//! resolution for 0.06 s, CPU only): every file is written with its columns, the reference
//! has no error against itself, runs are reused, and an existing summary is not replaced
//! without --force. The error measures themselves are tested on synthetic fields in
//! `src/bench/accuracy/metrics.rs`.

use std::path::Path;
use std::process::Command;

fn bench(out: &Path, force: bool) -> std::process::Output {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_fluidbed"));
    cmd.args([
        "bench", "accuracy", "--bed", "bubbling", "--no-gpu", "--scale", "0.08",
    ])
    .args([
        "--bubbling-end-time",
        "0.06",
        "--jobs",
        "2",
        "--quiet",
        "--out",
    ])
    .arg(out)
    .arg("--cases")
    .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join("cases"));
    if force {
        cmd.arg("--force");
    }
    cmd.output().expect("fluidbed runs")
}

#[test]
fn a_tiny_sweep_writes_every_file_and_reuses_its_runs() {
    let dir = std::env::temp_dir().join(format!("fluidbed-accuracy-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let first = bench(&dir, false);
    assert!(
        first.status.success(),
        "{}",
        String::from_utf8_lossy(&first.stderr)
    );

    let csv = std::fs::read_to_string(dir.join("accuracy.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for column in [
        "wall_s",
        "parcel_steps_per_s",
        "err_solids_fraction",
        "err_combined",
        "cg_tolerance",
    ] {
        assert!(header.contains(&column), "no {column} in {header:?}");
    }
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    // 2 references, the baseline, 2 grids, 2 parcel counts, 3 time steps, 1 tolerance, 2
    // other models and one convection scheme per extra scheme the build has.
    assert!(rows.len() >= 13, "{} rows", rows.len());
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let reference = rows.iter().find(|r| r[col("run")] == "reference").unwrap();
    assert_eq!(reference[col("err_combined")].parse::<f64>().unwrap(), 0.0);
    let baseline = rows.iter().find(|r| r[col("run")] == "baseline").unwrap();
    let e: f64 = baseline[col("err_combined")].parse().unwrap();
    assert!(e.is_finite() && e > 0.0, "baseline error {e}");

    let md = std::fs::read_to_string(dir.join("accuracy.md")).unwrap();
    assert!(
        md.contains("**10 % target:**") && md.contains("**3 % target:**"),
        "{md}"
    );
    assert!(md.contains("Noise floor"), "{md}");
    let png = std::fs::read(dir.join("accuracy_bubbling.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("accuracy.json")).unwrap()).unwrap();
    assert_eq!(json[0]["case"], "hernandez_bubbling");

    // An existing summary is kept without --force; with it the finished runs are reused.
    let again = bench(&dir, false);
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("--force"));
    let t = std::time::Instant::now();
    let reuse = bench(&dir, true);
    assert!(
        reuse.status.success(),
        "{}",
        String::from_utf8_lossy(&reuse.stderr)
    );
    // Reading back 13 runs takes well under a second; running them took many.
    assert!(
        t.elapsed().as_secs_f64() < 5.0,
        "not reused: {:?}",
        t.elapsed()
    );

    // --compare of two of the sweep's run folders gives the sweep's own numbers for that row.
    let runs = dir.join("runs");
    let compare = Command::new(env!("CARGO_BIN_EXE_fluidbed"))
        .args(["bench", "accuracy", "--bed", "bubbling", "--compare"])
        .arg(runs.join("bubbling_baseline"))
        .arg("--against")
        .arg(runs.join("bubbling_reference"))
        .output()
        .unwrap();
    assert!(
        compare.status.success(),
        "{}",
        String::from_utf8_lossy(&compare.stderr)
    );
    let text = String::from_utf8_lossy(&compare.stdout);
    let combined = format!("{:.2} %", 100.0 * e);
    assert!(
        text.contains(&format!(
            "combined (the largest, σ(Δp) left out): {combined}"
        )),
        "expected {combined} in {text}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
