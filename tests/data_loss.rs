//! No lost or mixed results (issue 14): a run owns its folder. `--force` clears what an earlier
//! run wrote only once the new case is known to start, and only the files a run writes; every
//! file names the run it belongs to (a restart keeps the id); a killed run is visible as one and
//! its temporary files do not outlive the next run. CPU backend, the 10 x 20 base case.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;

fn base() -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/base.toml")
        .display()
        .to_string()
}

/// `fluidbed run base.toml --backend cpu --quiet --out OUT ARGS...`
fn run(out: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_fluidbed"))
        .args(["run", &base(), "--backend", "cpu", "--quiet", "--out"])
        .arg(out)
        .args(["--set", "output.snapshots=true"])
        .args(args)
        .output()
        .expect("fluidbed runs")
}

fn ok(out: &Path, args: &[&str]) {
    let o = run(out, args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn summary(out: &Path) -> serde_json::Value {
    serde_json::from_str(&read(&out.join("summary.json"))).unwrap()
}

fn snapshots(out: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(out.join("snapshots"))
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    v.sort();
    v
}

/// The run id of each file that carries one.
fn run_ids(out: &Path) -> Vec<(String, String)> {
    let mut ids = vec![(
        "summary.json".to_string(),
        summary(out)["run_id"]
            .as_str()
            .unwrap_or("none")
            .to_string(),
    )];
    let first = |p: &str| read(&out.join(p)).lines().next().unwrap_or("").to_string();
    let case = first("case.toml");
    ids.push((
        "case.toml".into(),
        case.trim_start_matches("# run_id = ")
            .trim_matches('"')
            .into(),
    ));
    ids.push((
        "probes.csv".into(),
        first("probes.csv").trim_start_matches("# run_id = ").into(),
    ));
    let title = read(&out.join("fields.vtk"))
        .lines()
        .nth(1)
        .unwrap_or("")
        .to_string();
    ids.push((
        "fields.vtk".into(),
        title.rsplit(' ').next().unwrap().into(),
    ));
    for name in snapshots(out) {
        let file = std::fs::File::open(out.join("snapshots").join(&name)).unwrap();
        let reader = png::Decoder::new(file).read_info().unwrap();
        let text = reader.info().uncompressed_latin1_text.iter();
        let id = text
            .filter(|t| t.keyword == "run_id")
            .map(|t| t.text.clone())
            .next()
            .unwrap_or_else(|| "none".into());
        ids.push((format!("snapshots/{name}"), id));
    }
    ids
}

fn the_run_id(out: &Path) -> String {
    let ids = run_ids(out);
    let id = ids[0].1.clone();
    assert!(id.len() > 16, "{ids:?}");
    for (file, other) in &ids {
        assert_eq!(other, &id, "{file} names another run: {ids:?}");
    }
    id
}

/// A rerun refused at seeding (50 parcels on 50 bed cells at εmax: `run` refuses it at its
/// first output) leaves the earlier run byte for byte: today's code had emptied probes.csv to
/// its header and left summary.json saying "running".
#[test]
fn a_rerun_refused_at_seeding_keeps_the_earlier_run() {
    let out = common::temp_out_dir("data-loss-seeding");
    ok(&out, &[]);
    let files = ["probes.csv", "summary.json", "case.toml", "fields.vtk"];
    let before: Vec<String> = files.iter().map(|f| read(&out.join(f))).collect();
    let o = run(
        &out,
        &[
            "--force",
            "--set",
            "bed.solids_fraction=0.6",
            "--set",
            "bed.parcels=50",
        ],
    );
    assert_eq!(o.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&o.stderr).contains("seeded bed"));
    for (f, old) in files.iter().zip(&before) {
        assert_eq!(&read(&out.join(f)), old, "{f} changed by a refused rerun");
    }
    assert_eq!(summary(&out)["status"], "ok");
    std::fs::remove_dir_all(&out).unwrap();
}

/// A shorter rerun leaves none of the earlier run's later snapshots (3 outputs, then 2), and
/// `--force` removes only files a run writes: the user's notes stay, in the folder and in
/// snapshots/.
#[test]
fn a_shorter_rerun_clears_only_what_the_earlier_run_wrote() {
    let out = common::temp_out_dir("data-loss-shorter");
    ok(&out, &[]);
    assert_eq!(snapshots(&out).len(), 3, "end 0.01 s, every 0.005 s");
    let old_id = the_run_id(&out);
    std::fs::write(out.join("notes.txt"), "mine").unwrap();
    std::fs::write(out.join("snapshots").join("README"), "mine too").unwrap();
    ok(&out, &["--force", "--end-time", "0.005"]);
    assert_eq!(
        snapshots(&out),
        [
            "README",
            "solids_fraction_000000.png",
            "solids_fraction_000001.png"
        ]
    );
    assert_eq!(read(&out.join("notes.txt")), "mine");
    std::fs::remove_file(out.join("snapshots").join("README")).unwrap();
    let new_id = the_run_id(&out);
    assert_ne!(old_id, new_id);
    std::fs::remove_dir_all(&out).unwrap();
}

/// Every file says which run wrote it, and a restart (`--restart`) continues under the same id.
#[test]
fn every_file_names_its_run_and_a_restart_keeps_it() {
    let out = common::temp_out_dir("data-loss-id");
    ok(&out, &[]);
    let id = the_run_id(&out);
    let checkpoint = out.join("checkpoint.bin").display().to_string();
    ok(&out, &["--end-time", "0.02", "--restart", &checkpoint]);
    assert_eq!(snapshots(&out).len(), 5, "0 to 0.02 s every 0.005 s");
    assert_eq!(the_run_id(&out), id);
    assert_eq!(summary(&out)["status"], "ok");
    std::fs::remove_dir_all(&out).unwrap();
}

/// A killed rerun leaves a summary.json that says "running" under the new run's id (not the
/// earlier run's "ok" beside the new probes), and the temporary files a killed writer leaves
/// are gone after the next run (a `--force` rerun and a restart alike).
#[test]
fn a_killed_rerun_is_visible_and_leaves_no_temporary_files() {
    let out = common::temp_out_dir("data-loss-killed");
    ok(&out, &[]);
    let old_id = the_run_id(&out);
    let mut child = Command::new(env!("CARGO_BIN_EXE_fluidbed"))
        .args([
            "run",
            &base(),
            "--backend",
            "cpu",
            "--quiet",
            "--force",
            "--out",
        ])
        .arg(&out)
        .args(["--end-time", "100", "--set", "output.interval=0.001"])
        .spawn()
        .unwrap();
    let probes = out.join("probes.csv");
    let started = std::time::Instant::now();
    while std::fs::read_to_string(&probes).map_or(0, |t| t.lines().count()) < 5
        || std::fs::read_to_string(&probes).is_ok_and(|t| t.contains(&old_id))
    {
        assert!(started.elapsed().as_secs() < 60, "the rerun did not start");
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let s = summary(&out);
    assert_eq!(s["status"], "running", "{s}");
    let new_id = s["run_id"].as_str().unwrap().to_string();
    assert_ne!(new_id, old_id);
    assert_eq!(
        read(&probes).lines().next().unwrap(),
        format!("# run_id = {new_id}")
    );
    // What a writer killed between its write and its rename leaves behind.
    let plant = |dir: &Path| -> Vec<PathBuf> {
        let t = vec![
            dir.join(".summary.json.999999.0.tmp"),
            dir.join("snapshots")
                .join(".solids_fraction_000007.png.999999.1.tmp"),
        ];
        for p in &t {
            std::fs::write(p, "partial").unwrap();
        }
        t
    };
    for tmp in plant(&out) {
        assert!(tmp.exists());
    }
    let planted = plant(&out);
    ok(&out, &["--force"]);
    for p in &planted {
        assert!(!p.exists(), "{} survived a --force rerun", p.display());
    }
    let planted = plant(&out);
    let checkpoint = out.join("checkpoint.bin").display().to_string();
    ok(&out, &["--end-time", "0.015", "--restart", &checkpoint]);
    for p in &planted {
        assert!(!p.exists(), "{} survived a restart", p.display());
    }
    std::fs::remove_dir_all(&out).unwrap();
}

/// Every file of every kind a run writes: the base case with snapshots (PNG and CSV), the
/// ParaView series with parcels, a point and a line probe and statistics samples.
const EVERY_OUTPUT: &[&str] = &[
    "--set",
    "output.snapshot_csv=true",
    "--set",
    "output.vtk_parcels=true",
    "--set",
    "output.checkpoint_interval=0.005",
    "--set",
    "statistics.start=0.0",
    "--set",
    "statistics.interval=0.002",
];

/// The run id a file names, by its kind: the `# run_id = …` first line of a CSV file (and the
/// `run_id = "…"` one of case.toml), the `run_id` text chunk of a PNG, the
/// `<!-- run_id = … -->` comment atop a VTK XML file, summary.json's `run_id`, fields.vtk's
/// title and the checkpoint's case. None for a file that names no run.
fn run_id_in(path: &Path) -> Option<String> {
    let name = path.file_name()?.to_str()?;
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
    let text = || std::fs::read(path).unwrap();
    let after = |bytes: &[u8], prefix: &str, end: &str| -> Option<String> {
        let s = String::from_utf8_lossy(bytes);
        let at = s.find(prefix)? + prefix.len();
        Some(s[at..at + s[at..].find(end)?].to_string())
    };
    match ext {
        _ if name == "summary.json" => summary(path.parent()?)["run_id"]
            .as_str()
            .map(str::to_string),
        _ if name == "checkpoint.bin" => {
            let c = fluidbed::io::checkpoint::Checkpoint::read(path).ok()?;
            fluidbed::run::run_id_of(&c.header.case_toml)
        }
        "toml" => fluidbed::run::run_id_of(&read(path)),
        "csv" => read(path)
            .lines()
            .next()?
            .strip_prefix("# run_id = ")
            .map(str::to_string),
        "png" => {
            let file = std::fs::File::open(path).unwrap();
            let reader = png::Decoder::new(file).read_info().unwrap();
            let texts = &reader.info().uncompressed_latin1_text;
            let id = texts.iter().find(|t| t.keyword == "run_id");
            id.map(|t| t.text.clone())
        }
        "vti" | "vtp" | "pvd" => {
            // Right after the XML declaration, before any binary data.
            let bytes = text();
            let head = &bytes[..bytes.len().min(200)];
            assert!(head.starts_with(b"<?xml version=\"1.0\"?>\n<!-- run_id = "));
            after(head, "<!-- run_id = ", " -->")
        }
        "vtk" => after(&text(), "fluidbed cell data, run_id ", "\n"),
        _ => None,
    }
}

/// Every file below `dir`, recursively.
fn all_files(dir: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            files.extend(all_files(&p));
        } else {
            files.push(p);
        }
    }
    files.sort();
    files
}

/// Every file a short run writes names the run (issue 14: "every file of a run says which run
/// it belongs to"), a restart's files too; the repo's readers still read them (probes.csv,
/// the probe and statistics CSVs through `compare`, the VTK files through tests/vtk_series.rs).
#[test]
fn every_file_of_every_kind_names_the_run() {
    let dir = common::temp_out_dir("data-loss-every-file");
    std::fs::create_dir_all(&dir).unwrap();
    // The base case with a line probe and a point probe (probes/<name>.csv, <name>_profile.csv).
    let case = dir.join("probed.toml");
    let text = read(Path::new(&base()))
        + "\n[[probe]]\nname = \"line\"\nfrom = [0.0, 0.02]\nto = [0.1, 0.02]\npoints = 5\n\
           [[probe]]\nname = \"spot\"\nat = [0.05, 0.01]\n";
    std::fs::write(&case, text).unwrap();
    let out = dir.join("out");
    let go = |extra: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_fluidbed"))
            .args(["run", case.to_str().unwrap(), "--backend", "cpu", "--quiet"])
            .args(["--set", "output.snapshots=true", "--out"])
            .arg(&out)
            .args(EVERY_OUTPUT)
            .args(extra)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    go(&[]);
    let checkpoint = out.join("checkpoint.bin").display().to_string();
    go(&["--end-time", "0.015", "--restart", &checkpoint]);
    let id = summary(&out)["run_id"].as_str().unwrap().to_string();
    let files = all_files(&out);
    let kinds: std::collections::BTreeSet<String> = files
        .iter()
        .map(|p| {
            let folder = p.parent().unwrap().strip_prefix(&out).unwrap();
            let ext = p.extension().and_then(|e| e.to_str()).unwrap_or("");
            format!("{}/*.{ext}", folder.display())
        })
        .collect();
    // What the run wrote, by folder and kind: a new writer without a run id fails below.
    let expected = [
        "/*.bin",
        "/*.csv",
        "/*.json",
        "/*.pvd",
        "/*.toml",
        "/*.vtk",
        "probes/*.csv",
        "snapshots/*.csv",
        "snapshots/*.png",
        "statistics/*.csv",
        "statistics/*.png",
        "vtk/*.vti",
        "vtk/*.vtp",
    ];
    assert_eq!(
        kinds.iter().map(String::as_str).collect::<Vec<_>>(),
        expected
    );
    for p in &files {
        assert_eq!(
            run_id_in(p).as_deref(),
            Some(id.as_str()),
            "{}",
            p.display()
        );
    }
    // The readers skip the comment: compare reads a probe profile, the series' CSVs parse.
    let profile = out.join("probes").join("line_profile.csv");
    let o = Command::new(env!("CARGO_BIN_EXE_fluidbed"))
        .args([
            "compare",
            profile.to_str().unwrap(),
            profile.to_str().unwrap(),
        ])
        .args(["--coordinate", "x", "--column", "solids_fraction"])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(String::from_utf8_lossy(&o.stdout).contains("RMSD"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Two runs into one folder (issue 30): the second, `--force` and all, is refused in one line
/// naming the first's pid, before it touches anything; the first's files are all its own (one
/// run id in every file, one probes.csv row per output of its end time); the lock file goes
/// with the run. A lock file left by a killed run holds no lock, so a later run takes over.
#[test]
fn a_second_run_into_a_folder_in_use_is_refused_and_the_first_keeps_it() {
    let out = common::temp_out_dir("data-loss-concurrent");
    // Long enough (a few seconds of the base case) to be running when the second starts.
    let first = Command::new(env!("CARGO_BIN_EXE_fluidbed"))
        .args(["run", &base(), "--backend", "cpu", "--quiet", "--out"])
        .arg(&out)
        .args(["--set", "output.snapshots=true", "--end-time", "0.6"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let probes = out.join("probes.csv");
    let started = std::time::Instant::now();
    while std::fs::read_to_string(&probes).map_or(0, |t| t.lines().count()) < 4 {
        assert!(
            started.elapsed().as_secs() < 60,
            "the first run did not start"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let lock = std::fs::read_to_string(out.join(".fluidbed.lock")).unwrap();
    assert!(lock.contains(&format!("pid = {}", first.id())), "{lock}");
    let second = run(
        &out,
        &["--force", "--end-time", "0.1", "--set", "bed.seed=2"],
    );
    let err = String::from_utf8_lossy(&second.stderr);
    assert_eq!(second.status.code(), Some(1), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.contains("in use") && err.contains(&format!("pid {}", first.id())),
        "{err}"
    );
    let o = first.wait_with_output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let id = the_run_id(&out);
    assert_eq!(summary(&out)["status"], "ok");
    // Outputs at 0, 0.005, ..., 0.6 s: 121 rows after the run-id and header lines, each once.
    let rows = fluidbed::io::output::parse_probes_csv(&read(&probes)).unwrap();
    assert_eq!(rows.len(), 121, "{:?}", rows.last());
    assert!((rows.last().unwrap().time - 0.6).abs() < 1e-3);
    assert_eq!(snapshots(&out).len(), 121);
    assert!(read(&out.join("case.toml")).contains("seed = 1"));
    assert!(
        !out.join(".fluidbed.lock").exists(),
        "the lock went with the run"
    );
    // A lock file whose owner died (the OS lock went with it) is taken over.
    std::fs::write(
        out.join(".fluidbed.lock"),
        "pid = 999999999\ncommand = run\n",
    )
    .unwrap();
    ok(&out, &["--force"]);
    assert_ne!(the_run_id(&out), id);
    std::fs::remove_dir_all(&out).unwrap();
}

/// Every ending is recorded (issue 30): a run that fails midway on a write (here a snapshot
/// whose name a folder holds, as a full disk would fail it) ends with summary.json saying
/// "failed" and why, not "running"; where summary.json itself cannot be written, the last line
/// on stderr says so.
#[test]
fn a_run_that_fails_on_a_write_says_so_in_its_summary_or_on_stderr() {
    let out = common::temp_out_dir("data-loss-failed-write");
    // Snapshot 1 (of 0, 1, 2) cannot be written: its path is a folder with a file in it.
    let blocker = out.join("snapshots/solids_fraction_000001.png");
    std::fs::create_dir_all(&blocker).unwrap();
    std::fs::write(blocker.join("keep"), "x").unwrap();
    let o = run(&out, &["--force"]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("solids_fraction_000001.png"), "{err}");
    let s = summary(&out);
    assert_eq!(s["status"], "failed", "{s}");
    assert!(
        s["failure"]
            .as_str()
            .unwrap()
            .contains("solids_fraction_000001.png"),
        "{s}"
    );
    assert!(s["run_id"].as_str().is_some_and(|id| id.len() > 16), "{s}");
    std::fs::remove_dir_all(&out).unwrap();
    // summary.json itself cannot be written (a restart, its path now a folder): the error
    // line, the last on stderr, names it.
    ok(&out, &[]);
    std::fs::remove_file(out.join("summary.json")).unwrap();
    std::fs::create_dir_all(out.join("summary.json/keep")).unwrap();
    let checkpoint = out.join("checkpoint.bin").display().to_string();
    let o = run(&out, &["--end-time", "0.015", "--restart", &checkpoint]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    let last = err.lines().last().unwrap_or("");
    assert!(
        last.starts_with("error: ") && last.contains("summary.json"),
        "{err}"
    );
    std::fs::remove_dir_all(&out).unwrap();
}
