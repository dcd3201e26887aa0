//! `fluidbed compare PROFILE.csv MEASURED.csv` (SPEC §8, paper eq. 16–17): the printed RMSD and
//! CV against values worked out by hand, and one-line errors naming the file and column.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn fluidbed(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fluidbed"))
        .args(args)
        .output()
        .expect("the fluidbed binary runs")
}

/// A fresh folder holding `profile.csv` (predicted) and `measured.csv`.
fn write_pair(tag: &str, profile: &str, measured: &str) -> (PathBuf, String, String) {
    let dir = std::env::temp_dir().join(format!("fluidbed-compare-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let write = |name: &str, text: &str| {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path.display().to_string()
    };
    let p = write("profile.csv", profile);
    let m = write("measured.csv", measured);
    (dir, p, m)
}

/// Predicted: two value columns on x = 0, 0.1, 0.2, 0.3, rows out of order.
const PROFILE: &str = "x,solids_fraction,velocity\n\
                       0.1,0.40,1.0\n\
                       0.0,0.50,1.0\n\
                       0.2,0.45,1.0\n\
                       0.3,0.30,1.0\n";
/// Measured: three points inside [0, 0.3] and two outside.
const MEASURED: &str = "# x in m\n\
                        x,measured\n\
                        -0.05,0.50\n\
                        0.05,0.44\n\
                        0.15,0.43\n\
                        0.25,0.40\n\
                        0.35,0.20\n";

/// The number after `label ` and before the next `,` or ` `.
fn number_after(line: &str, label: &str) -> f64 {
    let rest = &line[line
        .find(label)
        .unwrap_or_else(|| panic!("{label} in {line}"))
        + label.len()..];
    let end = rest.find([',', ' ']).unwrap_or(rest.len());
    rest[..end]
        .parse()
        .unwrap_or_else(|_| panic!("number after {label} in {line}"))
}

fn fails_with(args: &[&str], needles: &[&str]) {
    let out = fluidbed(args);
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(
        lines.len(),
        1,
        "{args:?}: expected one line, got:\n{stderr}"
    );
    assert!(lines[0].starts_with("error: "), "{}", lines[0]);
    for needle in needles {
        assert!(
            lines[0].contains(needle),
            "`{needle}` missing from: {}",
            lines[0]
        );
    }
}

#[test]
fn rmsd_and_cv_match_the_hand_values() {
    let (dir, profile, measured) = write_pair("known", PROFILE, MEASURED);
    // Predicted at 0.05, 0.15, 0.25: 0.45, 0.425, 0.375; measured 0.44, 0.43, 0.40.
    let y = [0.45, 0.425, 0.375];
    let x = [0.44, 0.43, 0.40];
    let sq = |a: &[f64; 3]| a.iter().map(|v| v * v).sum::<f64>() / 3.0;
    let rmsd = (sq(&[y[0] - x[0], y[1] - x[1], y[2] - x[2]])).sqrt();
    let cv = rmsd / sq(&x).sqrt();
    for args in [
        vec!["compare", &profile, &measured],
        // The same columns named explicitly; --column is not in MEASURED, whose only other
        // column is then used.
        vec![
            "compare",
            &profile,
            &measured,
            "--coordinate",
            "x",
            "--column",
            "solids_fraction",
        ],
        vec![
            "compare",
            &profile,
            &measured,
            "--column",
            "solids_fraction",
            "--measured-column",
            "measured",
        ],
    ] {
        let out = fluidbed(&args);
        let stdout = String::from_utf8_lossy(&out.stdout).to_string();
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let line = stdout.trim();
        assert_eq!(stdout.lines().count(), 1, "{stdout}");
        assert!(
            (number_after(line, "RMSD ") - rmsd).abs() < 1e-12,
            "{line} vs {rmsd}"
        );
        assert!(
            (number_after(line, "CV ") - cv).abs() < 1e-12,
            "{line} vs {cv}"
        );
        let tail = format!("(3 points of {measured}; 2 outside {profile}'s range skipped)");
        assert!(line.ends_with(&tail), "{line}");
    }
    // Another value column: velocity 1 everywhere against 0.44, 0.43, 0.40.
    let out = fluidbed(&["compare", &profile, &measured, "--column", "velocity"]);
    let line = String::from_utf8_lossy(&out.stdout).trim().to_string();
    let d = [0.56, 0.57, 0.60];
    let expected = (d.iter().map(|v| v * v).sum::<f64>() / 3.0).sqrt();
    assert!(
        (number_after(&line, "RMSD ") - expected).abs() < 1e-12,
        "{line}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn bad_columns_and_values_are_one_line_errors() {
    let (dir, profile, measured) = write_pair("bad", PROFILE, MEASURED);
    fails_with(
        &["compare", &profile, &measured, "--column", "porosity"],
        &[&profile, "no column 'porosity'", "solids_fraction"],
    );
    fails_with(
        &[
            "compare",
            &profile,
            &measured,
            "--measured-column",
            "bubble_probability",
        ],
        &[&measured, "no column 'bubble_probability'"],
    );
    fails_with(
        &["compare", &profile, &measured, "--coordinate", "y"],
        &[&profile, "no column 'y'"],
    );
    let missing = Path::new(&dir).join("absent.csv").display().to_string();
    fails_with(&["compare", &profile, &missing], &[&missing]);
    let _ = std::fs::remove_dir_all(&dir);

    let (dir, profile, measured) = write_pair("nan", PROFILE, "x,measured\n0.05,0.44\n0.15,n/a\n");
    fails_with(
        &["compare", &profile, &measured],
        &[
            &format!("{measured} line 3"),
            "'measured'",
            "'n/a' is not a number",
        ],
    );
    let _ = std::fs::remove_dir_all(dir);
}
