//! Many runs, `jobs` at a time, each in its own folder, reusing a folder that already holds a
//! finished run of exactly the same case and continuing one that a killed batch left at a
//! checkpoint (`fluidbed report`, `fluidbed bench accuracy`).

use super::{
    case_toml, checkpoint_path, load_checkpoint_for, run_case, without_run_id, BackendChoice,
    RunOptions,
};
use crate::io::case::Case;
use crate::{Error, Result};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

/// One run of a batch.
#[derive(Clone, Debug)]
pub struct BatchRun {
    /// Shown in progress lines and errors.
    pub name: String,
    pub dir: PathBuf,
    pub case: Case,
    pub backend: BackendChoice,
}

/// CPU time (s) this thread has used, user and system (Linux: /proc/thread-self/stat, in
/// clock ticks of 1/100 s); NaN elsewhere. A CPU-backend run computes on its calling thread
/// only, so this is its compute time whatever else loads the machine.
pub fn thread_cpu_seconds() -> f64 {
    let Ok(stat) = std::fs::read_to_string("/proc/thread-self/stat") else {
        return f64::NAN;
    };
    // Fields after the parenthesised command name: state is field 3, utime 14, stime 15.
    let Some(rest) = stat.rsplit_once(')').map(|(_, r)| r) else {
        return f64::NAN;
    };
    let f: Vec<&str> = rest.split_whitespace().collect();
    match (
        f.get(11).and_then(|v| v.parse::<f64>().ok()),
        f.get(12).and_then(|v| v.parse::<f64>().ok()),
    ) {
        (Some(u), Some(s)) => (u + s) / 100.0,
        _ => f64::NAN,
    }
}

/// Where a batch keeps a run's timing beside its folder: `<dir>.timing.json`, with the wall
/// and thread CPU seconds of the invocation that ran it (kept when the run is reused).
pub fn timing_path(dir: &Path) -> PathBuf {
    let mut name = dir.file_name().unwrap_or_default().to_os_string();
    name.push(".timing.json");
    dir.with_file_name(name)
}

/// Whether `dir` holds a finished, successful run of exactly `case`. The written case is read
/// back through the current schema, so a run written before a key existed matches when the
/// key's default is the case's value (a new key whose default changes nothing reruns nothing).
pub fn reusable(dir: &Path, case: &Case) -> bool {
    let Ok(written) = std::fs::read_to_string(dir.join("case.toml")) else {
        return false;
    };
    let Ok(summary) = std::fs::read_to_string(dir.join("summary.json")) else {
        return false;
    };
    let ok = serde_json::from_str::<serde_json::Value>(&summary)
        .map(|s| {
            // Finished: a rerun of the same case would write the same files.
            ["ok", "overpacked", "unphysical", "elutriating"]
                .contains(&s["status"].as_str().unwrap_or(""))
        })
        .unwrap_or(false);
    let Ok(written) = toml::from_str::<Case>(without_run_id(&written)) else {
        return false;
    };
    ok && matches!((case_toml(case), case_toml(&written)), (Ok(a), Ok(b)) if a == b)
}

/// Run (or reuse) every run, `jobs` at a time, with one progress line per run (prefixed by
/// `label`) when `progress`. The first failure stops the batch and is returned, named.
pub fn run_batch(runs: &[BatchRun], jobs: usize, progress: bool, label: &str) -> Result<()> {
    match run_batch_each(runs, jobs, progress, label, true)
        .into_iter()
        .flatten()
        .next()
    {
        Some(e) => Err(e),
        None => Ok(()),
    }
}

/// Like [`run_batch`], but every run is tried (unless `stop_on_failure`): each run's error,
/// named, or `None`; a run not tried after a stop is `None` too.
pub fn run_batch_each(
    runs: &[BatchRun],
    jobs: usize,
    progress: bool,
    label: &str,
    stop_on_failure: bool,
) -> Vec<Option<Error>> {
    let start = Instant::now();
    let total = runs.len();
    let next = Mutex::new(0usize);
    let done = AtomicUsize::new(0);
    let failures: Mutex<Vec<Option<Error>>> = Mutex::new((0..total).map(|_| None).collect());
    let stopped = std::sync::atomic::AtomicBool::new(false);
    std::thread::scope(|scope| {
        for _ in 0..jobs.max(1) {
            scope.spawn(|| loop {
                let k = {
                    let mut n = next.lock().expect("queue");
                    if *n >= total || stopped.load(Ordering::Relaxed) {
                        return;
                    }
                    *n += 1;
                    *n - 1
                };
                let run = &runs[k];
                let t = Instant::now();
                let how = if reusable(&run.dir, &run.case) {
                    Ok("reused")
                } else {
                    let restart = resumable(&run.dir, &run.case);
                    let continued = restart.is_some();
                    let opts = RunOptions {
                        backend: run.backend,
                        out_dir: run.dir.clone(),
                        force: true,
                        progress: false,
                        restart,
                        label: Some(format!("{label} run {}", run.name)),
                    };
                    let cpu = thread_cpu_seconds();
                    let ran = run_case(&run.case, &opts)
                        .map(|()| if continued { "continued" } else { "ran" });
                    // A continued run's CPU time before the kill is unknown: null, not a part.
                    let cpu = (!continued).then(|| thread_cpu_seconds() - cpu);
                    let timing = serde_json::json!({
                        "wall_seconds": t.elapsed().as_secs_f64(),
                        "thread_cpu_seconds": cpu,
                        "continued": continued,
                    });
                    // Timing is a convenience for benchmarks: a run without it is still a run.
                    let _ = crate::io::output::write_atomic(
                        &timing_path(&run.dir),
                        timing.to_string().as_bytes(),
                    );
                    ran
                };
                match how {
                    Ok(how) => {
                        let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                        if progress {
                            let elapsed = start.elapsed().as_secs_f64();
                            eprintln!(
                                "{label}: {n}/{total} {} {how} in {:.0} s ({:.0} s so far, eta {:.0} s)",
                                run.name,
                                t.elapsed().as_secs_f64(),
                                elapsed,
                                elapsed / n as f64 * (total - n) as f64
                            );
                        }
                    }
                    Err(e) => {
                        let e = Error::Input(format!("{label} run {}: {e}", run.name));
                        if progress && !stop_on_failure {
                            eprintln!("{e}");
                        }
                        failures.lock().expect("failures")[k] = Some(e);
                        if stop_on_failure {
                            stopped.store(true, Ordering::Relaxed);
                            return;
                        }
                    }
                }
            });
        }
    });
    failures.into_inner().expect("failures")
}

/// The checkpoint a killed batch left in `dir`, when it was written by `case` before its end
/// time: the run continues from there (a CPU run bit for bit as if never stopped) instead of
/// starting again. A checkpoint of any other case is ignored, and the run starts afresh.
pub fn resumable(dir: &Path, case: &Case) -> Option<PathBuf> {
    let path = checkpoint_path(dir);
    let checkpoint = load_checkpoint_for(&path, case).ok()?;
    (checkpoint.header.solver.time < case.output.end_time).then_some(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_run_written_before_a_key_existed_is_reused_at_its_default() {
        let dir = std::env::temp_dir().join(format!("fluidbed_reusable_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/cases/hernandez_bubbling.toml");
        let case = crate::io::case::load_case(Path::new(path), &[]).unwrap();
        std::fs::write(dir.join("summary.json"), r#"{"status": "ok"}"#).unwrap();
        // The case as an older binary wrote it: without `numerics.packing_projection_passes`.
        let full = case_toml(&case).unwrap();
        let older: String = full
            .lines()
            .filter(|l| !l.starts_with("packing_projection_passes"))
            .map(|l| format!("{l}\n"))
            .collect();
        assert_ne!(older, full, "the key is in the written case");
        std::fs::write(dir.join("case.toml"), &older).unwrap();
        assert!(reusable(&dir, &case));
        // A case that asks for another value of it is not that run.
        let mut other = case.clone();
        other.numerics.packing_projection_passes = 2;
        assert!(!reusable(&dir, &other));
        // Nor is a different run, nor a failed one.
        let mut longer = case.clone();
        longer.output.end_time += 1.0;
        assert!(!reusable(&dir, &longer));
        std::fs::write(dir.join("summary.json"), r#"{"status": "failed"}"#).unwrap();
        assert!(!reusable(&dir, &case));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_batch_continues_a_run_from_its_checkpoint_as_if_never_stopped() {
        let root = std::env::temp_dir().join(format!("fluidbed_resume_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/cases/hernandez_bubbling.toml");
        let case = |end: &str| {
            let o = [
                "domain.nx=12",
                "domain.ny=18",
                "bed.parcels=1500",
                "output.interval=0.005",
                "output.checkpoint_interval=0.01",
                end,
            ];
            let o: Vec<String> = o.iter().map(|s| s.to_string()).collect();
            crate::io::case::load_case(Path::new(path), &o).unwrap()
        };
        let (short, long) = (case("output.end_time=0.01"), case("output.end_time=0.02"));
        let run = |dir: &str, case: &Case| BatchRun {
            name: dir.into(),
            dir: root.join(dir),
            case: case.clone(),
            backend: BackendChoice::Cpu,
        };
        // What a killed run leaves: a checkpoint before the case's end (here the end of a
        // shorter run of the same case, which a batch extends the same way).
        run_batch(
            &[run("whole", &long), run("stopped", &short)],
            1,
            false,
            "t",
        )
        .unwrap();
        assert_eq!(resumable(&root.join("whole"), &long), None, "finished");
        assert!(resumable(&root.join("stopped"), &long).is_some());
        // Another case's checkpoint is not continued: that run starts afresh.
        let mut other = long.clone();
        other.gas.inlet_velocity *= 1.1;
        assert_eq!(resumable(&root.join("stopped"), &other), None);
        run_batch(&[run("stopped", &long)], 1, false, "t").unwrap();
        let timing = std::fs::read_to_string(timing_path(&root.join("stopped"))).unwrap();
        assert!(timing.contains("\"continued\":true"), "{timing}");
        // On the CPU backend the continued run is the uninterrupted one, row for row.
        let rows = |dir: &str| {
            let text = std::fs::read_to_string(root.join(dir).join("probes.csv")).unwrap();
            text.lines()
                .filter(|l| !l.starts_with('#'))
                .map(|l| l.to_string())
                .collect::<Vec<_>>()
        };
        assert!(rows("whole").len() >= 5, "{:?}", rows("whole"));
        assert_eq!(rows("stopped"), rows("whole"));
        assert!(reusable(&root.join("stopped"), &long));
        std::fs::remove_dir_all(&root).unwrap();
    }
}
