//! `fluidbed new CASE.toml`: a commented template that names every case key (in a TOML key or,
//! for the keys that default to unset, a commented-out line), that `check` accepts and `run`
//! starts; an existing file is kept unless `--force`. `run --help` and `check --help` end with
//! examples, and the `check` examples work as written.

use std::path::Path;
use std::process::Command;

mod common;

fn fluidbed(dir: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_fluidbed"))
        .current_dir(dir)
        .args(args)
        .output()
        .expect("fluidbed runs")
}

#[test]
fn new_writes_every_key_and_check_and_run_accept_it() {
    let dir = common::temp_out_dir("new_case");
    std::fs::create_dir_all(&dir).unwrap();
    let o = fluidbed(&dir, &["new", "my_bed.toml"]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(dir.join("my_bed.toml")).unwrap();
    let value: toml::Value = toml::from_str(&text).unwrap();
    let mut keys = fluidbed::io::case::valid_keys();
    keys.retain(|k| k != "probe");
    keys.extend(["at", "from", "to", "points", "name"].map(|k| format!("probe.{k}")));
    for key in &keys {
        let (section, leaf) = key.rsplit_once('.').unwrap_or(("", key));
        let table = match section {
            "" => Some(&value),
            "probe" => None,
            s => value.get(s),
        };
        let written = match section {
            "probe" => value["probe"]
                .as_array()
                .unwrap()
                .iter()
                .any(|p| p.get(leaf).is_some()),
            _ => table.and_then(|t| t.get(leaf)).is_some(),
        };
        let commented = text.contains(&format!("\n# {leaf} = "));
        assert!(written || commented, "the template does not name {key}");
    }
    let check = fluidbed(&dir, &["check", "my_bed.toml"]);
    let out = String::from_utf8_lossy(&check.stdout);
    assert!(
        check.status.success() && out.starts_with("my_bed: valid"),
        "{out}"
    );
    let run = fluidbed(
        &dir,
        &[
            "run",
            "my_bed.toml",
            "--backend",
            "cpu",
            "--quiet",
            "--end-time",
            "0.002",
        ],
    );
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn new_keeps_an_existing_file_unless_forced() {
    let dir = common::temp_out_dir("new_case_force");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("mine.toml"), "name = \"mine\"\n").unwrap();
    let o = fluidbed(&dir, &["new", "mine.toml"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(
        err,
        "error: 'mine.toml' exists; pass --force to overwrite it\n"
    );
    assert_eq!(
        std::fs::read_to_string(dir.join("mine.toml")).unwrap(),
        "name = \"mine\"\n"
    );
    assert!(fluidbed(&dir, &["new", "mine.toml", "--force"])
        .status
        .success());
    let text = std::fs::read_to_string(dir.join("mine.toml")).unwrap();
    assert!(text.contains("[numerics]"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn help_ends_with_examples_and_the_check_examples_work() {
    let dir = common::temp_out_dir("help_examples");
    std::fs::create_dir_all(&dir).unwrap();
    let repo = env!("CARGO_MANIFEST_DIR");
    for command in ["run", "check"] {
        let help = fluidbed(&dir, &[command, "--help"]);
        let text = String::from_utf8_lossy(&help.stdout).to_string();
        assert!(text.contains("\nExamples:\n"), "{command} --help: {text}");
        let examples: Vec<&str> = text
            .lines()
            .filter_map(|l| l.strip_prefix("  fluidbed "))
            .collect();
        assert!(examples.len() >= 2, "{command} --help: {text}");
        if command != "check" {
            continue;
        }
        // The examples name cases/ of the repository and a my_bed.toml from `fluidbed new`.
        assert!(fluidbed(&dir, &["new", "my_bed.toml"]).status.success());
        std::os::unix::fs::symlink(Path::new(repo).join("cases"), dir.join("cases")).unwrap();
        for example in examples {
            let args: Vec<&str> = example.split_whitespace().collect();
            let o = fluidbed(&dir, &args);
            assert!(
                o.status.success(),
                "fluidbed {example}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
        }
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The shipped cases travel with the binary (issue 30): `fluidbed cases` lists every file of
/// cases/ and no other, `new --from NAME` writes a copy byte for byte, and `check NAME` reads
/// the shipped copy from a folder without cases/; an unknown name is refused naming the valid
/// ones.
#[test]
fn shipped_cases_are_listed_and_copied_from_any_folder() {
    let dir = common::temp_out_dir("shipped_cases");
    std::fs::create_dir_all(&dir).unwrap();
    let repo = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases");
    let mut files: Vec<String> = std::fs::read_dir(&repo)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|f| f.ends_with(".toml"))
        .collect();
    files.sort();
    let o = fluidbed(&dir, &["cases"]);
    assert!(o.status.success());
    let listed = String::from_utf8_lossy(&o.stdout).to_string();
    let mut names: Vec<String> = listed
        .lines()
        .take_while(|l| !l.is_empty())
        .map(|l| format!("{}.toml", l.split_whitespace().next().unwrap()))
        .collect();
    names.sort();
    assert_eq!(names, files, "{listed}");
    for file in &files {
        let name = file.trim_end_matches(".toml");
        let o = fluidbed(&dir, &["new", "--from", name, file]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert_eq!(
            std::fs::read(dir.join(file)).unwrap(),
            std::fs::read(repo.join(file)).unwrap(),
            "{file}: the copy differs from cases/"
        );
    }
    let o = fluidbed(
        &dir,
        &["check", "cases/kuipers_single_bubble.toml", "--no-estimate"],
    );
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).starts_with("kuipers_single_bubble: valid"));
    let o = fluidbed(&dir, &["new", "--from", "kuipers", "x.toml"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        err.contains("--from kuipers") && err.contains("kuipers_single_bubble"),
        "{err}"
    );
    assert!(!dir.join("x.toml").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}
