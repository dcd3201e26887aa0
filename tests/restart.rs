//! `fluidbed run --restart`: a run stopped at a checkpoint and continued gives the same files
//! as the run that was never interrupted — byte for byte on the CPU backend (the checkpoint
//! holds the whole state, exactly) and, on the GPU backend, within the whole-run parity
//! tolerance of tests/gpu_run.rs (in practice also identical: the device is deterministic).
//! A corrupt checkpoint and one of another case are refused in one line.

use std::path::Path;
use std::process::Command;

mod common;

fn case_text() -> String {
    common::small_column_case(
        "restart",
        r#"[output]
interval = 0.01
snapshots = false
checkpoint_interval = 0.02
[statistics]
start = 0.01
interval = 0.01
[[probe]]
name = "lateral"
from = [0.0, 0.04]
to = [0.1, 0.04]
points = 11
"#,
    )
}

fn fluidbed(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_fluidbed"))
        .args(args)
        .output()
        .expect("fluidbed runs")
}

fn run(case: &Path, backend: &str, end: &str, out: &Path, restart: Option<&Path>) {
    let mut args = vec![
        "run",
        case.to_str().unwrap(),
        "--backend",
        backend,
        "--quiet",
        "--end-time",
        end,
        "--out",
        out.to_str().unwrap(),
    ];
    if let Some(c) = restart {
        args.extend(["--restart", c.to_str().unwrap()]);
    }
    let o = fluidbed(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// Files every run writes whose contents must not depend on the interruption.
const FILES: [&str; 7] = [
    "probes.csv",
    "probes/lateral.csv",
    "probes/lateral_profile.csv",
    "statistics/time_averages.csv",
    "statistics/bubbles.csv",
    "statistics/bubble_counts.csv",
    "fields.vtk",
];

/// The run id a folder's summary.json names.
fn run_id(dir: &Path) -> String {
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    s["run_id"]
        .as_str()
        .expect("summary.json names its run")
        .to_string()
}

/// Stop at 0.05 s, restart to 0.1 s, against one run to 0.1 s; returns the two folders.
fn interrupted_and_whole(backend: &str) -> (std::path::PathBuf, std::path::PathBuf) {
    let dir = common::temp_out_dir(&format!("restart-{backend}"));
    std::fs::create_dir_all(&dir).unwrap();
    let case = dir.join("case.toml");
    std::fs::write(&case, case_text()).unwrap();
    let (a, b) = (dir.join("a"), dir.join("b"));
    run(&case, backend, "0.05", &a, None);
    run(&case, backend, "0.1", &a, Some(&a.join("checkpoint.bin")));
    run(&case, backend, "0.1", &b, None);
    (a, b)
}

#[test]
fn cpu_restart_is_bit_for_bit_the_uninterrupted_run() {
    let (a, b) = interrupted_and_whole("cpu");
    // The two folders are two runs: each file names its own run id (probes.csv's first line,
    // fields.vtk's title), which is all that may differ; the restart kept the id of its run.
    let (id_a, id_b) = (run_id(&a), run_id(&b));
    assert_ne!(id_a, id_b);
    for f in FILES {
        let (x, y) = (
            std::fs::read_to_string(a.join(f)).unwrap(),
            std::fs::read_to_string(b.join(f)).unwrap(),
        );
        assert!(
            x.replace(&id_a, "ID") == y.replace(&id_b, "ID"),
            "{f} differs after the restart"
        );
    }
    assert!(std::fs::read_to_string(a.join("probes.csv"))
        .unwrap()
        .contains(&id_a));
    let rows = std::fs::read_to_string(a.join("probes.csv"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(
        rows,
        2 + 11,
        "probes.csv: the run id, the header, one row per output, none twice"
    );
}

#[test]
fn gpu_restart_matches_within_the_parity_tolerance() {
    if fluidbed::gpu::require_gpu_or_skip("gpu_restart_matches_within_the_parity_tolerance")
        .is_none()
    {
        return;
    }
    let (a, b) = interrupted_and_whole("gpu");
    let read = |dir: &Path| {
        fluidbed::io::output::parse_probes_csv(
            &std::fs::read_to_string(dir.join("probes.csv")).unwrap(),
        )
        .unwrap()
    };
    let (ra, rb) = (read(&a), read(&b));
    assert_eq!(ra.len(), rb.len());
    for (x, y) in ra.iter().zip(&rb) {
        // tests/gpu_run.rs: εp to 1e-4, pressure drop to 0.1 %, the same parcels.
        assert!(
            (x.time - y.time).abs() <= 1e-6 * y.time.max(1e-3),
            "{x:?} vs {y:?}"
        );
        assert!((x.max_solids_fraction - y.max_solids_fraction).abs() <= 1e-4);
        assert!((x.pressure_drop - y.pressure_drop).abs() <= 1e-3 * y.pressure_drop.abs() + 1e-9);
        assert_eq!(x.parcels, y.parcels);
    }
}

#[test]
fn corrupt_or_foreign_checkpoints_are_refused_in_one_line() {
    let dir = common::temp_out_dir("restart-refusals");
    std::fs::create_dir_all(&dir).unwrap();
    let case = dir.join("case.toml");
    std::fs::write(&case, case_text()).unwrap();
    let a = dir.join("a");
    run(&case, "cpu", "0.03", &a, None);
    let good = a.join("checkpoint.bin");
    let one_line = |args: &[&str], needle: &str| {
        let o = fluidbed(args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{args:?} accepted");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains(needle), "{err}");
    };
    let case_s = case.to_str().unwrap();
    // A checkpoint cut short (what a non-atomic write killed midway would leave).
    let bytes = std::fs::read(&good).unwrap();
    let cut = dir.join("cut.bin");
    std::fs::write(&cut, &bytes[..bytes.len() / 2]).unwrap();
    let out = a.to_str().unwrap();
    one_line(
        &[
            "run",
            case_s,
            "--backend",
            "cpu",
            "--end-time",
            "0.1",
            "--restart",
            cut.to_str().unwrap(),
            "--out",
            out,
        ],
        "checksum",
    );
    // Another case (a different restitution).
    let other = dir.join("other.toml");
    std::fs::write(
        &other,
        format!("{}\n", case_text())
            .replace("density = 2660.0", "density = 2660.0\nrestitution = 0.99"),
    )
    .unwrap();
    one_line(
        &[
            "run",
            other.to_str().unwrap(),
            "--backend",
            "cpu",
            "--end-time",
            "0.1",
            "--restart",
            good.to_str().unwrap(),
        ],
        "different case",
    );
    // Not before the end time.
    one_line(
        &[
            "run",
            case_s,
            "--backend",
            "cpu",
            "--end-time",
            "0.03",
            "--restart",
            good.to_str().unwrap(),
        ],
        "not before output.end_time",
    );
    // The good checkpoint still works after the refusals.
    run(&case, "cpu", "0.05", &a, Some(&good));
    std::fs::remove_dir_all(&dir).ok();
}

/// Ctrl-C (SIGINT) stops a run at a step boundary with its checkpoint written and a summary
/// that says so; the run then continues from it to its end with every output time once.
#[test]
fn ctrl_c_checkpoints_and_the_run_continues() {
    let dir = common::temp_out_dir("restart-ctrl-c");
    std::fs::create_dir_all(&dir).unwrap();
    let case = dir.join("case.toml");
    std::fs::write(&case, case_text()).unwrap();
    let out = dir.join("out");
    let child = Command::new(env!("CARGO_BIN_EXE_fluidbed"))
        .args(["run", case.to_str().unwrap(), "--backend", "cpu", "--quiet"])
        .args(["--end-time", "30", "--out", out.to_str().unwrap()])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("fluidbed starts");
    // Wait until the run is under way (a few outputs written), then interrupt it.
    let probes = out.join("probes.csv");
    let started = std::time::Instant::now();
    while std::fs::read_to_string(&probes).map_or(0, |t| t.lines().count()) < 4 {
        assert!(started.elapsed().as_secs() < 60, "the run did not start");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !o.status.success(),
        "an interrupted run exits non-zero: {err}"
    );
    assert!(
        err.contains("interrupted at t = ") && err.contains("--restart"),
        "{err}"
    );
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "interrupted", "{summary}");
    let stopped = summary["simulated_time"].as_f64().unwrap();
    assert!(stopped > 0.0 && stopped < 30.0, "{stopped}");
    // Continue a little past the stop.
    let end = format!("{}", (stopped * 100.0).ceil() / 100.0 + 0.03);
    run(&case, "cpu", &end, &out, Some(&out.join("checkpoint.bin")));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(
        summary["status"] == "ok" || summary["status"] == "overpacked",
        "{summary}"
    );
    let rows =
        fluidbed::io::output::parse_probes_csv(&std::fs::read_to_string(&probes).unwrap()).unwrap();
    for w in rows.windows(2) {
        assert!(
            w[1].time > w[0].time,
            "probes.csv times not increasing: {:?}",
            w
        );
    }
    assert!(rows.last().unwrap().time >= stopped);
    std::fs::remove_dir_all(&dir).ok();
}

/// Start a run of `case` to `end` s into `out` and send it `signals` (by `kill -NAME`, one
/// after the other at once) once it has written a few outputs; its output.
fn signalled(case: &Path, end: &str, out: &Path, signals: &[&str]) -> std::process::Output {
    let child = Command::new(env!("CARGO_BIN_EXE_fluidbed"))
        .args(["run", case.to_str().unwrap(), "--backend", "cpu", "--quiet"])
        .args(["--end-time", end, "--out", out.to_str().unwrap()])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("fluidbed starts");
    let probes = out.join("probes.csv");
    let started = std::time::Instant::now();
    while std::fs::read_to_string(&probes).map_or(0, |t| t.lines().count()) < 4 {
        assert!(started.elapsed().as_secs() < 60, "the run did not start");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    // One shell, so the signals follow each other within a millisecond or so (two of the same
    // kind could merge into one pending signal: they are of different kinds).
    let pid = child.id();
    let kills: Vec<String> = signals.iter().map(|s| format!("kill -{s} {pid}")).collect();
    let status = Command::new("sh")
        .args(["-c", &kills.join("; ")])
        .status()
        .unwrap();
    assert!(status.success());
    child.wait_with_output().unwrap()
}

fn summary_of(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// SIGTERM (what Slurm, systemd and `timeout` send; issue 30) stops a run like Ctrl-C: the
/// step finished, the checkpoint written, status "interrupted"; the restart from it writes the
/// uninterrupted run's files byte for byte (their run ids aside). SIGHUP takes the same path.
#[test]
fn sigterm_checkpoints_and_the_restart_is_the_uninterrupted_run() {
    let dir = common::temp_out_dir("restart-sigterm");
    std::fs::create_dir_all(&dir).unwrap();
    let case = dir.join("case.toml");
    std::fs::write(&case, case_text()).unwrap();
    let (a, b) = (dir.join("a"), dir.join("b"));
    let o = signalled(&case, "0.3", &a, &["TERM"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(
        err.contains("interrupted at t = ") && err.contains("--restart"),
        "{err}"
    );
    let s = summary_of(&a);
    assert_eq!(s["status"], "interrupted", "{s}");
    let stopped = s["simulated_time"].as_f64().unwrap();
    assert!(stopped > 0.0 && stopped < 0.3, "stopped at {stopped} s");
    run(&case, "cpu", "0.3", &a, Some(&a.join("checkpoint.bin")));
    run(&case, "cpu", "0.3", &b, None);
    let (id_a, id_b) = (run_id(&a), run_id(&b));
    for f in FILES {
        let (x, y) = (
            std::fs::read_to_string(a.join(f)).unwrap(),
            std::fs::read_to_string(b.join(f)).unwrap(),
        );
        assert!(
            x.replace(&id_a, "ID") == y.replace(&id_b, "ID"),
            "{f} differs after the SIGTERM and restart"
        );
    }
    // SIGHUP (a closed terminal) is a stop request too.
    let c = dir.join("c");
    let o = signalled(&case, "30", &c, &["HUP"]);
    assert!(!o.status.success());
    assert_eq!(summary_of(&c)["status"], "interrupted");
    assert!(c.join("checkpoint.bin").is_file());
    std::fs::remove_dir_all(&dir).ok();
}

/// A second signal ends the process at once; its summary.json then says "killed" (or, where
/// the first signal's checkpoint and summary were already written, "interrupted"), never the
/// "running" a double Ctrl-C used to leave behind a process that is gone.
#[test]
fn a_second_signal_stops_at_once_and_the_summary_says_so() {
    let dir = common::temp_out_dir("restart-killed");
    std::fs::create_dir_all(&dir).unwrap();
    let case = dir.join("case.toml");
    std::fs::write(&case, case_text()).unwrap();
    let out = dir.join("out");
    let o = signalled(&case, "30", &out, &["TERM", "INT"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    let s = summary_of(&out);
    match s["status"].as_str() {
        Some("killed") => {
            assert_eq!(o.status.code(), Some(130), "{err}");
            assert!(s["run_id"].as_str().is_some_and(|id| id.len() > 16), "{s}");
            assert!(s["killed"].as_str().unwrap().contains("--restart"), "{s}");
        }
        Some("interrupted") => {}
        other => panic!("status {other:?} after two signals: {s}"),
    }
    std::fs::remove_dir_all(&dir).ok();
}
