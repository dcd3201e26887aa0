//! `fluidbed bench accuracy`: run time against error. Each bed is swept one setting at a time
//! around a baseline (the shipped case, scaled by `--scale`): grid, parcels per cell, time-step
//! control, CG tolerance, stress model, gas convection scheme and backend. Every run is compared
//! with a reference run of the same bed (finest grid, most parcels, smallest step, tightest
//! tolerances); a second reference with another seed gives the error floor, the statistical
//! noise below which a difference is not an error. Writes `accuracy.csv` (every run), one
//! `accuracy_<bed>.png` (wall time against error, the Pareto front marked), `accuracy.md` (the
//! recommendations for 10 % and 3 %) and `accuracy.json`, which `fluidbed check` reads
//! (`guide.rs`).

pub mod guide;
pub mod metrics;

use crate::case::{load_case, Case};
use crate::output::write_atomic;
use crate::plot::{line_plot, LinePlot, Series, SeriesStyle};
use crate::report::Bed;
use crate::run::batch::{run_batch_each, BatchRun};
use crate::run::BackendChoice;
use crate::{Error, Result};
use metrics::CellField;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What `fluidbed bench accuracy` is asked for.
#[derive(Clone, Debug)]
pub struct AccuracyOptions {
    /// Where accuracy.csv, .md, .json and the plots go.
    pub out_dir: PathBuf,
    /// Where the runs live (reused when a folder holds a finished run of the same case).
    pub runs_dir: PathBuf,
    /// Where the shipped cases come from (the binary's copies, or `--cases DIR`).
    pub cases: crate::case::CaseSet,
    pub beds: Vec<Bed>,
    /// Factor on the cases' nx and ny; parcels scale with its square, so the parcels per cell
    /// stay the case's.
    pub scale: f64,
    /// Simulated end time of the bubbling bed (s); it averages from a third of it.
    pub bubbling_end_time: f64,
    /// Simulated time of the jet bed after its jet opens (`gas.jet_start_time`, s).
    pub jet_end_time: f64,
    /// CPU runs at a time (each uses one thread); GPU runs go one at a time after them.
    pub jobs: usize,
    /// Include the GPU run of the baseline (the backend dimension).
    pub gpu: bool,
    pub force: bool,
    pub progress: bool,
}

/// The settings of one run, as factors on the bed's baseline where a factor is natural.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    /// Factor on the baseline's cells across and up.
    pub grid: f64,
    /// Factor on the baseline's parcels per cell.
    pub parcels_per_cell: f64,
    /// Factor on the case's `dt_max`.
    pub dt_max: f64,
    pub cfl_gas: f64,
    pub cfl_parcel: f64,
    /// Pressure CG tolerance.
    pub cg_tolerance: f64,
    /// Packing CG tolerance (implicit packing); `None`: the case's.
    pub packing_tolerance: Option<f64>,
    pub stress: String,
    pub convection: Option<String>,
    pub backend: String,
    pub seed: u64,
}

/// One run of a bed's sweep: which setting it varies ("baseline", "reference", ...).
#[derive(Clone, Debug)]
pub struct SweepRun {
    pub name: String,
    pub varied: &'static str,
    pub settings: Settings,
}

/// The gas convection schemes, lowest order first.
const SCHEMES: [crate::case::Convection; 2] = [
    crate::case::Convection::Upwind,
    crate::case::Convection::VanLeer,
];

fn scheme_name(c: crate::case::Convection) -> String {
    serde_json::to_value(c)
        .ok()
        .and_then(|v| v.as_str().map(str::to_string))
        .unwrap_or_default()
}

/// The sweep of one bed: one setting at a time around the baseline, and two references.
pub fn sweep(case: &Case, gpu: bool) -> Vec<SweepRun> {
    let base = Settings {
        grid: 1.0,
        parcels_per_cell: 1.0,
        dt_max: 1.0,
        cfl_gas: case.numerics.cfl_gas,
        cfl_parcel: case.numerics.cfl_parcel,
        cg_tolerance: case.numerics.cg_tolerance,
        packing_tolerance: None,
        stress: case.model.stress.as_str().to_string(),
        convection: None,
        backend: "cpu".into(),
        seed: case.bed.seed,
    };
    let reference = Settings {
        grid: 1.5,
        parcels_per_cell: 2.0,
        dt_max: 0.25,
        cg_tolerance: 1e-8,
        packing_tolerance: Some(1e-7),
        // The second-order scheme: the most accurate.
        convection: Some(scheme_name(SCHEMES[SCHEMES.len() - 1])),
        ..base.clone()
    };
    let mut runs: Vec<(String, &'static str, Settings)> = vec![
        ("reference".into(), "reference", reference.clone()),
        (
            "reference_seed2".into(),
            "reference",
            Settings {
                seed: base.seed + 1,
                ..reference
            },
        ),
        ("baseline".into(), "baseline", base.clone()),
    ];
    let with = |f: &dyn Fn(&mut Settings)| {
        let mut s = base.clone();
        f(&mut s);
        s
    };
    runs.push(("grid_0.67".into(), "grid", with(&|s| s.grid = 2.0 / 3.0)));
    runs.push(("grid_1.5".into(), "grid", with(&|s| s.grid = 1.5)));
    runs.push((
        "parcels_0.5".into(),
        "parcels per cell",
        with(&|s| s.parcels_per_cell = 0.5),
    ));
    runs.push((
        "parcels_2".into(),
        "parcels per cell",
        with(&|s| s.parcels_per_cell = 2.0),
    ));
    runs.push(("dt_0.25".into(), "time step", with(&|s| s.dt_max = 0.25)));
    runs.push(("dt_0.5".into(), "time step", with(&|s| s.dt_max = 0.5)));
    runs.push(("dt_2".into(), "time step", with(&|s| s.dt_max = 2.0)));
    runs.push((
        "dt_5_cfl".into(),
        "time step",
        with(&|s| {
            s.dt_max = 5.0;
            s.cfl_gas = 0.8;
            s.cfl_parcel = 0.5;
        }),
    ));
    runs.push((
        "cg_1e-4".into(),
        "cg tolerance",
        with(&|s| s.cg_tolerance = 1e-4),
    ));
    for model in crate::report::MODELS {
        if model.as_str() != base.stress {
            let m = model.as_str().to_string();
            runs.push((
                format!("stress_{m}"),
                "stress model",
                with(&|s| s.stress = m.clone()),
            ));
        }
    }
    let others = SCHEMES
        .iter()
        .filter(|&&c| c != case.numerics.convection)
        .map(|&c| scheme_name(c));
    for scheme in others {
        runs.push((
            format!("convection_{scheme}"),
            "convection",
            with(&|s| s.convection = Some(scheme.clone())),
        ));
    }
    if gpu {
        runs.push((
            "backend_gpu".into(),
            "backend",
            with(&|s| s.backend = "gpu".into()),
        ));
    }
    runs.into_iter()
        .map(|(name, varied, settings)| SweepRun {
            name,
            varied,
            settings,
        })
        .collect()
}

/// The baseline's cells across and up, and parcels, for a bed at `scale`.
fn baseline_size(case: &Case, scale: f64) -> (f64, f64, f64) {
    (
        case.domain.nx as f64 * scale,
        case.domain.ny as f64 * scale,
        case.bed.parcels as f64 * scale * scale,
    )
}

/// Heights and times the errors are measured at, per bed.
struct BedMeasures {
    /// Height of the lateral bubble-probability profile (m).
    profile_height: f64,
    /// Times of the tracked bubble diameter (s), the jet bed only.
    bubble_times: Vec<f64>,
    /// First statistics sample (s) and the interval (s).
    statistics_start: f64,
    statistics_interval: f64,
    output_interval: f64,
}

fn measures(bed: Bed, case: &Case, end: f64) -> BedMeasures {
    match bed {
        // The paper's Fig. 4 line; samples every 0.02 s over the last 10 s of a run of 20 s or
        // more, else from a third of it (the sweep's runs are a few seconds: docs/bench/accuracy.md).
        Bed::Bubbling => BedMeasures {
            profile_height: 0.25,
            bubble_times: vec![],
            statistics_start: if end >= 20.0 { end - 10.0 } else { end / 3.0 },
            statistics_interval: 0.02,
            output_interval: 0.02,
        },
        // The single bubble: its size every 0.1 s, the profile at half the bed height.
        Bed::Jet => BedMeasures {
            profile_height: 0.5 * case.bed.height,
            bubble_times: (1..)
                .map(|k| case.gas.jet_start_time + 0.1 * k as f64)
                .take_while(|&t| t <= end + 1e-9)
                .collect(),
            statistics_start: case.gas.jet_start_time,
            statistics_interval: case.statistics.interval,
            output_interval: 0.01,
        },
    }
}

/// The case of one run.
fn run_case_of(
    (cases, file): (&crate::case::CaseSet, &str),
    base: &Case,
    s: &Settings,
    scale: f64,
    m: &BedMeasures,
    end: f64,
) -> Result<Case> {
    let (nx, ny, parcels) = baseline_size(base, scale);
    let n = |x: f64| (x.round() as usize).max(2);
    let mut set = vec![
        format!("domain.nx={}", n(nx * s.grid)),
        format!("domain.ny={}", n(ny * s.grid)),
        format!(
            "bed.parcels={}",
            n(parcels * s.grid * s.grid * s.parcels_per_cell)
        ),
        format!("bed.seed={}", s.seed),
        format!("numerics.dt_max={}", base.numerics.dt_max * s.dt_max),
        format!("numerics.cfl_gas={}", s.cfl_gas),
        format!("numerics.cfl_parcel={}", s.cfl_parcel),
        format!("numerics.cg_tolerance={}", s.cg_tolerance),
        format!("model.stress={}", s.stress),
        format!("output.end_time={end}"),
        format!("output.interval={}", m.output_interval),
        "output.snapshots=false".into(),
        "output.vtk_fields=false".into(),
        "output.checkpoint_interval=0".into(),
        format!("statistics.start={}", m.statistics_start),
        format!("statistics.interval={}", m.statistics_interval),
    ];
    if let Some(t) = s.packing_tolerance {
        set.push(format!("numerics.packing_tolerance={t}"));
    }
    if let Some(c) = &s.convection {
        set.push(format!("numerics.convection={c}"));
    }
    Ok(cases.load(file, &set)?)
}

/// What a finished run measured, read back from its folder.
#[derive(Clone, Debug)]
pub struct RunMeasurement {
    pub solids_fraction: CellField,
    pub bubble_probability: CellField,
    pub pressure_drop_mean: f64,
    pub pressure_drop_std: f64,
    pub bed_height_mean: f64,
    /// (time, largest bubble's equivalent diameter in m) at each statistics sample.
    pub largest_bubble: Vec<(f64, f64)>,
    pub facts: RunFacts,
}

/// What a run was and how it went: its size, its status and its times.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunFacts {
    pub nx: usize,
    pub ny: usize,
    pub parcels: usize,
    pub parcels_per_bed_cell: f64,
    /// Cell width (m).
    pub cell_size: f64,
    pub dt_max: f64,
    /// The gas convection scheme the run used.
    pub convection: String,
    pub status: String,
    pub wall_time: f64,
    /// The run's thread CPU seconds (CPU backend; NaN when unknown or on the GPU).
    pub thread_cpu_time: f64,
    pub simulated_time: f64,
    pub steps: f64,
    pub parcel_steps_per_second: f64,
}

impl RunFacts {
    /// A run of `case` with `status`, its times unknown.
    fn of(case: &Case, status: String) -> RunFacts {
        let (nx, ny) = (case.domain.nx, case.domain.ny);
        let dy = case.domain.height / ny as f64;
        RunFacts {
            nx,
            ny,
            parcels: case.bed.parcels,
            parcels_per_bed_cell: case.bed.parcels as f64 / (nx as f64 * case.bed.height / dy),
            cell_size: case.domain.width / nx as f64,
            dt_max: case.numerics.dt_max,
            convection: scheme_name(case.numerics.convection),
            status,
            wall_time: f64::NAN,
            thread_cpu_time: f64::NAN,
            simulated_time: f64::NAN,
            steps: f64::NAN,
            parcel_steps_per_second: f64::NAN,
        }
    }
}

impl RunMeasurement {
    /// A run that was refused, failed or left no readable files: its status says why.
    fn failed(case: &Case, why: &str) -> RunMeasurement {
        // The status is one CSV cell: no commas, no line breaks.
        let why: String = why.replace([',', '\n'], ";");
        RunMeasurement {
            solids_fraction: CellField::new(0, 0, vec![]),
            bubble_probability: CellField::new(0, 0, vec![]),
            pressure_drop_mean: f64::NAN,
            pressure_drop_std: f64::NAN,
            bed_height_mean: f64::NAN,
            largest_bubble: vec![],
            facts: RunFacts::of(case, format!("failed: {why}")),
        }
    }
}

/// Columns of a CSV a run wrote, by header name (`#` lines are comments).
fn read_columns(path: &Path, names: &[&str]) -> Result<Vec<Vec<f64>>> {
    let t = crate::postprocess::Table::read(path)?;
    names.iter().map(|n| t.column(n)).collect()
}

fn measure(dir: &Path, case: &Case, start: f64, gpu: bool) -> Result<RunMeasurement> {
    let text = std::fs::read_to_string(dir.join("summary.json"))
        .map_err(|e| Error::Input(format!("{}: {e}", dir.display())))?;
    let s: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| Error::Input(format!("{}: {e}", dir.display())))?;
    let num = |v: &serde_json::Value| v.as_f64().unwrap_or(f64::NAN);
    let (nx, ny) = (case.domain.nx, case.domain.ny);
    let avg = read_columns(
        &dir.join("statistics/time_averages.csv"),
        &["solids_fraction", "bubble_probability"],
    )?;
    let field = |v: &Vec<f64>| -> Result<CellField> {
        if v.len() != nx * ny {
            return Err(Error::Input(format!(
                "{}: time averages of {} cells, expected {}",
                dir.display(),
                v.len(),
                nx * ny
            )));
        }
        Ok(CellField::new(nx, ny, v.clone()))
    };
    let probes = read_columns(&dir.join("probes.csv"), &["time", "bed_height"])?;
    let heights: Vec<f64> = probes[0]
        .iter()
        .zip(&probes[1])
        .filter(|(t, _)| **t >= start - 1e-9)
        .map(|(_, h)| *h)
        .collect();
    let bubbles = read_columns(
        &dir.join("statistics/bubble_counts.csv"),
        &["time", "largest_diameter"],
    )?;
    let thread_cpu_time = match std::fs::read_to_string(crate::run::batch::timing_path(dir)) {
        Ok(t) if !gpu => serde_json::from_str::<serde_json::Value>(&t)
            .map(|v| num(&v["thread_cpu_seconds"]))
            .unwrap_or(f64::NAN),
        _ => f64::NAN,
    };
    let facts = RunFacts {
        wall_time: num(&s["wall_time"]),
        thread_cpu_time,
        simulated_time: num(&s["simulated_time"]),
        steps: num(&s["steps"]),
        parcel_steps_per_second: num(&s["parcel_steps_per_second"]),
        ..RunFacts::of(case, s["status"].as_str().unwrap_or("?").to_string())
    };
    Ok(RunMeasurement {
        solids_fraction: field(&avg[0])?,
        bubble_probability: field(&avg[1])?,
        pressure_drop_mean: num(&s["statistics"]["pressure_drop_mean"]),
        pressure_drop_std: num(&s["statistics"]["pressure_drop_std"]),
        bed_height_mean: heights.iter().sum::<f64>() / heights.len().max(1) as f64,
        largest_bubble: bubbles[0]
            .iter()
            .copied()
            .zip(bubbles[1].iter().copied())
            .collect(),
        facts,
    })
}

/// The errors of a run against the reference (fractions, not %).
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Errors {
    /// RMSD of the time-averaged εp field on the coarser grid, over the reference bed's mean εp.
    pub solids_fraction: f64,
    /// RMSD of the lateral bubble-probability profile (probability itself, 0–1: a fraction of
    /// the time, not relative to the profile, whose mean is near zero where bubbles are rare).
    pub bubble_profile: f64,
    pub pressure_drop: f64,
    pub pressure_drop_std: f64,
    /// Relative error of the time-averaged bed height (the bed expansion).
    pub bed_height: f64,
    /// Mean relative error of the largest bubble's diameter at fixed times (jet bed; NaN else).
    pub bubble_diameter: f64,
    /// The largest of the above, the standard deviation left out (its own sampling error over
    /// the window is the floor's size; it is reported, not ranked on).
    pub combined: f64,
}

fn errors(
    run: &RunMeasurement,
    reference: &RunMeasurement,
    m: &BedMeasures,
    height: f64,
) -> Errors {
    if run.solids_fraction.values.is_empty() {
        let nan = f64::NAN;
        return Errors {
            solids_fraction: nan,
            bubble_profile: nan,
            pressure_drop: nan,
            pressure_drop_std: nan,
            bed_height: nan,
            bubble_diameter: nan,
            combined: nan,
        };
    }
    let y = m.profile_height / height;
    let bubble_diameter = if m.bubble_times.is_empty() {
        f64::NAN
    } else {
        let at = |series: &[(f64, f64)]| -> Vec<(f64, f64)> {
            m.bubble_times
                .iter()
                .filter_map(|&t| series.iter().find(|(s, _)| (s - t).abs() < 1e-3).copied())
                .collect()
        };
        metrics::series_relative_error(
            &at(&run.largest_bubble),
            &at(&reference.largest_bubble),
            1e-3,
        )
        .unwrap_or(f64::NAN)
    };
    let mut e = Errors {
        solids_fraction: metrics::field_rmsd(&run.solids_fraction, &reference.solids_fraction)
            / metrics::mean_where_above(&reference.solids_fraction, 0.1),
        bubble_profile: metrics::profile_rmsd(
            &run.bubble_probability,
            &reference.bubble_probability,
            y,
        ),
        pressure_drop: metrics::relative_error(
            run.pressure_drop_mean,
            reference.pressure_drop_mean,
        ),
        pressure_drop_std: metrics::relative_error(
            run.pressure_drop_std,
            reference.pressure_drop_std,
        ),
        bed_height: metrics::relative_error(run.bed_height_mean, reference.bed_height_mean),
        bubble_diameter,
        combined: 0.0,
    };
    e.combined = [
        e.solids_fraction,
        e.bubble_profile,
        e.pressure_drop,
        e.bed_height,
        e.bubble_diameter,
    ]
    .into_iter()
    .filter(|v| !v.is_nan())
    .fold(0.0, f64::max);
    if run.facts.status != "ok" && run.facts.status != "overpacked" {
        e.combined = f64::NAN;
    }
    e
}

/// The sweep's errors of one finished run against another (`fluidbed bench accuracy --compare
/// RUN --against REFERENCE`): each folder's `case.toml`, `summary.json`, `probes.csv` and
/// `statistics/`; both runs need the same statistics window for the numbers to mean anything.
pub fn compare_runs(run: &Path, reference: &Path, bed: Bed) -> Result<Errors> {
    let case_of = |dir: &Path| load_case(&dir.join("case.toml"), &[]);
    let (run_case, reference_case) = (case_of(run)?, case_of(reference)?);
    let start = reference_case.statistics.start;
    let mut m = measures(bed, &reference_case, reference_case.output.end_time);
    m.statistics_start = start;
    let run_m = measure(run, &run_case, start, false)?;
    let reference_m = measure(reference, &reference_case, start, false)?;
    Ok(errors(
        &run_m,
        &reference_m,
        &m,
        reference_case.domain.height,
    ))
}

/// One row of accuracy.csv.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Row {
    pub bed: String,
    pub run: String,
    pub varied: String,
    pub settings: Settings,
    #[serde(flatten)]
    pub facts: RunFacts,
    pub wall_per_simulated_second: f64,
    /// What the sweep ranks on: thread CPU seconds per simulated second for CPU runs (their
    /// compute, unmoved by other load), wall seconds for GPU runs (which run alone).
    pub cost_per_simulated_second: f64,
    pub errors: Errors,
}

/// A bed's result: its rows, the floor (the second reference against the first) and the
/// recommendations.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BedResult {
    pub bed: String,
    pub case: String,
    pub scale: f64,
    pub end_time: f64,
    pub averaging: String,
    pub rows: Vec<Row>,
    pub floor: Errors,
    /// The baseline against the run at a quarter of its `dt_max` (issue 12: the larger step
    /// costs no accuracy), with the floor to read it against.
    pub quarter_step: Option<Errors>,
    /// Names of the runs on the Pareto front of (cost per simulated second, combined error).
    pub pareto: Vec<String>,
    /// The cheapest run within 10 % and within 3 % (None: no run is).
    pub within_10: Option<String>,
    pub within_3: Option<String>,
}

fn backend_of(s: &Settings) -> BackendChoice {
    if s.backend == "gpu" {
        BackendChoice::Gpu
    } else {
        BackendChoice::Cpu
    }
}

/// Run (or reuse) one bed's sweep and measure it.
fn bed_result(o: &AccuracyOptions, bed: Bed) -> Result<BedResult> {
    let base = o.cases.load(crate::report::case_file(bed), &[])?;
    // The jet bed's time counts from its jet's opening, as the report's.
    let end = match bed {
        Bed::Jet => base.gas.jet_start_time + o.jet_end_time,
        Bed::Bubbling => o.bubbling_end_time,
    };
    let m = measures(bed, &base, end);
    let plan = sweep(&base, o.gpu);
    let mut batch = Vec::new();
    for r in &plan {
        batch.push(BatchRun {
            name: format!("{}_{}", bed.name(), r.name),
            dir: o.runs_dir.join(format!("{}_{}", bed.name(), r.name)),
            case: run_case_of(
                (&o.cases, crate::report::case_file(bed)),
                &base,
                &r.settings,
                o.scale,
                &m,
                end,
            )?,
            backend: backend_of(&r.settings),
        });
    }
    let (gpu, cpu): (Vec<BatchRun>, Vec<BatchRun>) = batch
        .iter()
        .cloned()
        .partition(|b| b.backend == BackendChoice::Gpu);
    let mut failed: Vec<(String, Error)> = Vec::new();
    for (runs, jobs) in [(&cpu, o.jobs), (&gpu, 1)] {
        // The GPU backend uses every core (lavapipe) or the device: alone, so its time is
        // its own. A refused or failed run is a row of the table, not the end of the sweep.
        for (b, e) in runs
            .iter()
            .zip(run_batch_each(runs, jobs, o.progress, "accuracy", false))
        {
            if let Some(e) = e {
                failed.push((b.name.clone(), e));
            }
        }
    }
    let measured: Vec<RunMeasurement> = batch
        .iter()
        .map(|b| match failed.iter().find(|(n, _)| n == &b.name) {
            Some((_, e)) => Ok(RunMeasurement::failed(&b.case, &format!("{e}"))),
            None => measure(
                &b.dir,
                &b.case,
                m.statistics_start,
                b.backend == BackendChoice::Gpu,
            )
            .or_else(|e| Ok(RunMeasurement::failed(&b.case, &format!("{e}")))),
        })
        .collect::<Result<_>>()?;
    let reference = &measured[0];
    if reference.solids_fraction.values.is_empty() {
        return Err(Error::Input(format!(
            "accuracy: the {} bed's reference run gave no result ({})",
            bed.name(),
            reference.facts.status
        )));
    }
    let height = base.domain.height;
    let floor = errors(&measured[1], reference, &m, height);
    let find = |name: &str| plan.iter().position(|r| r.name == name);
    let quarter_step = match (find("baseline"), find("dt_0.25")) {
        (Some(b), Some(q)) if !measured[q].solids_fraction.values.is_empty() => {
            Some(errors(&measured[b], &measured[q], &m, height))
        }
        _ => None,
    };
    let rows: Vec<Row> = plan
        .iter()
        .zip(&measured)
        .map(|(r, me)| Row {
            bed: bed.name().into(),
            run: r.name.clone(),
            varied: r.varied.into(),
            settings: r.settings.clone(),
            facts: me.facts.clone(),
            wall_per_simulated_second: me.facts.wall_time / me.facts.simulated_time,
            cost_per_simulated_second: if me.facts.thread_cpu_time.is_finite() {
                me.facts.thread_cpu_time / me.facts.simulated_time
            } else {
                me.facts.wall_time / me.facts.simulated_time
            },
            errors: errors(me, reference, &m, height),
        })
        .collect();
    // Ranked: every run but the references and the other stress models (another model is
    // another physics, its difference from the reference is no numerical error).
    let ranked: Vec<usize> = (0..rows.len())
        .filter(|&k| rows[k].varied != "reference" && rows[k].varied != "stress model")
        .collect();
    let points: Vec<(f64, f64)> = ranked
        .iter()
        .map(|&k| (rows[k].cost_per_simulated_second, rows[k].errors.combined))
        .collect();
    let name = |k: usize| rows[ranked[k]].run.clone();
    Ok(BedResult {
        bed: bed.name().into(),
        case: base.name.clone(),
        scale: o.scale,
        end_time: end,
        averaging: format!(
            "samples every {} s from {:.3} s to {} s",
            m.statistics_interval, m.statistics_start, end
        ),
        pareto: metrics::pareto_front(&points)
            .into_iter()
            .map(name)
            .collect(),
        within_10: metrics::cheapest_within(&points, 0.10).map(name),
        within_3: metrics::cheapest_within(&points, 0.03).map(name),
        rows,
        floor,
        quarter_step,
    })
}

fn pct(v: f64) -> String {
    if v.is_nan() {
        "–".into()
    } else {
        format!("{:.1}", 100.0 * v)
    }
}

/// A status short enough for a table cell (the CSV has it whole).
fn short_status(status: &str) -> String {
    let s: String = status.chars().take(90).collect();
    let s = s.replace('|', "/");
    if status.chars().count() > 90 {
        format!("{s}…")
    } else {
        s
    }
}

fn csv(results: &[BedResult]) -> String {
    let mut s = String::from(
        "bed,run,varied,nx,ny,parcels,parcels_per_bed_cell,cell_size_m,dt_max_s,cfl_gas,cfl_parcel,cg_tolerance,stress,convection,backend,seed,status,wall_s,thread_cpu_s,simulated_s,wall_per_simulated_s,cost_per_simulated_s,steps,parcel_steps_per_s,err_solids_fraction,err_bubble_profile,err_pressure_drop,err_pressure_drop_std,err_bed_height,err_bubble_diameter,err_combined\n",
    );
    for b in results {
        for r in &b.rows {
            let st = &r.settings;
            let e = &r.errors;
            let _ = writeln!(
                s,
                "{},{},{},{},{},{},{:.2},{:.5},{:e},{},{},{:e},{},{},{},{},{},{:.2},{:.2},{:.4},{:.2},{:.2},{},{:.0},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5}",
                r.bed,
                r.run,
                r.varied,
                r.facts.nx,
                r.facts.ny,
                r.facts.parcels,
                r.facts.parcels_per_bed_cell,
                r.facts.cell_size,
                r.facts.dt_max,
                st.cfl_gas,
                st.cfl_parcel,
                st.cg_tolerance,
                st.stress,
                r.facts.convection,
                st.backend,
                st.seed,
                r.facts.status,
                r.facts.wall_time,
                r.facts.thread_cpu_time,
                r.facts.simulated_time,
                r.wall_per_simulated_second,
                r.cost_per_simulated_second,
                r.facts.steps,
                r.facts.parcel_steps_per_second,
                e.solids_fraction,
                e.bubble_profile,
                e.pressure_drop,
                e.pressure_drop_std,
                e.bed_height,
                e.bubble_diameter,
                e.combined
            );
        }
    }
    s
}

fn plot(o: &AccuracyOptions, b: &BedResult) -> Result<PathBuf> {
    let file = o.out_dir.join(format!("accuracy_{}.png", b.bed));
    let mut series: Vec<Series> = Vec::new();
    let mut dims: Vec<&str> = Vec::new();
    for r in &b.rows {
        if r.varied != "reference" && !dims.contains(&r.varied.as_str()) {
            dims.push(&r.varied);
        }
    }
    for d in dims {
        series.push(Series {
            name: d.to_string(),
            points: b
                .rows
                .iter()
                .filter(|r| r.varied == d)
                .map(|r| (r.cost_per_simulated_second, 100.0 * r.errors.combined))
                .collect(),
            style: SeriesStyle::Points,
        });
    }
    series.push(Series {
        name: "Pareto front".into(),
        points: b
            .pareto
            .iter()
            .filter_map(|n| b.rows.iter().find(|r| &r.run == n))
            .map(|r| (r.cost_per_simulated_second, 100.0 * r.errors.combined))
            .collect(),
        style: SeriesStyle::Line,
    });
    // The references cost tens of times the rest: named in the title, not drawn, so the
    // settings users choose between are not squeezed against the axis.
    let xs: Vec<f64> = b
        .rows
        .iter()
        .filter(|r| r.varied != "reference")
        .map(|r| r.cost_per_simulated_second)
        .filter(|v| v.is_finite())
        .collect();
    let (lo, hi) = xs
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(l, h), &v| (l.min(v), h.max(v)));
    series.push(Series {
        name: format!("noise floor (seed 2 vs 1): {} %", pct(b.floor.combined)),
        points: vec![
            (lo, 100.0 * b.floor.combined),
            (hi, 100.0 * b.floor.combined),
        ],
        style: SeriesStyle::Line,
    });
    let reference = &b.rows[0];
    line_plot(
        &file,
        &LinePlot {
            title: format!(
                "{} bed: run time against error (reference: {:.0} s per s, error 0)",
                b.bed, reference.cost_per_simulated_second
            ),
            x_label: "compute s per simulated s (CPU runs: thread CPU time; GPU: wall)".into(),
            y_label: "combined error against the reference (%)".into(),
            series,
            x_range: None,
            y_range: None,
        },
    )?;
    Ok(file)
}

fn markdown(o: &AccuracyOptions, results: &[BedResult], wall: f64) -> String {
    let mut md = String::from("# fluidbed bench accuracy: run time against error\n\n");
    // A time summed over every run that has it (a failed run has none).
    let total = |time: &dyn Fn(&RunFacts) -> f64| -> f64 {
        results
            .iter()
            .flat_map(|b| &b.rows)
            .map(|r| time(&r.facts))
            .filter(|v| v.is_finite())
            .sum()
    };
    let _ = writeln!(
        md,
        "Made by `{}` ({} runs; their own wall times add up to {:.0} s, their CPU-backend \
         thread CPU times to {:.0} s; this command took {:.0} s, finished runs reused). Every setting is varied alone around the \
         baseline (the shipped case with nx, ny × {} and the parcels × {:.4}, so the parcels per \
         cell are the case's); each run is compared with the bed's reference (grid × 1.5, parcels \
         per cell × 2, dt_max × 0.25, CG tolerance 1e-8, packing CG 1e-7, the second-order convection); a second reference with another seed gives the noise floor.\n",
        std::env::args()
            .enumerate()
            .map(|(k, a)| if k == 0 { "fluidbed".to_string() } else { a })
            .collect::<Vec<_>>()
            .join(" "),
        results.iter().map(|b| b.rows.len()).sum::<usize>(),
        total(&|f| f.wall_time),
        total(&|f| f.thread_cpu_time),
        wall,
        o.scale,
        o.scale * o.scale
    );
    md.push_str(
        "Errors (%): εp = RMSD of the time-averaged solids fraction after restriction to the \
         coarser grid, over the reference bed's mean εp; bubbles = RMSD of the lateral bubble-\
         probability profile at its height, in probability (0.05 = 5 % of the time; relative \
         to the profile's mean it would be ~100 % where bubbles are rare); Δp and σ(Δp) = the pressure drop's time mean and \
         standard deviation; H = the time-averaged bed height; d_b = the largest bubble's \
         diameter every 0.1 s (jet bed). Combined = the largest of εp, bubbles, Δp, H and d_b \
         (σ(Δp) is shown but not ranked: over the window its own sampling error is of the \
         floor's size). Other stress models are another physics: shown, not ranked. The cost \
         ranked on is compute seconds per simulated second: a CPU run's thread CPU time (its \
         one thread's compute, unmoved by other load on the machine; on an idle core it is \
         the wall time) and a GPU run's wall time (run alone, after the CPU runs); the wall \
         times are in the table and the CSV too.\n\n",
    );
    for b in results {
        let _ = writeln!(
            md,
            "## {} bed (`{}`, {} s simulated, {})\n",
            b.bed, b.case, b.end_time, b.averaging
        );
        let _ = writeln!(md, "![wall time against error](accuracy_{}.png)\n", b.bed);
        md.push_str("| run | varied | grid | parcels (per bed cell) | dt_max (s) | cost s / sim s | wall s / sim s | εp | bubbles | Δp | σ(Δp) | H | d_b | combined | status |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
        for r in &b.rows {
            let e = &r.errors;
            let front = if b.pareto.contains(&r.run) {
                " ★"
            } else {
                ""
            };
            let _ = writeln!(
                md,
                "| {}{front} | {} | {} × {} | {} ({:.0}) | {:.1e} | {:.1} | {:.1} | {} | {} | {} | {} | {} | {} | {} | {} |",
                r.run,
                r.varied,
                r.facts.nx,
                r.facts.ny,
                r.facts.parcels,
                r.facts.parcels_per_bed_cell,
                r.facts.dt_max,
                r.cost_per_simulated_second,
                r.wall_per_simulated_second,
                pct(e.solids_fraction),
                pct(e.bubble_profile),
                pct(e.pressure_drop),
                pct(e.pressure_drop_std),
                pct(e.bed_height),
                pct(e.bubble_diameter),
                pct(e.combined),
                short_status(&r.facts.status)
            );
        }
        let f = &b.floor;
        let _ = writeln!(
            md,
            "\nNoise floor (reference_seed2 against reference): εp {} %, bubbles {} %, Δp {} %, \
             σ(Δp) {} %, H {} %, d_b {} %, combined {} %. ★ marks the Pareto front.\n",
            pct(f.solids_fraction),
            pct(f.bubble_profile),
            pct(f.pressure_drop),
            pct(f.pressure_drop_std),
            pct(f.bed_height),
            pct(f.bubble_diameter),
            pct(f.combined)
        );
        if let Some(q) = &b.quarter_step {
            let _ = writeln!(
                md,
                "The baseline against `dt_0.25` (a quarter of its dt_max, as the reference): εp {} %, \
                 bubbles {} %, Δp {} %, σ(Δp) {} %, H {} %, d_b {} %, combined {} % (floor {} %).\n",
                pct(q.solids_fraction),
                pct(q.bubble_profile),
                pct(q.pressure_drop),
                pct(q.pressure_drop_std),
                pct(q.bed_height),
                pct(q.bubble_diameter),
                pct(q.combined),
                pct(b.floor.combined)
            );
        }
        let reference = &b.rows[0];
        for (target, pick) in [(10.0, &b.within_10), (3.0, &b.within_3)] {
            let floor_note = if 100.0 * b.floor.combined > target {
                format!(
                    " (below the noise floor of {} %: the sweep cannot tell errors this small; \
                     average longer)",
                    pct(b.floor.combined)
                )
            } else {
                String::new()
            };
            match pick
                .as_ref()
                .and_then(|n| b.rows.iter().find(|r| &r.run == n))
            {
                Some(r) => {
                    let _ = writeln!(
                        md,
                        "- **{target:.0} % target:** `{}` ({} varied; {} × {} cells, {} parcels, \
                         dt_max {:.1e} s, CG {:.0e}, {}, {}): {:.1} compute s per simulated s, \
                         combined error {} %; the reference takes {:.1} ({:.1}× as long){floor_note}.",
                        r.run,
                        r.varied,
                        r.facts.nx,
                        r.facts.ny,
                        r.facts.parcels,
                        r.facts.dt_max,
                        r.settings.cg_tolerance,
                        r.settings.stress,
                        r.settings.backend,
                        r.cost_per_simulated_second,
                        pct(r.errors.combined),
                        reference.cost_per_simulated_second,
                        reference.cost_per_simulated_second / r.cost_per_simulated_second
                    );
                }
                None => {
                    let _ = writeln!(
                        md,
                        "- **{target:.0} % target:** no run of the sweep is within it{floor_note}."
                    );
                }
            }
        }
        md.push('\n');
    }
    md
}

/// Run the sweep and write its files. Returns the path of accuracy.md.
pub fn bench_accuracy(o: &AccuracyOptions) -> Result<PathBuf> {
    let _lock = crate::output::lock_out_dir(&o.out_dir, "bench accuracy")?;
    let md_path = o.out_dir.join("accuracy.md");
    if md_path.exists() && !o.force {
        return Err(Error::Output(format!(
            "{} exists; pass --force to replace it",
            md_path.display()
        )));
    }
    std::fs::create_dir_all(&o.out_dir)
        .map_err(|e| Error::Output(format!("cannot create '{}': {e}", o.out_dir.display())))?;
    let start = std::time::Instant::now();
    let results: Vec<BedResult> = o
        .beds
        .iter()
        .map(|&bed| bed_result(o, bed))
        .collect::<Result<_>>()?;
    for b in &results {
        plot(o, b)?;
    }
    write_atomic(&o.out_dir.join("accuracy.csv"), csv(&results).as_bytes())?;
    let json = serde_json::to_string_pretty(&results)
        .map_err(|e| Error::Output(format!("accuracy.json: {e}")))?;
    write_atomic(&o.out_dir.join("accuracy.json"), json.as_bytes())?;
    write_atomic(
        &md_path,
        markdown(o, &results, start.elapsed().as_secs_f64()).as_bytes(),
    )?;
    Ok(md_path)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bubbling() -> (PathBuf, Case) {
        let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("cases/hernandez_bubbling.toml");
        let case = load_case(&path, &[]).unwrap();
        (path, case)
    }

    #[test]
    fn the_sweep_varies_one_setting_at_a_time() {
        let (_, case) = bubbling();
        let plan = sweep(&case, true);
        let base = &plan.iter().find(|r| r.name == "baseline").unwrap().settings;
        let fields = |s: &Settings| {
            [
                (s.grid != base.grid) as usize,
                (s.parcels_per_cell != base.parcels_per_cell) as usize,
                (s.dt_max != base.dt_max || s.cfl_gas != base.cfl_gas) as usize,
                (s.cg_tolerance != base.cg_tolerance) as usize,
                (s.stress != base.stress) as usize,
                (s.convection != base.convection) as usize,
                (s.backend != base.backend) as usize,
            ]
            .iter()
            .sum::<usize>()
        };
        for r in plan
            .iter()
            .filter(|r| r.varied != "reference" && r.varied != "baseline")
        {
            assert_eq!(
                fields(&r.settings),
                1,
                "{} changes more than one setting",
                r.name
            );
        }
        // At least the levels: 3 grids, 3 parcel counts, 3 time-step controls, 2 CG
        // tolerances, 3 models, 2 backends (the baseline counted in each).
        let count = |d: &str| plan.iter().filter(|r| r.varied == d).count() + 1;
        assert!(count("grid") >= 3 && count("parcels per cell") >= 3 && count("time step") >= 3);
        assert!(count("cg tolerance") >= 2 && count("stress model") >= 3 && count("backend") >= 2);
        // The reference is the finest in every setting the sweep varies.
        let r = &plan[0].settings;
        for s in plan.iter().map(|r| &r.settings) {
            assert!(r.grid >= s.grid && r.parcels_per_cell >= s.parcels_per_cell);
            assert!(r.dt_max <= s.dt_max && r.cg_tolerance <= s.cg_tolerance);
        }
    }

    #[test]
    fn a_run_case_scales_grid_and_parcels() {
        let (_, case) = bubbling();
        let plan = sweep(&case, false);
        let m = measures(Bed::Bubbling, &case, 1.5);
        let r = plan.iter().find(|r| r.name == "grid_1.5").unwrap();
        let shipped = (&crate::case::CaseSet::Shipped, "hernandez_bubbling.toml");
        let c = run_case_of(shipped, &case, &r.settings, 0.25, &m, 1.5).unwrap();
        // 90 × 140 × 0.25 × 1.5 and 250 000 × 0.25² × 1.5² parcels.
        assert_eq!((c.domain.nx, c.domain.ny), (34, 53));
        assert_eq!(c.bed.parcels, 35156);
        assert_eq!(c.statistics.start, 0.5);
        assert!(!c.output.snapshots && c.output.checkpoint_interval == 0.0);
    }

    #[test]
    fn errors_of_a_run_against_itself_are_zero_and_an_offset_is_seen() {
        let f = CellField::new(2, 2, vec![0.5, 0.5, 0.0, 0.0]);
        let bp = CellField::new(2, 2, vec![0.2, 0.4, 0.0, 0.0]);
        let me = RunMeasurement {
            solids_fraction: f.clone(),
            bubble_probability: bp,
            pressure_drop_mean: 4000.0,
            pressure_drop_std: 400.0,
            bed_height_mean: 0.3,
            largest_bubble: vec![(0.1, 0.05), (0.2, 0.08)],
            facts: RunFacts::of(
                &load_case(
                    &PathBuf::from(env!("CARGO_MANIFEST_DIR"))
                        .join("cases/hernandez_bubbling.toml"),
                    &[],
                )
                .unwrap(),
                "ok".into(),
            ),
        };
        let m = BedMeasures {
            profile_height: 0.25,
            bubble_times: vec![0.1, 0.2],
            statistics_start: 0.0,
            statistics_interval: 0.1,
            output_interval: 0.1,
        };
        let e = errors(&me, &me, &m, 1.0);
        assert_eq!(e.combined, 0.0);
        let mut other = me.clone();
        other.pressure_drop_mean = 4400.0;
        other.largest_bubble = vec![(0.1, 0.06), (0.2, 0.08)];
        let e = errors(&other, &me, &m, 1.0);
        assert!((e.pressure_drop - 0.1).abs() < 1e-12);
        // (0.2 + 0) / 2 at the two times.
        assert!((e.bubble_diameter - 0.1).abs() < 1e-12);
        assert!((e.combined - 0.1).abs() < 1e-12);
        other.facts.status = "diverged".into();
        assert!(errors(&other, &me, &m, 1.0).combined.is_nan());
    }
}
