//! A run with its output folder (`fluidbed run`): the folder and `case.toml`, a restart from a
//! checkpoint, the per-output files (probes.csv, probe series, snapshots, the ParaView
//! series), and at the end the time averages, probe profiles, bubble files, fields.vtk and
//! summary.json.

use super::summary::summary_json;
use super::*;
use crate::analysis::averages::TimeAverages;
use crate::analysis::probe_files::ProbeFiles;

/// The checkpoint of `out_dir`.
pub fn checkpoint_path(out_dir: &Path) -> PathBuf {
    out_dir.join("checkpoint.bin")
}

/// The checkpoint at `path`, refused unless it was written by `case` (the end time may differ:
/// a finished run can be extended).
pub fn load_checkpoint_for(path: &Path, case: &Case) -> Result<Checkpoint> {
    let c = Checkpoint::read(path)?;
    let mut written: Case = toml::from_str(&c.header.case_toml).map_err(|e| {
        Error::Input(format!(
            "{}: the case in the checkpoint does not parse: {}",
            path.display(),
            crate::io::case::one_line(&e.to_string())
        ))
    })?;
    written.output.end_time = case.output.end_time;
    let (a, b) = (case_toml(&written)?, case_toml(case)?);
    if a != b {
        let differ = a
            .lines()
            .zip(b.lines())
            .find(|(x, y)| x != y)
            .map_or("(one has more lines)".to_string(), |(x, y)| {
                format!("checkpoint `{x}`, case `{y}`")
            });
        return Err(Error::Input(format!(
            "{} was written by a different case: {differ}; restart with the case that wrote it",
            path.display()
        )));
    }
    if c.header.solver.time >= case.output.end_time {
        return Err(Error::Input(format!(
            "{} is at t = {} s, not before output.end_time = {} s: give a later --end-time",
            path.display(),
            c.header.solver.time,
            case.output.end_time
        )));
    }
    Ok(c)
}

pub use crate::io::output::RUN_ID_KEYWORD;

/// A fresh run id: the UTC start time and 32 random bits, `20250102T030405Z-1a2b3c4d`, so
/// ids sort by start and two runs started in the same second still differ.
pub fn new_run_id() -> String {
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default();
    let secs = now.as_secs();
    let (days, rem) = ((secs / 86_400) as i64, secs % 86_400);
    // Days since 1970-01-01 to a civil date (H. Hinnant's `civil_from_days`).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    let seed = now.as_nanos() as u64 ^ ((std::process::id() as u64) << 32);
    let random = crate::init::SplitMix64(seed).next_u64() as u32;
    format!(
        "{year:04}{month:02}{day:02}T{:02}{:02}{:02}Z-{random:08x}",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    )
}

/// The case as TOML, headed by a comment with the run id.
pub fn case_toml_with_run_id(case: &Case, run_id: &str) -> Result<String> {
    Ok(format!(
        "# {RUN_ID_KEYWORD} = \"{run_id}\"\n{}",
        case_toml(case)?
    ))
}

/// The run id of a case.toml (or a checkpoint's case) written by [`case_toml_with_run_id`].
pub fn run_id_of(case_toml: &str) -> Option<String> {
    let first = case_toml.lines().next()?;
    let id = first
        .strip_prefix(&format!("# {RUN_ID_KEYWORD} = \""))?
        .strip_suffix('"')?;
    Some(id.to_string())
}

/// A written case.toml without its run-id comment: what [`case_toml`] gives for its case.
pub fn without_run_id(case_toml: &str) -> &str {
    match run_id_of(case_toml) {
        Some(_) => case_toml.split_once('\n').map_or("", |(_, rest)| rest),
        None => case_toml,
    }
}

/// What a run's first files need: opens them for a new run ([`RunStart::begin`]) or a
/// restart ([`RunStart::resume`]).
struct RunStart<'a> {
    out: &'a Path,
    case: &'a Case,
    run_id: &'a str,
    backend: &'a str,
    restarted_from: Option<&'a Path>,
    probes: &'a [(String, crate::analysis::Probe)],
}

impl RunStart<'_> {
    /// A new run's folder, once the case is known to start: what an earlier run wrote there
    /// is cleared first (only its files: `output::clear_run_outputs`), then case.toml, the
    /// "running" summary and the probe files are written, before the first row.
    fn begin(&self) -> Result<(ProbeWriter, ProbeFiles)> {
        if self.out.is_dir() {
            output::clear_run_outputs(self.out)?;
        }
        output::prepare_out_dir(self.out, true)?;
        self.write_start_files()?;
        let comment = output::run_id_comment(self.run_id);
        Ok((
            ProbeWriter::create_with_comment(&self.out.join("probes.csv"), Some(&comment))?,
            ProbeFiles::create(&self.out.join("probes"), self.probes, Some(&comment))?,
        ))
    }

    /// A restart's folder: temporary files a killed run left are removed and the rows it
    /// wrote after its checkpoint (at `until`, s) dropped; the run appends from there (`rows`:
    /// the checkpoint's record of the rows so far).
    fn resume(&self, until: f64, rows: Vec<ProbeRow>) -> Result<(ProbeWriter, ProbeFiles)> {
        output::prepare_out_dir(self.out, true)?;
        output::remove_stale_temp_files(self.out)?;
        self.write_start_files()?;
        let path = self.out.join("probes.csv");
        output::truncate_csv_after(&path, until)?;
        Ok((
            ProbeWriter::append(&path, rows)?,
            ProbeFiles::resume(
                &self.out.join("probes"),
                self.probes,
                Some(&output::run_id_comment(self.run_id)),
                until,
            )?,
        ))
    }

    /// case.toml (the case as run, every default filled in: what produced these files, and
    /// what `fluidbed report` compares to reuse a finished run) and a summary.json that says
    /// "running" until the run ends, so a killed run is visible as one.
    fn write_start_files(&self) -> Result<()> {
        output::write_atomic(
            &self.out.join("case.toml"),
            case_toml_with_run_id(self.case, self.run_id)?.as_bytes(),
        )?;
        mark_running(
            &self.out.join("summary.json"),
            serde_json::json!({
                "case": self.case.name,
                "run_id": self.run_id,
                "backend": self.backend,
                "status": "running",
                "restarted_from": self.restarted_from.map(|p| p.display().to_string()),
            }),
        )
    }
}

/// The summary.json files of this process's runs that say "running" (path, contents): what a
/// second signal turns into "killed" ([`kill_now`]), and what a run that fails midway turns into
/// "failed", so that no ending leaves "running" behind a process that is gone. Held while any of
/// these files is written, so a kill and a run's own last write never interleave.
static UNDER_WAY: std::sync::Mutex<Vec<(PathBuf, serde_json::Value)>> =
    std::sync::Mutex::new(Vec::new());

fn under_way() -> std::sync::MutexGuard<'static, Vec<(PathBuf, serde_json::Value)>> {
    UNDER_WAY.lock().unwrap_or_else(|p| p.into_inner())
}

/// Write the "running" summary and note it as under way.
fn mark_running(path: &Path, summary: serde_json::Value) -> Result<()> {
    let mut runs = under_way();
    output::write_summary_json(path, &summary)?;
    runs.retain(|(p, _)| p != path);
    runs.push((path.to_path_buf(), summary));
    Ok(())
}

/// End a run's summary: `last` is given the "running" summary if the run is still noted as under
/// way (None once ended) and returns what to write, if anything.
fn end_summary(
    path: &Path,
    last: impl FnOnce(Option<serde_json::Value>) -> Option<serde_json::Value>,
) -> Result<()> {
    let mut runs = under_way();
    let running = runs
        .iter()
        .position(|(p, _)| p == path)
        .map(|k| runs.remove(k).1);
    match last(running) {
        Some(summary) => output::write_summary_json(path, &summary),
        None => Ok(()),
    }
}

/// A second stop signal: every run of this process still under way gets status "killed" in its
/// summary.json (a line on stderr, the last, where that cannot be written), then the process
/// exits with `code` at once, without finishing the step.
pub fn kill_now(code: i32) -> ! {
    let runs = under_way();
    for (path, running) in runs.iter() {
        let mut s = running.clone();
        s["status"] = "killed".into();
        s["killed"] =
            "a second stop signal ended the process at once, mid-step: no final outputs; \
             the last checkpoint (if any) continues the run with --restart"
                .into();
        if let Err(e) = output::write_summary_json(path, &s) {
            eprintln!(
                "error: killed; {} still says \"running\": {}",
                path.display(),
                crate::io::case::one_line(&e.to_string())
            );
        }
    }
    std::process::exit(code)
}

/// Run a validated case. Err is a one-line reason (the CLI prints it and exits non-zero).
pub fn run_case(case: &Case, opts: &RunOptions) -> Result<()> {
    // Before anything else: the folder is this run's alone until it ends (a second run into it
    // is refused, --force or not), and a refusal here has touched nothing.
    let _lock = output::lock_out_dir(&opts.out_dir, "run")?;
    let result = run_in_locked_folder(case, opts);
    let Err(e) = result else {
        return Ok(());
    };
    // Every ending is recorded: a run that stopped on an error after its summary said
    // "running" (a full disk, a failed write, a backend error) says "failed" with the reason;
    // where even that cannot be written, the error line (the last on stderr) says so.
    let path = opts.out_dir.join("summary.json");
    let reason = crate::io::case::one_line(&e.to_string());
    let written = end_summary(&path, |running| {
        running.map(|mut s| {
            s["status"] = "failed".into();
            s["failure"] = reason.clone().into();
            s
        })
    });
    match written {
        Ok(()) => Err(e),
        Err(w) => Err(Error::Output(format!(
            "{reason}; and {} still says \"running\": {}",
            path.display(),
            crate::io::case::one_line(&w.to_string())
        ))),
    }
}

/// [`run_case`] once its folder is locked.
fn run_in_locked_folder(case: &Case, opts: &RunOptions) -> Result<()> {
    // Memory before anything is allocated: the CPU backend holds the state on the host too.
    let memory = super::memory::MemoryEstimate::of(case);
    let (cpu, gpu) = (
        (memory.host_bytes_cpu, "with the CPU backend"),
        (
            memory.host_bytes_gpu,
            "with the GPU backend, the least either backend needs",
        ),
    );
    let (needed, how) = if opts.backend == BackendChoice::Cpu {
        cpu
    } else {
        gpu
    };
    memory.refuse_above_available(case, needed, how)?;
    let backend = create_backend(
        opts.backend,
        &Params::from_case(case, &case_grid(case)),
        opts.progress,
    )?;
    if opts.backend == BackendChoice::Auto && backend.name().starts_with("cpu") {
        memory.refuse_above_available(case, cpu.0, cpu.1)?;
    }
    let backend_name = backend.name();
    let resume = match &opts.restart {
        Some(path) => Some(load_checkpoint_for(path, case)?),
        None => None,
    };
    let out = opts.out_dir.clone();
    // A restart keeps its run's id (kept in the checkpoint); a new run gets one.
    let run_id = resume
        .as_ref()
        .and_then(|c| run_id_of(&c.header.case_toml))
        .unwrap_or_else(new_run_id);
    let probes: Vec<_> = case
        .probes
        .iter()
        .map(|p| (p.name.clone(), p.sampler()))
        .collect();
    let started = RunStart {
        out: &out,
        case,
        run_id: &run_id,
        backend: &backend_name,
        restarted_from: opts.restart.as_deref(),
        probes: &probes,
    };
    // A new run needs an empty folder or --force; nothing is touched until the case is known to
    // start (its first output: validated, seeded, started up), so a rerun refused at seeding
    // leaves the earlier run whole. A restart continues in its own folder at once.
    let mut files = match &resume {
        Some(c) => Some(started.resume(c.header.solver.time, c.header.run.record.probes.clone())?),
        None => {
            output::check_out_dir(&out, opts.force)?;
            None
        }
    };
    let vtk = output::VtkSettings {
        fields: case.output.vtk_fields,
        parcels: case.output.vtk_parcels,
        interval: case.output.vtk_interval,
        diameter: case.particles.diameter,
    };
    // A restart keeps the .pvd entries up to its checkpoint, like the probe rows.
    let mut vtk_series = match &resume {
        Some(c) => output::VtkSeries::resume(&out, vtk, &run_id, c.header.solver.time)?,
        None => output::VtkSeries::create(&out, vtk, &run_id)?,
    };
    let checkpointing = (case.output.checkpoint_interval > 0.0).then(|| Checkpointing {
        path: checkpoint_path(&out),
        interval: case.output.checkpoint_interval,
        run_id: run_id.clone(),
    });
    let g = case_grid(case);
    let emax = case.particles.packing_limit as f32;
    let mut last_good: Option<(Parcels, Fields, f64)> = None;
    let result = simulate_from(
        case,
        backend,
        opts.progress,
        resume,
        checkpointing.as_ref(),
        Some(opts.label.as_deref().unwrap_or("")),
        |k, row, parcels, fields| {
            if files.is_none() {
                files = Some(started.begin()?);
            }
            let (writer, probe_files) = files.as_mut().expect("opened above");
            writer.write_row(row)?;
            probe_files.append(&g, fields, row.time)?;
            vtk_series.write(k, row.time, &g, fields, parcels)?;
            if case.output.snapshots {
                let path = output::snapshot_png_path(&out, k);
                let png = crate::analysis::plot::field_map_png(
                    &path,
                    &crate::analysis::plot::FieldMap {
                        title: format!("t = {:.2} s", row.time),
                        nx: g.nx,
                        ny: g.ny,
                        dx: g.dx as f64,
                        dy: g.dy as f64,
                        values: &fields.solids_fraction,
                        vmin: 0.0,
                        vmax: if emax > 0.0 { emax as f64 } else { 1.0 },
                        colour_bar_label: "solids fraction".into(),
                    },
                )?;
                output::write_atomic(&path, &output::png_with_text(&png, RUN_ID_KEYWORD, &run_id))?;
            }
            if case.output.snapshot_csv {
                let path = output::snapshot_png_path(&out, k).with_extension("csv");
                output::write_cell_field_csv(
                    &path,
                    Some(&output::run_id_comment(&run_id)),
                    &g,
                    "solids_fraction",
                    &fields.solids_fraction,
                )?;
            }
            last_good = Some((parcels.clone(), fields.clone(), row.time));
            Ok(())
        },
    )?;
    let Some((_, probe_files)) = &files else {
        // Stopped (Ctrl-C) before the first output: nothing was written, the folder untouched.
        return Err(Error::Interrupted(
            "interrupted before the first output; nothing written".into(),
        ));
    };
    if let Some((_, f, _)) = &last_good {
        write_fields_vtk(&out.join("fields.vtk"), case, f, &run_id)?;
        if let (Some(averages), Some(window)) = (
            TimeAverages::from_sums(f, &result.statistics)
                .map(|a| a.with_bubble_cells(&result.bubble_cells, result.bubble_cell_samples)),
            result.statistics_window,
        ) {
            averages.write(&out.join("statistics"), &run_id, &g, emax, window)?;
            probe_files.write_profiles(&g, &averages)?;
        }
        if !result.bubbles.is_empty() {
            write_bubbles(&out.join("statistics"), &run_id, &result.bubbles)?;
        }
        if result.stress_budget.samples > 0 {
            result
                .stress_budget
                .write(&out.join("statistics"), &run_id)?;
        }
    }
    let mut summary = summary_json(case, &backend_name, &result);
    summary["run_id"] = run_id.clone().into();
    summary["restarted_from"] = opts
        .restart
        .as_ref()
        .map(|p| p.display().to_string())
        .into();
    end_summary(&out.join("summary.json"), |_| Some(summary))?;
    if opts.progress {
        eprintln!("backend: {backend_name}");
        eprintln!(
            "done: {} steps, {:.3} s simulated in {:.1} s wall, {:.3e} parcel-steps/s; outputs in {}",
            result.steps,
            result.simulated_time,
            result.wall_time,
            result.parcel_steps / result.wall_time.max(1e-9),
            out.display()
        );
    }
    // Said whether or not progress is shown: a finished run that overpacked is not a clean one.
    if let Some(line) = result.overpacking.line(case.particles.packing_limit) {
        eprintln!("warning: {line}");
    }
    // And one that left its physical bands (or was blown out as its inflow can) says so last.
    let bands = super::health::Bands::of(case, settle_time(case));
    for line in result.health.lines(&bands) {
        match &opts.label {
            Some(label) => eprintln!("warning: {label}: {line}"),
            None => eprintln!("warning: {line}"),
        }
    }
    if let Some(t) = result.interrupted {
        let how = match &checkpointing {
            Some(c) => format!(
                "checkpoint written to {}; continue with --restart {}",
                c.path.display(),
                c.path.display()
            ),
            None => "no checkpoint (output.checkpoint_interval = 0)".to_string(),
        };
        return Err(Error::Interrupted(format!(
            "interrupted at t = {t:.6} s; {how}"
        )));
    }
    match result.failure {
        // The run itself failed (diverged or stalled): not bad input, not the GPU, not a file.
        Some(f) => Err(Error::Input(format!(
            "{f}; last good state written to {}",
            out.display()
        ))),
        None => Ok(()),
    }
}

/// The final fields for ParaView; the title line names the run.
pub fn write_fields_vtk(path: &Path, case: &Case, f: &Fields, run_id: &str) -> Result<()> {
    let g = case_grid(case);
    output::write_vtk_cells_titled(
        path,
        &format!("fluidbed cell data, {RUN_ID_KEYWORD} {run_id}"),
        g.nx,
        g.ny,
        g.dx,
        g.dy,
        &[
            ("solids_fraction", &f.solids_fraction),
            ("pressure", &f.pressure),
            ("granular_temperature", &f.granular_temperature),
            ("isotropic_solid_stress", &f.isotropic_solid_stress),
            ("drag_coefficient", &f.drag_coefficient),
        ],
        &[("solids_velocity", &f.solids_velocity)],
    )
}
