//! What `fluidbed run` writes for the statistics and the probes (issue 11), end to end on the
//! CPU backend with a small case: the files exist with their columns, the sample count follows
//! `[statistics]`, a line probe's profile has one row per point, and bad probes are refused with
//! one line before any work.

use std::path::Path;
use std::process::Command;

mod common;

fn case_text() -> String {
    common::small_column_case(
        "statistics_outputs",
        r#"[output]
end_time = 0.1
interval = 0.02
snapshots = false
[statistics]
start = 0.02
interval = 0.01
[[probe]]
name = "lateral"
from = [0.0, 0.04]
to = [0.1, 0.04]
points = 11
[[probe]]
name = "spot"
at = [0.05, 0.02]
"#,
    )
}

fn run(dir: &Path, case_text: &str) -> std::process::Output {
    std::fs::create_dir_all(dir).unwrap();
    let case = dir.join("case.toml");
    std::fs::write(&case, case_text).unwrap();
    Command::new(env!("CARGO_BIN_EXE_fluidbed"))
        .args([
            "run",
            case.to_str().unwrap(),
            "--backend",
            "cpu",
            "--quiet",
            "--force",
        ])
        .args(["--out", dir.join("out").to_str().unwrap()])
        .output()
        .expect("fluidbed runs")
}

/// The header row (after a `# run_id` comment line, where there is one).
fn header(path: &Path) -> String {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .lines()
        .find(|l| !l.starts_with('#'))
        .unwrap()
        .to_string()
}

/// Data rows: the lines after the header, `#` comment lines (the run id) not counted.
fn rows(path: &Path) -> usize {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines().filter(|l| !l.starts_with('#')).count() - 1
}

#[test]
fn statistics_and_probe_files() {
    let dir = common::temp_out_dir("run_outputs");
    let out = run(&dir, &case_text());
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let o = dir.join("out");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(o.join("summary.json")).unwrap()).unwrap();
    let st = &summary["statistics"];
    // Samples at 0.02, 0.03, …, 0.10 s (the first step at or after each time): 9, or 8 when the
    // last step ends just short of 0.1 s.
    let samples = st["samples"].as_u64().unwrap();
    assert!((8..=9).contains(&samples), "{st}");
    assert!(st["pressure_drop_mean"].as_f64().unwrap() > 0.0, "{st}");
    assert!(st["pressure_drop_std"].as_f64().unwrap() >= 0.0, "{st}");
    // Every step's Δt bound is counted once, and probes.csv names the bound of each row.
    let limits = summary["dt_limits"].as_object().unwrap();
    let counted: u64 = limits.values().map(|v| v.as_u64().unwrap()).sum();
    assert_eq!(counted, summary["steps"].as_u64().unwrap(), "{limits:?}");
    assert!(header(&o.join("probes.csv")).ends_with(",cg_iterations,dt_limit"));
    let last = std::fs::read_to_string(o.join("probes.csv")).unwrap();
    let bound = last
        .lines()
        .last()
        .unwrap()
        .rsplit(',')
        .next()
        .unwrap()
        .to_string();
    assert!(limits.contains_key(&bound), "{bound} is not a Δt bound");
    let s = o.join("statistics");
    assert_eq!(
        header(&s.join("time_averages.csv")),
        "x,y,solids_fraction,bubble_probability,emulsion_solids_velocity_y,pressure"
    );
    assert_eq!(rows(&s.join("time_averages.csv")), 200);
    for png in [
        "solids_fraction",
        "bubble_probability",
        "emulsion_solids_velocity_y",
        "pressure",
    ] {
        assert!(s.join(format!("{png}.png")).is_file(), "{png}.png");
    }
    assert_eq!(
        header(&s.join("bubble_counts.csv")),
        "time,threshold,bubbles,small_voids,largest_diameter,largest_interior_solids_fraction,total_area,solids_fraction_in_bubbles,interior_solids_fraction"
    );
    assert_eq!(rows(&s.join("bubble_counts.csv")) as u64, samples);
    assert_eq!(
        header(&s.join("bubbles.csv")),
        "time,threshold,bubble,cells,area,equivalent_diameter,x,y,solids_fraction,enclosed_cells,interior_cells,interior_solids_fraction"
    );
    // The freeboard is no bubble in the probability map either (the detection leaves it out):
    // the top row, empty of solids in every sample, has probability 0, not 1.
    let averages = std::fs::read_to_string(s.join("time_averages.csv")).unwrap();
    let top: Vec<Vec<f64>> = averages
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with('x'))
        .map(|l| {
            l.split(',')
                .map(|v| v.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .filter(|v: &Vec<f64>| v[1] > 0.19)
        .collect();
    assert!(!top.is_empty());
    for cell in &top {
        assert!(cell[2] < 0.01, "top cell not freeboard: {cell:?}");
        assert_eq!(cell[3], 0.0, "freeboard counted as bubble: {cell:?}");
    }
    let p = o.join("probes");
    assert_eq!(
        header(&p.join("lateral.csv")),
        "time,s,x,y,solids_fraction,solids_velocity_y,pressure"
    );
    // One row per output (t = 0, 0.02, …, 0.1: 6) and point.
    assert_eq!(rows(&p.join("lateral.csv")), 6 * 11);
    assert_eq!(rows(&p.join("spot.csv")), 6);
    assert_eq!(
        header(&p.join("lateral_profile.csv")),
        "s,x,y,solids_fraction,bubble_probability,emulsion_solids_velocity_y,pressure"
    );
    assert_eq!(rows(&p.join("lateral_profile.csv")), 11);
    // The profile is the time average at the probe: at y = 0.04 m, inside the bed, solids.
    let text = std::fs::read_to_string(p.join("lateral_profile.csv")).unwrap();
    let mid: Vec<f64> = text
        .lines()
        .filter(|l| !l.starts_with('#'))
        .nth(6)
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert!(
        (mid[1] - 0.05).abs() < 1e-12 && (mid[2] - 0.04).abs() < 1e-12,
        "{mid:?}"
    );
    assert!(mid[3] > 0.3 && mid[3] < 0.62, "{mid:?}");
    // case.toml is the case as run, every default explicit, and loads back to the same case;
    // its first line (a comment) names the run.
    let text = std::fs::read_to_string(o.join("case.toml")).unwrap();
    assert!(fluidbed::run::run_id_of(&text).is_some(), "{text}");
    let written = fluidbed::run::without_run_id(&text).to_string();
    let original = fluidbed::io::case::load_case(&dir.join("case.toml"), &[]).unwrap();
    assert_eq!(written, fluidbed::run::case_toml(&original).unwrap());
    let reloaded = fluidbed::io::case::load_case(&o.join("case.toml"), &[]).unwrap();
    assert_eq!(fluidbed::run::case_toml(&reloaded).unwrap(), written);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_probes_are_refused_in_one_line() {
    let dir = common::temp_out_dir("run_outputs_bad");
    for (bad, needle) in [
        ("at = [0.05, 0.3]", "outside the domain"),
        ("from = [0.0, 0.04]", "give either"),
        (
            "from = [0.01, 0.04]\nto = [0.01, 0.04]",
            "two different ends",
        ),
        ("at = [0.05, 0.02]\npoints = 3", "`points` is for a line"),
    ] {
        let text = case_text().replace("at = [0.05, 0.02]", bad);
        let out = run(&dir, &text);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{bad}: accepted");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(
            err.contains("probe 2 (`spot`)") && err.contains(needle),
            "{bad}: {err}"
        );
    }
    let out = run(
        &dir,
        &case_text().replace("name = \"spot\"", "name = \"lateral\""),
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("unique"));
    std::fs::remove_dir_all(&dir).ok();
}
