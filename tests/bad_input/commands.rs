//! Bad input to the commands themselves (benchmarks, backends, flags, pipes, `check`).

use super::*;

#[test]
fn bench_with_a_bad_case_fails_with_one_line() {
    let out = fluidbed(
        &[
            "bench",
            "throughput",
            "tests/fixtures/negative_diameter.toml",
        ],
        &[],
    );
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.lines().count(), 1, "stderr: {err}");
    assert!(err.contains("particles.diameter"), "stderr: {err}");
}

/// `bench kernel` names the kernels it knows before it looks for a GPU or reads the case.
#[test]
fn bench_kernel_with_an_unknown_kernel_fails_with_one_line() {
    assert_fails_with(
        &["bench", "kernel", "gather", "no_such_case.toml"],
        &["unknown kernel gather", "gather_advect", "cg_apply"],
    );
}

/// `--backend auto` with no usable adapter runs on the CPU and says so once on stderr.
#[test]
fn auto_backend_falls_back_to_the_cpu_with_a_notice() {
    let out_dir = common::temp_out_dir("auto");
    let out = fluidbed(
        &[
            "run",
            &fixture("base.toml"),
            "--out",
            &out_dir.display().to_string(),
        ],
        &[("FLUIDBED_ADAPTER", "no-such-adapter")],
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "stderr: {stderr}");
    assert_eq!(
        stderr.matches("running on the CPU backend").count(),
        1,
        "stderr: {stderr}"
    );
    let summary = std::fs::read_to_string(out_dir.join("summary.json")).unwrap();
    assert!(summary.contains("\"backend\": \"cpu"), "{summary}");
    std::fs::remove_dir_all(&out_dir).unwrap();
}

/// Every real of the case schema refuses NaN and ±inf by its name, whether it comes from `--set`
/// or from the file. The keys are taken from the case as serialized (every default explicit, the
/// optional reals set so they appear), so a new f64 field is covered without touching this test.
#[test]
fn every_real_key_refuses_non_finite_values_by_name() {
    let base = fixture("base.toml");
    let optional = [
        "gas.jet_center=0.05".to_string(),
        "gas.jet_ramp_time=0.02".to_string(),
        "statistics.bubble_threshold=0.3".to_string(),
    ];
    let case = fluidbed::io::case::load_case(base.as_ref(), &optional).expect("base case loads");
    let value: toml::Value = toml::from_str(&fluidbed::run::case_toml(&case).unwrap()).unwrap();
    fn reals(prefix: &str, v: &toml::Value, out: &mut Vec<String>) {
        match v {
            toml::Value::Table(t) => {
                for (k, v) in t {
                    let key = if prefix.is_empty() {
                        k.clone()
                    } else {
                        format!("{prefix}.{k}")
                    };
                    reals(&key, v, out);
                }
            }
            toml::Value::Float(_) => out.push(prefix.to_string()),
            _ => {}
        }
    }
    let mut keys = Vec::new();
    reals("", &value, &mut keys);
    assert!(
        keys.len() > 30 && keys.iter().any(|k| k == "gas.jet_center"),
        "{keys:?}"
    );
    for key in &keys {
        for bad in ["nan", "inf", "-inf"] {
            let mut set = optional.to_vec();
            set.push(format!("{key}={bad}"));
            let e = fluidbed::io::case::load_case(base.as_ref(), &set)
                .expect_err(&format!("{key}={bad} was accepted"))
                .to_string();
            assert!(
                e.contains(&format!("{key} = ")) && e.contains("not a finite number"),
                "{key}={bad}: {e}"
            );
        }
    }
    // The same from the file itself (TOML spells NaN `nan`).
    let dir = common::temp_out_dir("non-finite");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("case.toml");
    let text = std::fs::read_to_string(&base).unwrap();
    std::fs::write(
        &path,
        text.replace(
            "inlet_velocity = 0.3",
            "inlet_velocity = 0.3\njet_center = nan",
        ),
    )
    .unwrap();
    assert_fails_with(
        &["check", path.to_str().unwrap()],
        &["gas.jet_center = NaN", "not a finite number"],
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// `--end-time nan` (and inf) is blamed on `--end-time`, the flag the user gave, not on a
/// `--set` they never wrote; a bad finite value names both the flag and the case key.
#[test]
fn end_time_errors_name_the_flag() {
    let out = common::temp_out_dir("end-time");
    let out = out.display().to_string();
    for bad in ["nan", "inf"] {
        let line = assert_fails_with(
            &[
                "run",
                &fixture("base.toml"),
                "--end-time",
                bad,
                "--out",
                &out,
            ],
            &["--end-time"],
        );
        assert!(!line.contains("--set"), "{line}");
    }
    let line = assert_fails_with(
        &["run", &fixture("base.toml"), "--end-time=-1", "--out", &out],
        &["output.end_time", "--end-time -1"],
    );
    assert!(!line.contains("--set"), "{line}");
    assert!(!std::path::Path::new(&out).exists());
}

/// `fluidbed check CASE | head -1`: a closed stdout ends the command quietly (println! would
/// panic on EPIPE). The read end is closed before the child prints anything, so every write
/// meets the closed pipe.
#[test]
fn check_into_a_closed_pipe_exits_quietly() {
    use std::process::Stdio;
    for args in [vec!["check", &fixture("base.toml")[..]], vec!["--help"]] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_fluidbed"))
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("fluidbed starts");
        drop(child.stdout.take());
        let out = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(
            !stderr.contains("panicked") && stderr.is_empty(),
            "fluidbed {args:?} into a closed pipe: {stderr}"
        );
        assert!(out.status.success(), "fluidbed {args:?}: {:?}", out.status);
    }
}

/// A bed seeded at εmax with one parcel per bed cell passes the range checks but its CIC solids
/// fraction overshoots εmax in some cells: `run` refuses it at the first output, so `check`
/// must refuse it too, with the same line (here 50 parcels on the 10 x 5 bed cells).
#[test]
fn check_refuses_what_run_refuses_at_seeding() {
    let out = common::temp_out_dir("seeded");
    let out = out.display().to_string();
    let case = fixture("base.toml");
    let set = [
        "--set",
        "bed.solids_fraction=0.6",
        "--set",
        "bed.parcels=50",
    ];
    let needles = [
        "seeded bed",
        "particles.packing_limit = 0.6",
        "bed.solids_fraction",
    ];
    let checked = assert_fails_with(&[&["check", &case][..], &set].concat(), &needles);
    let ran = assert_fails_with(
        &[&["run", &case, "--backend", "cpu", "--out", &out][..], &set].concat(),
        &needles,
    );
    assert_eq!(checked, ran);
    assert!(
        !std::path::Path::new(&out).exists(),
        "a refused run created {out}"
    );
}

/// A case too large for the memory there is fails in `check` and in `run` with one line naming
/// the memory it needs, before anything is allocated (8192 x 8192 cells: tens of GiB).
/// FLUIDBED_MEMORY_LIMIT stands in for MemAvailable so the test does not depend on the machine.
#[test]
fn too_large_a_case_is_refused_with_its_memory() {
    let out = common::temp_out_dir("memory");
    let out = out.display().to_string();
    let case = fixture("base.toml");
    let set = ["--set", "domain.nx=8192", "--set", "domain.ny=8192"];
    let limit = [("FLUIDBED_MEMORY_LIMIT", "8000000000")];
    let needles = ["8192 x 8192", "GiB of host memory", "FLUIDBED_MEMORY_LIMIT"];
    // check refuses on the least either backend needs, run on the CPU backend's figure.
    let checked = assert_fails_with_env(&[&["check", &case][..], &set].concat(), &limit, &needles);
    assert!(checked.contains("with the GPU backend"), "{checked}");
    let ran = assert_fails_with_env(
        &[&["run", &case, "--backend", "cpu", "--out", &out][..], &set].concat(),
        &limit,
        &needles,
    );
    assert!(ran.contains("with the CPU backend"), "{ran}");
    assert!(!std::path::Path::new(&out).exists());
    // The estimate is printed by a check that passes.
    let stdout = assert_check_ok(&["check", &case]);
    assert!(
        stdout.contains("memory (estimate):")
            && stdout.contains("host")
            && stdout.contains("device"),
        "{stdout}"
    );
}

/// `check` times a few steps on the chosen backend and prints the run's wall time, labelled
/// as an estimate; `--no-estimate` and `--estimate-steps 0` skip it (and start no backend).
#[test]
fn check_estimates_the_wall_time_unless_told_not_to() {
    let base = fixture("base.toml");
    let stdout = assert_check_ok(&["check", &base, "--backend", "cpu", "--end-time", "0.5"]);
    let line = stdout
        .lines()
        .find(|l| l.starts_with("wall time (estimate):"))
        .unwrap_or_else(|| panic!("no estimate in\n{stdout}"));
    // 0.5 s at the base case's dt_max 2e-4 s (Δt sits there in its first steps): 2500 steps.
    for needle in [
        " on cpu",
        "the median of 10 timed steps after 3 warm-up",
        "2500 steps at their mean dt 2.000e-4 s to end_time 0.5 s",
        "an estimate: dt changes as the bed bubbles",
    ] {
        assert!(line.contains(needle), "`{needle}` missing from: {line}");
    }
    let few = assert_check_ok(&["check", &base, "--backend", "cpu", "--estimate-steps", "2"]);
    assert!(few.contains("the median of 2 timed steps"), "{few}");
    for skip in [&["--no-estimate"][..], &["--estimate-steps", "0"]] {
        let stdout = assert_check_ok(&[&["check", &base][..], skip].concat());
        assert!(!stdout.contains("wall time"), "{skip:?}:\n{stdout}");
    }
}

/// A setting outside what the tests cover is a warning line on stdout (the check still
/// passes); the shipped bubbling bed has none.
#[test]
fn check_warns_where_the_tests_do_not_reach() {
    let stdout = assert_check_ok(&[
        "check",
        &fixture("base.toml"),
        "--no-estimate",
        "--set",
        "bed.parcels=500",
    ]);
    let warnings: Vec<&str> = stdout
        .lines()
        .filter(|l| l.starts_with("warning:"))
        .collect();
    assert_eq!(
        warnings,
        ["warning: bed.parcels = 500 is 10.00 parcels per bed cell, outside the tested 25-200"]
    );
    let shipped = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("cases/hernandez_bubbling.toml");
    let stdout = assert_check_ok(&["check", shipped.to_str().unwrap(), "--no-estimate"]);
    assert!(!stdout.contains("warning"), "{stdout}");
}

/// Issue 30: each message names the key the problem comes from, with its value and a bound
/// printed cleanly (no float noise such as 0.09999999999999998, no three hundred zeros), and
/// degenerate positive values are refused by physical ranges (docs/cases.md, "Physical ranges")
/// before anything runs, instead of over-packing the seeded bed or diverging at step 1.
#[test]
fn validation_names_the_key_with_clean_bounds() {
    let case = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("cases/hernandez_bubbling.toml")
        .display()
        .to_string();
    let check = |set: &str, needles: &[&str], never: &[&str]| {
        let line = assert_fails_with(&["check", &case, "--set", set, "--no-estimate"], needles);
        for n in never.iter().chain(&["99999999", "00000000"]) {
            assert!(!line.contains(n), "`{n}` in: {line}");
        }
        line
    };
    check(
        "particles.density=1e-100",
        &["particles.density = 1e-100", "[10, 25000] kg/m³"],
        &["solids fraction", "seeded"],
    );
    // The shipped bed is 0.3 m high in a 0.7 m column: from 0.6 m its top is at 0.9 m.
    check(
        "bed.bottom=0.6",
        &[
            "bed.bottom = 0.6 m",
            "bed.height = 0.3 m",
            "0.9 m",
            "domain.height = 0.7 m",
            "at most 0.4 m",
            "command line: bed.bottom=0.6",
        ],
        &[],
    );
    check(
        "domain.depth=1e-300",
        &["domain.depth = 1e-300", "[0.0001, 100] m"],
        &["parcels"],
    );
    check(
        "domain.depth=0.0005",
        &["domain.depth = 0.0005 m", "particles.diameter = 0.0007 m"],
        &["out of range"],
    );
    for (set, needles) in [
        (
            "particles.diameter=1e-300",
            &["particles.diameter = 1e-300", "[1e-6, 0.1] m"],
        ),
        (
            "gas.density=1e-300",
            &["gas.density = 1e-300", "[0.01, 500] kg/m³"],
        ),
        (
            "numerics.dt_max=1e-300",
            &["numerics.dt_max = 1e-300", "[1e-7, 0.1] s"],
        ),
    ] {
        check(set, needles, &[]);
    }
    check(
        "gas.density=2600",
        &["gas.density = 2600", "[0.01, 500]"],
        &[],
    );
}

/// A negative number after `--end-time` is its value (clap's tip to write `-- -1` would make −1
/// the case file): refused as output.end_time by range, naming the flag, for `run` and `check`.
#[test]
fn a_negative_end_time_parses_as_a_value() {
    let out = common::temp_out_dir("negative-end-time");
    let out_s = out.display().to_string();
    let base = fixture("base.toml");
    for args in [
        vec!["run", &base, "--end-time", "-1", "--out", &out_s],
        vec!["check", &base, "--end-time", "-1", "--no-estimate"],
    ] {
        let line = assert_fails_with(
            &args,
            &["output.end_time = -1", "[0, 1000000]", "--end-time -1"],
        );
        assert!(!line.contains("-- -1"), "{line}");
    }
    assert!(!out.exists(), "a refused run created {out_s}");
    // The other real-valued flags too: refused by their own checks, not by the parser.
    assert_fails_with(
        &["report", "--bubbling-end-time", "-1", "--out", &out_s],
        &["--bubbling-end-time = -1"],
    );
    assert_fails_with(
        &["bench", "stability", "--end-time", "-2", "--out", &out_s],
        &["--end-time = -2"],
    );
    assert!(!out.exists());
}

/// The jet's opening and ramp times are times: a negative one is refused naming its key and
/// the range; the bound 0 itself and a late opening are accepted.
#[test]
fn jet_start_and_ramp_times_are_validated_by_name() {
    let base = fixture("base.toml");
    for key in ["gas.jet_start_time", "gas.jet_ramp_time"] {
        assert_fails_with(
            &["check", &base, "--set", &format!("{key}=-0.1")],
            &[key, "-0.1", "[0, 1000]"],
        );
        assert_fails_with(
            &["check", &base, "--set", &format!("{key}=2000")],
            &[key, "[0, 1000]"],
        );
        assert_check_ok(&["check", &base, "--set", &format!("{key}=0")]);
    }
    assert_check_ok(&[
        "check",
        &base,
        "--set",
        "gas.jet_start_time=0.4",
        "--set",
        "gas.jet_ramp_time=0.02",
    ]);
}

/// The minimum bubble size is validated by name: no fewer than one cell, a diameter in [0, 1] m.
#[test]
fn minimum_bubble_size_is_validated_by_name() {
    let base = fixture("base.toml");
    assert_fails_with(
        &["check", &base, "--set", "statistics.min_bubble_cells=0"],
        &["statistics.min_bubble_cells", "[1, 1000000]"],
    );
    assert_fails_with(
        &[
            "check",
            &base,
            "--set",
            "statistics.min_bubble_diameter=-0.01",
        ],
        &["statistics.min_bubble_diameter", "[0, 1]"],
    );
    let stdout = assert_check_ok(&[
        "check",
        &base,
        "--set",
        "statistics.min_bubble_cells=9",
        "--set",
        "statistics.min_bubble_diameter=0",
    ]);
    assert!(stdout.contains("bubbles of at least 9 cells"), "{stdout}");
}
