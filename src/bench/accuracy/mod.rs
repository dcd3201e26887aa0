//! `fluidbed bench accuracy`: run time against error. Each bed is swept one setting at a time
//! around a baseline (the shipped case, scaled by `--scale`): grid, parcels per cell, time-step
//! control, CG tolerance, stress model, gas convection scheme and backend. Every run is compared
//! with a reference run of the same bed (finest grid, most parcels, smallest step, tightest
//! tolerances); a second reference with another seed gives the error floor, the statistical
//! noise below which a difference is not an error. Writes `accuracy.csv` (every run), one
//! `accuracy_<bed>.png` (wall time against error, the Pareto front marked), `accuracy.md` (the
//! recommendations for 10 % and 3 %) and `accuracy.json`, which `fluidbed check` reads
//! (`guide.rs`).

mod errors;
pub mod guide;
pub mod metrics;
mod results;
mod runs;
mod writers;

use errors::*;
pub use errors::{compare_runs, Errors};
use results::*;
pub use results::{BedResult, Row};
use runs::*;
pub use runs::{RunFacts, RunMeasurement};
use writers::*;

use crate::analysis::plot::{line_plot, LinePlot, Series, SeriesStyle};
use crate::analysis::report::Bed;
use crate::io::case::{load_case, Case};
use crate::io::output::write_atomic;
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
    pub cases: crate::io::case::CaseSet,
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
const SCHEMES: [crate::io::case::Convection; 2] = [
    crate::io::case::Convection::Upwind,
    crate::io::case::Convection::VanLeer,
];

fn scheme_name(c: crate::io::case::Convection) -> String {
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
    for model in crate::analysis::report::MODELS {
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

/// Run the sweep and write its files. Returns the path of accuracy.md.
pub fn bench_accuracy(o: &AccuracyOptions) -> Result<PathBuf> {
    let _lock = crate::io::output::lock_out_dir(&o.out_dir, "bench accuracy")?;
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
        let shipped = (
            &crate::io::case::CaseSet::Shipped,
            "hernandez_bubbling.toml",
        );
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
