//! The sweep's runs: each run's case, and what a finished run measured, read back from its
//! folder.

use super::*;

/// The baseline's cells across and up, and parcels, for a bed at `scale`.
pub(super) fn baseline_size(case: &Case, scale: f64) -> (f64, f64, f64) {
    (
        case.domain.nx as f64 * scale,
        case.domain.ny as f64 * scale,
        case.bed.parcels as f64 * scale * scale,
    )
}

/// Heights and times the errors are measured at, per bed.
pub(super) struct BedMeasures {
    /// Height of the lateral bubble-probability profile (m).
    pub(super) profile_height: f64,
    /// Times of the tracked bubble diameter (s), the jet bed only.
    pub(super) bubble_times: Vec<f64>,
    /// First statistics sample (s) and the interval (s).
    pub(super) statistics_start: f64,
    pub(super) statistics_interval: f64,
    pub(super) output_interval: f64,
}

pub(super) fn measures(bed: Bed, case: &Case, end: f64) -> BedMeasures {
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
pub(super) fn run_case_of(
    (cases, file): (&crate::io::case::CaseSet, &str),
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
    pub(super) fn of(case: &Case, status: String) -> RunFacts {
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
    pub(super) fn failed(case: &Case, why: &str) -> RunMeasurement {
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
pub(super) fn read_columns(path: &Path, names: &[&str]) -> Result<Vec<Vec<f64>>> {
    let t = crate::analysis::Table::read(path)?;
    names.iter().map(|n| t.column(n)).collect()
}

pub(super) fn measure(dir: &Path, case: &Case, start: f64, gpu: bool) -> Result<RunMeasurement> {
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
