//! What `fluidbed run` shows while it runs: a progress bar when stderr is a terminal (here a
//! pseudo-terminal from util-linux `script`), plain lines without escape codes when it is not,
//! nothing but the result with `--quiet`.

use std::path::Path;
use std::process::Command;

mod common;

/// Long enough (0.5 s simulated, thousands of steps) that the bar (every 0.2 s) and a plain
/// line (every 2 s) are shown even on a machine several times faster than the CI's.
fn case_text() -> String {
    common::small_column_case(
        "progress",
        r#"[output]
end_time = 0.5
interval = 0.1
snapshots = false
checkpoint_interval = 0
vtk_fields = false
"#,
    )
}

fn args(dir: &Path) -> Vec<String> {
    std::fs::create_dir_all(dir).unwrap();
    let case = dir.join("case.toml");
    std::fs::write(&case, case_text()).unwrap();
    let out = dir.join("out");
    [
        env!("CARGO_BIN_EXE_fluidbed"),
        "run",
        case.to_str().unwrap(),
        "--backend",
        "cpu",
        "--force",
        "--out",
        out.to_str().unwrap(),
    ]
    .map(String::from)
    .to_vec()
}

#[test]
fn plain_lines_when_stderr_is_not_a_terminal_and_nothing_when_quiet() {
    let dir = common::temp_out_dir("progress-plain");
    let a = args(&dir);
    let started = std::time::Instant::now();
    let o = Command::new(&a[0]).args(&a[1..]).output().unwrap();
    let wall = started.elapsed().as_secs_f64();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{err}");
    assert!(!err.contains('\x1b'), "no escape codes in a log: {err:?}");
    // A line every 2 s: one is due if the run took longer than that (it takes about 6 s on the
    // 2-core CI machine; a much faster machine may finish before the first line).
    let line = err.lines().find(|l| l.starts_with("t = "));
    assert!(
        line.is_some() || wall < 2.5,
        "no progress line in {wall:.1} s: {err}"
    );
    if let Some(line) = line {
        for part in [
            " / 0.5 s (",
            "eta ",
            "steps/s, ",
            "parcel-steps/s, ",
            "Δt ",
            ", CG ",
        ] {
            assert!(line.contains(part), "{line}");
        }
    }
    let quiet = Command::new(&a[0])
        .args(&a[1..])
        .arg("--quiet")
        .output()
        .unwrap();
    assert!(quiet.status.success());
    assert_eq!(String::from_utf8_lossy(&quiet.stderr), "");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_bar_on_a_terminal() {
    let dir = common::temp_out_dir("progress-bar");
    let command = args(&dir).join(" ");
    // `script -qec CMD /dev/null` runs CMD on a pseudo-terminal and copies what it shows.
    let Ok(o) = Command::new("script")
        .args(["-qec", &command, "/dev/null"])
        .output()
    else {
        eprintln!("skipped: no `script` (util-linux) to give the run a terminal");
        return;
    };
    let shown = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{shown}");
    assert!(shown.contains('█'), "a bar: {shown:?}");
    assert!(shown.contains("parcel-steps/s, Δt "), "{shown:?}");
    assert!(shown.contains("done: "), "{shown:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Warnings reach stderr as they happen, one line each, with `--quiet` too (issue 30: they
/// reached only summary.json): one CG iteration cannot converge the pressure solve, so the
/// first unconverged solve is shown with its time and the closing count ends the run's lines;
/// every line says `warning:`, none is a progress line.
#[test]
fn warnings_reach_stderr_with_or_without_quiet() {
    let dir = common::temp_out_dir("progress-warnings");
    let a = args(&dir);
    for quiet in [true, false] {
        let mut c = Command::new(&a[0]);
        c.args(&a[1..]).args([
            "--end-time",
            "0.01",
            "--set",
            "numerics.cg_max_iterations=1",
        ]);
        if quiet {
            c.arg("--quiet");
        }
        let o = c.output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(o.status.success(), "{err}");
        let warnings: Vec<&str> = err.lines().filter(|l| l.starts_with("warning: ")).collect();
        assert!(
            warnings.iter().any(|l| l.starts_with("warning: t = ")
                && l.contains("pressure solve stopped at numerics.cg_max_iterations = 1")),
            "quiet {quiet}: {err}"
        );
        let count = warnings
            .iter()
            .find(|l| l.contains("pressure solves stopped at numerics.cg_max_iterations"))
            .unwrap_or_else(|| panic!("no closing count: {err}"));
        // The same count summary.json keeps.
        let summary: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("out/summary.json")).unwrap())
                .unwrap();
        let kept = summary["warnings"].as_array().unwrap();
        assert!(
            kept.iter().any(|w| count.ends_with(w.as_str().unwrap())),
            "{count} not in {kept:?}"
        );
        if quiet {
            assert_eq!(warnings.len(), err.lines().count(), "only warnings: {err}");
            assert!(warnings.len() <= 2 + 20, "capped: {err}");
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
