//! Bad input: every invalid case, override or option must stop the binary with exit status 1
//! and exactly one line on stderr, `error: <reason>`, that names the offending key or file.
//! The fixtures in tests/fixtures/ are `base.toml` (valid) with one defect each.

use std::path::PathBuf;
use std::process::{Command, Output};

#[path = "../common/mod.rs"]
mod common;

fn fixture(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
        .display()
        .to_string()
}

fn fluidbed(args: &[&str], env: &[(&str, &str)]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fluidbed"))
        .args(args)
        .envs(env.iter().copied())
        .output()
        .expect("the fluidbed binary runs")
}

/// Assert the command failed with status 1 and one `error:` line containing every needle;
/// return that line.
fn assert_fails_with(args: &[&str], needles: &[&str]) -> String {
    assert_fails_with_env(args, &[], needles)
}

fn assert_fails_with_env(args: &[&str], env: &[(&str, &str)], needles: &[&str]) -> String {
    let out = fluidbed(args, env);
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(
        out.status.code(),
        Some(1),
        "fluidbed {args:?}: expected exit 1, stderr:\n{stderr}"
    );
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(
        lines.len(),
        1,
        "fluidbed {args:?}: expected exactly one stderr line, got:\n{stderr}"
    );
    let line = lines[0];
    assert!(
        line.starts_with("error: ") && line.len() > "error: ".len(),
        "fluidbed {args:?}: {line}"
    );
    for needle in needles {
        assert!(
            line.contains(needle),
            "fluidbed {args:?}: `{needle}` missing from: {line}"
        );
    }
    line.to_string()
}

fn assert_check_ok(args: &[&str]) -> String {
    let out = fluidbed(args, &[]);
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "fluidbed {args:?} failed:\n{stderr}");
    assert!(
        stderr.is_empty(),
        "fluidbed {args:?} wrote to stderr:\n{stderr}"
    );
    assert!(stdout.contains("valid"), "fluidbed {args:?}:\n{stdout}");
    stdout
}

#[test]
fn base_case_is_valid() {
    let stdout = assert_check_ok(&["check", &fixture("base.toml")]);
    assert!(stdout.contains("bad_input_base: valid"), "{stdout}");
    for label in [
        "cells:",
        "mean parcels per bed cell:",
        "Umf (Wen-Yu):",
        "stress model:",
        "gas convection:",
        "first-order upwind",
    ] {
        assert!(stdout.contains(label), "{label} missing from:\n{stdout}");
    }
}

#[test]
fn malformed_toml() {
    assert_fails_with(
        &["check", &fixture("malformed.toml")],
        &["malformed.toml", "line 15"],
    );
}

#[test]
fn unknown_key_in_file() {
    assert_fails_with(
        &["check", &fixture("unknown_key.toml")],
        &["unknown_key.toml", "diamter", "particles.diameter"],
    );
}

#[test]
fn negative_diameter() {
    assert_fails_with(
        &["check", &fixture("negative_diameter.toml")],
        &["particles.diameter", "out of range"],
    );
}

#[test]
fn packing_limit_above_one() {
    assert_fails_with(
        &["check", &fixture("packing_above_one.toml")],
        &["particles.packing_limit", "1.2"],
    );
}

#[test]
fn jet_wider_than_domain() {
    assert_fails_with(
        &["check", &fixture("jet_too_wide.toml")],
        &["gas.jet_width", "domain.width"],
    );
}

#[test]
fn overpacked_initial_bed() {
    assert_fails_with(
        &["check", &fixture("overpacked.toml")],
        &["bed.solids_fraction", "particles.packing_limit"],
    );
}

#[test]
fn missing_file() {
    assert_fails_with(
        &["check", &fixture("does_not_exist.toml")],
        &["does_not_exist.toml"],
    );
}

#[test]
fn unknown_set_key_names_the_nearest_key() {
    let base = fixture("base.toml");
    assert_fails_with(
        &["check", &base, "--set", "particles.diamter=0.001"],
        &["particles.diamter", "particles.diameter"],
    );
    assert_fails_with(
        &["check", &base, "--set", "restitution=0.99"],
        &["`particles.restitution`"],
    );
    assert_fails_with(&["check", &base, "--set", "no_equals_sign"], &["KEY=VALUE"]);
}

#[test]
fn set_bad_value_names_key_and_range() {
    let base = fixture("base.toml");
    assert_fails_with(
        &["check", &base, "--set", "particles.restitution=1.5"],
        &["particles.restitution", "[0, 1]"],
    );
    assert_fails_with(
        &["check", &base, "--set", "model.stress=bogus"],
        &["model.stress", "bogus"],
    );
    assert_fails_with(
        &["check", &base, "--set", "numerics.cg_preconditioner=ilu"],
        &["numerics.cg_preconditioner", "ilu", "multigrid"],
    );
    assert_fails_with(
        &["check", &base, "--set", "numerics.convection=quick"],
        &["numerics.convection", "quick", "van-leer"],
    );
    assert_fails_with(
        &["check", &base, "--set", "numerics.packing_repeats=101"],
        &["numerics.packing_repeats = 101", "above 100"],
    );
    assert_fails_with(
        &[
            "check",
            &base,
            "--set",
            "numerics.packing_repeat_velocity=1.5",
        ],
        &["numerics.packing_repeat_velocity = 1.5", "[0, 1]"],
    );
    assert_fails_with(
        &[
            "check",
            &base,
            "--set",
            "numerics.packing_projection_passes=0",
        ],
        &["numerics.packing_projection_passes = 0", "1 to 16"],
    );
    assert_fails_with(
        &[
            "check",
            &base,
            "--set",
            "numerics.packing=explicit",
            "--set",
            "numerics.packing_projection=true",
        ],
        &["numerics.packing_projection", "implicit"],
    );
    assert_fails_with(
        &[
            "check",
            &base,
            "--set",
            "numerics.packing_projection_operator=parcels",
        ],
        &[
            "numerics.packing_projection_operator",
            "numerics.packing_projection = true",
        ],
    );
    assert_fails_with(
        &[
            "check",
            &base,
            "--set",
            "numerics.packing_projection_operator=cells",
        ],
        &["numerics.packing_projection_operator", "cells", "parcels"],
    );
    assert_fails_with(
        &["check", &base, "--set", "domain.nx=ten"],
        &["domain.nx", "integer"],
    );
    assert_fails_with(
        &["check", &base, "--set", "particles.density=heavy"],
        &["particles.density", "number"],
    );
}

#[test]
fn set_good_values() {
    let base = fixture("base.toml");
    // An integer where a float is expected, and a bare word for an enum.
    let stdout = assert_check_ok(&[
        "check",
        &base,
        "--set",
        "particles.wall_restitution=1",
        "--set",
        "model.stress=ktgf-pressure",
        "--set",
        "numerics.convection=van-leer",
    ]);
    assert!(stdout.contains("ktgf-pressure"), "{stdout}");
    assert!(stdout.contains("van Leer"), "{stdout}");
}

/// `model.friction` is the KTGF models' (MP-PIC keeps its own stress), and its onset must lie
/// below εmax.
#[test]
fn friction_is_refused_for_mppic_and_past_the_packing_limit() {
    let base = fixture("base.toml");
    for model in ["ktgf-stress", "ktgf-pressure"] {
        let set = format!("model.stress={model}");
        assert_check_ok(&[
            "check",
            &base,
            "--set",
            "model.friction=true",
            "--set",
            &set,
        ]);
    }
    assert_fails_with(
        &[
            "check",
            &base,
            "--set",
            "model.friction=true",
            "--set",
            "model.stress=mppic",
        ],
        &["model.friction = true", "mppic", "KTGF"],
    );
    assert_fails_with(
        &["check", &base, "--set", "model.friction_onset=0.6"],
        &["model.friction_onset = 0.6", "particles.packing_limit"],
    );
    assert_fails_with(
        &["check", &base, "--set", "model.friction_exponent=11"],
        &["model.friction_exponent", "[0, 10]"],
    );
}

/// e = 1 removes the KTGF granular-temperature balance's dissipation: refused with the reason,
/// for both KTGF models; MP-PIC does not use e and accepts it.
#[test]
fn restitution_one_is_refused_for_the_kinetic_theory_models() {
    let base = fixture("base.toml");
    for model in ["ktgf-stress", "ktgf-pressure"] {
        let set = format!("model.stress={model}");
        assert_fails_with(
            &[
                "check",
                &base,
                "--set",
                "particles.restitution=1",
                "--set",
                &set,
            ],
            &[
                "particles.restitution = 1",
                model,
                "collisional dissipation",
                "e < 1",
            ],
        );
    }
    assert_check_ok(&[
        "check",
        &base,
        "--set",
        "particles.restitution=1",
        "--set",
        "model.stress=mppic",
    ]);
}

#[test]
fn run_rejects_bad_input_before_running() {
    let out = common::temp_out_dir("bad-input");
    let out = out.display().to_string();
    // --backend gpu with no usable adapter (here: none matches the name filter) fails at once,
    // naming the filter; it never falls back silently.
    assert_fails_with_env(
        &[
            "run",
            &fixture("base.toml"),
            "--backend",
            "gpu",
            "--out",
            &out,
        ],
        &[("FLUIDBED_ADAPTER", "no-such-adapter")],
        &["--backend gpu", "FLUIDBED_ADAPTER"],
    );
    assert_fails_with(
        &[
            "run",
            &fixture("overpacked.toml"),
            "--backend",
            "cpu",
            "--out",
            &out,
        ],
        &["bed.solids_fraction"],
    );
    assert_fails_with(
        &["run", &fixture("base.toml"), "--end-time=-1", "--out", &out],
        &["output.end_time"],
    );
    assert!(
        !std::path::Path::new(&out).exists(),
        "a rejected run must not create its output folder"
    );
}

/// The commands' own inputs: benchmarks, backends, flags, pipes and `check`'s estimates.
mod commands;
