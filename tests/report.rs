//! `fluidbed report` end to end on a tiny matrix (every case at a tenth of its cells, a few
//! thousand parcels, fractions of a second): every section and figure is written, and a second
//! call reuses all twelve runs instead of running them again; Table 2 against a made-up measured
//! profile matches the RMSD and CV computed here from each run's own profile. What the tiny
//! runs show is not physics (that is the committed reduced report's job); this checks the
//! pipeline. It runs in a folder outside the repository, as an installed binary would (issue
//! 30): the cases are the ones the binary carries.

use std::process::Command;

mod common;

fn report(out: &std::path::Path, reference: &std::path::Path) -> std::process::Output {
    report_with(out, reference, &[])
}

/// [`report`] with further arguments.
fn report_with(
    out: &std::path::Path,
    reference: &std::path::Path,
    extra: &[&str],
) -> std::process::Output {
    // An empty folder of its own, with no cases/ in it or above it.
    let elsewhere = out.with_extension("cwd");
    std::fs::create_dir_all(&elsewhere).unwrap();
    assert!(!elsewhere.join("cases").exists());
    Command::new(env!("CARGO_BIN_EXE_fluidbed"))
        .current_dir(&elsewhere)
        .args(["report", "--out", out.to_str().unwrap()])
        .args(["--resolution", "0.12", "--parcels", "0.01"])
        .args(["--bubbling-end-time", "0.45", "--jet-end-time", "0.04"])
        .args(["--reference", reference.to_str().unwrap()])
        .args(["--backend", "cpu", "--jobs", "2", "--force"])
        .args(extra)
        .output()
        .expect("fluidbed runs")
}

/// A made-up measured profile, independent of every run: (x (m), bubble probability).
const REFERENCE: [(f64, f64); 9] = [
    (0.05, 0.10),
    (0.10, 0.15),
    (0.15, 0.20),
    (0.20, 0.25),
    (0.25, 0.30),
    (0.30, 0.25),
    (0.35, 0.20),
    (0.40, 0.15),
    (0.45, 0.10),
];

/// A run's lateral profile (x, bubble probability) as it wrote it.
fn run_profile(path: &std::path::Path) -> Vec<(f64, f64)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let xk = header.iter().position(|h| *h == "x").unwrap();
    let pk = header
        .iter()
        .position(|h| *h == "bubble_probability")
        .unwrap();
    lines
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            let num = |k: usize| v[k].trim().parse::<f64>().unwrap();
            (num(xk), num(pk))
        })
        .collect()
}

/// RMSD and CV (%) of `profile`, linearly interpolated onto the reference points (eq. 16–17),
/// computed here without the crate.
fn rmsd_and_cv(profile: &[(f64, f64)]) -> (f64, f64) {
    let at = |x: f64| {
        let k = profile.windows(2).position(|w| w[0].0 <= x && x <= w[1].0);
        let w = &profile[k.expect("reference point inside the profile")..];
        let s = (x - w[0].0) / (w[1].0 - w[0].0);
        w[0].1 + s * (w[1].1 - w[0].1)
    };
    let n = REFERENCE.len() as f64;
    let sq: f64 = REFERENCE.iter().map(|&(x, r)| (at(x) - r).powi(2)).sum();
    let norm: f64 = REFERENCE.iter().map(|&(_, r)| r * r).sum();
    let rmsd = (sq / n).sqrt();
    (rmsd, 100.0 * rmsd / (norm / n).sqrt())
}

#[test]
fn report_writes_every_figure_and_reuses_finished_runs() {
    let out = common::temp_out_dir("report");
    let reference = out.with_extension("reference.csv");
    let mut csv = String::from("x,probability\n");
    for (x, p) in REFERENCE {
        csv.push_str(&format!("{x},{p}\n"));
    }
    std::fs::write(&reference, csv).unwrap();
    let first = report(&out, &reference);
    let err = String::from_utf8_lossy(&first.stderr);
    assert!(first.status.success(), "{err}");
    // Ten runs for twelve combinations: mppic has no e, so its second e reads its first.
    assert_eq!(err.matches(" ran in ").count(), 10, "{err}");
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    for section in [
        "## Fig. 1",
        "## Fig. 2",
        "## Fig. 3",
        "## Fig. 4",
        "## Fig. 5",
        "## Table 2",
        "## Fig. 6",
        "## The paper's four findings",
        "### 1. Single-bubble size and breakage",
        "### 4. Bubble probability at 0.25 m",
        "## Which stress carries the solids",
        "## Runs",
    ] {
        assert!(md.contains(section), "{section} missing");
    }
    // The header names where the ten runs were computed: the CPU backend on this machine.
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    assert!(
        md.contains("cores (10 runs); this report was written on "),
        "{}",
        md.lines().take(3).collect::<Vec<_>>().join("\n")
    );
    assert!(md.contains(&format!(", {cores} cores")), "the cores");
    // Every figure report.md embeds exists.
    for line in md.lines().filter(|l| l.starts_with("![")) {
        let path = line.split("](").nth(1).unwrap().trim_end_matches(')');
        assert!(out.join(path).is_file(), "{path} missing");
    }
    // Table 2 against the made-up reference, row by row, as this test computes it from the
    // profile each run wrote. The table prints RMSD to 1e-4 and CV to 0.1 %: half a unit of
    // the last digit, plus 1e-6 for the profile CSV's rounding.
    let table: Vec<&str> = md
        .split("## Table 2")
        .nth(1)
        .unwrap()
        // Table 2's own section: the sections after it name the runs too.
        .split("\n## ")
        .next()
        .unwrap()
        .lines()
        .filter(|l| l.starts_with("| ") && l.contains(", e = "))
        .take_while(|l| !l.starts_with("| bed"))
        .collect();
    assert_eq!(table.len(), 6, "{md}");
    for row in table {
        let cells: Vec<&str> = row.trim_matches('|').split('|').map(str::trim).collect();
        let mut run = format!(
            "hernandez_bubbling_{}",
            cells[0].replace(", e = ", "_e").replace(' ', "")
        );
        // mppic has no e: both of its rows read the run at e = 0.90.
        if run.contains("_mppic_") {
            run = "hernandez_bubbling_mppic_e0.90".into();
        }
        let profile = run_profile(
            &out.join("runs")
                .join(&run)
                .join("probes/lateral_0.25m_profile.csv"),
        );
        let (rmsd, cv) = rmsd_and_cv(&profile);
        let got: Vec<f64> = cells[1..4].iter().map(|c| c.parse().unwrap()).collect();
        assert!(
            (got[0] - rmsd).abs() <= 0.5e-4 + 1e-6,
            "{run}: RMSD {} vs {rmsd}",
            got[0]
        );
        assert!(
            (got[1] - cv).abs() <= 0.05 + 1e-4,
            "{run}: CV {} vs {cv}",
            got[1]
        );
        assert_eq!(got[2], REFERENCE.len() as f64, "{row}");
    }
    let second = report(&out, &reference);
    let err = String::from_utf8_lossy(&second.stderr);
    assert!(second.status.success(), "{err}");
    assert_eq!(err.matches(" reused in ").count(), 10, "{err}");
    // `--set` reaches every run: a changed value reruns the matrix with it in each case.
    let set = ["--set", "numerics.packing_projection_passes=3"];
    let third = report_with(&out, &reference, &set);
    let err = String::from_utf8_lossy(&third.stderr);
    assert!(third.status.success(), "{err}");
    assert_eq!(err.matches(" ran in ").count(), 10, "{err}");
    let written =
        std::fs::read_to_string(out.join("runs/hernandez_bubbling_ktgf-stress_e0.90/case.toml"))
            .unwrap();
    assert!(
        written.contains("packing_projection_passes = 3"),
        "{written}"
    );
    // The matrix's own keys are the report's.
    let refused = report_with(&out, &reference, &["--set", "model.stress=mppic"]);
    assert!(!refused.status.success());
    let err = String::from_utf8_lossy(&refused.stderr);
    assert!(err.contains("--set model.stress=mppic"), "{err}");
    std::fs::remove_dir_all(&out).ok();
    std::fs::remove_dir_all(out.with_extension("cwd")).ok();
    std::fs::remove_file(&reference).ok();
}
