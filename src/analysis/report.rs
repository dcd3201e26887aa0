//! `fluidbed report`: the paper's comparison from one command. It runs (or reuses finished runs
//! of) the matrix of the three stress models × two restitution coefficients on both beds, reads
//! what each run wrote (time averages, bubble counts, probe profiles, snapshot fields, summary)
//! and writes a folder with `report.md` and its figures: the equivalents of the paper's Fig. 1–6
//! and Table 2.
//!
//! A run is reused when its folder holds a `case.toml` equal to the case the report would run
//! and a `summary.json` whose status is "ok"; otherwise it is run again. Options shorten the
//! matrix (end times, a resolution and a parcel factor) so a reduced report fits a laptop.

use crate::analysis::plot::{field_maps, line_plot, FieldMap, LinePlot, Series, SeriesStyle};
use crate::analysis::{compare_profiles, Profile, Table, ValueColumn};
use crate::grid::Grid;
use crate::io::case::{Case, StressModel};
use crate::io::output::write_atomic;
use crate::run::batch::{run_batch, BatchRun};
use crate::run::BackendChoice;
use crate::{Error, Result};
use std::path::PathBuf;
use std::time::Instant;

/// The "Which stress carries the solids" section (issue 27).
mod budget;
/// The equivalents of the paper's Fig. 1–6 and Table 2.
mod figures;
/// The "The paper's four findings" section (issue 27).
mod findings;
use figures::*;

/// The two beds of the paper.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Bed {
    /// Kuipers' single-bubble jet bed (`cases/kuipers_single_bubble.toml`).
    Jet,
    /// Hernández-Jiménez's freely bubbling bed (`cases/hernandez_bubbling.toml`).
    Bubbling,
}

/// The shipped case file of a bed.
pub fn case_file(bed: Bed) -> &'static str {
    bed.case_file()
}

impl Bed {
    /// The bed's name on the command line (`bench accuracy --bed`) and in the accuracy sweep's
    /// run names and files.
    pub fn name(self) -> &'static str {
        match self {
            Bed::Jet => "jet",
            Bed::Bubbling => "bubbling",
        }
    }
    fn case_file(self) -> &'static str {
        match self {
            Bed::Jet => "kuipers_single_bubble.toml",
            Bed::Bubbling => "hernandez_bubbling.toml",
        }
    }
    fn label(self) -> &'static str {
        match self {
            Bed::Jet => "single-bubble jet bed",
            Bed::Bubbling => "freely bubbling bed",
        }
    }
}

pub const MODELS: [StressModel; 3] = [
    StressModel::Mppic,
    StressModel::KtgfPressure,
    StressModel::KtgfStress,
];
pub const RESTITUTIONS: [f64; 2] = [0.90, 0.99];

/// One run of the matrix.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Combo {
    pub bed: Bed,
    pub model: StressModel,
    pub restitution: f64,
}

impl Combo {
    /// `<bed case name>_<model>_e<e>`, the run's folder name.
    pub fn name(&self) -> String {
        let bed = self.bed.case_file().trim_end_matches(".toml");
        format!("{bed}_{}_e{:.2}", self.model.as_str(), self.restitution)
    }
    fn label(&self) -> String {
        format!("{}, e = {:.2}", self.model.as_str(), self.restitution)
    }
    /// The run whose files this combination reads: itself, except that `mppic` has no
    /// restitution coefficient (no term of its stress or its step reads e), so its runs at
    /// every e are the run at the first.
    pub fn computed_by(&self) -> Combo {
        match self.model {
            StressModel::Mppic => Combo {
                restitution: RESTITUTIONS[0],
                ..*self
            },
            _ => *self,
        }
    }
}

/// Every run of the report: both beds × three models × two restitution coefficients.
pub fn matrix() -> Vec<Combo> {
    let mut v = Vec::new();
    for bed in [Bed::Jet, Bed::Bubbling] {
        for model in MODELS {
            for restitution in RESTITUTIONS {
                v.push(Combo {
                    bed,
                    model,
                    restitution,
                });
            }
        }
    }
    v
}

/// What `fluidbed report` is asked for.
#[derive(Clone, Debug)]
pub struct ReportOptions {
    /// The report folder (report.md, figures/).
    pub out_dir: PathBuf,
    /// Where the runs live (default `<out_dir>/runs`).
    pub runs_dir: PathBuf,
    /// Where the shipped cases come from (the binary's copies, or `--cases DIR`).
    pub cases: crate::io::case::CaseSet,
    pub backend: BackendChoice,
    /// Simulated end time of the bubbling bed (s); the paper averages it over 20–30 s.
    pub bubbling_end_time: f64,
    /// Simulated time of the jet bed after its jet opens (s): the run ends at the case's
    /// `gas.jet_start_time` plus this, and its figures count time from the opening.
    pub jet_end_time: f64,
    /// Factor on the cases' nx and ny, and on their parcel counts.
    pub resolution: f64,
    pub parcels: f64,
    /// A measured lateral bubble-probability profile at 0.25 m (CSV: x, probability) for
    /// Table 2; default: the ktgf-stress, e = 0.99 run.
    pub reference: Option<PathBuf>,
    /// `--set` overrides applied to every run after the report's own (model, e, end time, grid).
    pub sets: Vec<String>,
    /// Runs at a time (each run uses one thread on the CPU backend).
    pub jobs: usize,
    /// Replace an existing report folder.
    pub force: bool,
    pub progress: bool,
}

/// Where the runs were computed: each distinct backend (with its adapter) and machine of their
/// summaries, with how many runs each.
fn computed_on(runs: &[RunData]) -> String {
    let mut seen: Vec<(String, usize)> = Vec::new();
    for r in runs.iter().filter(|r| r.combo.computed_by() == r.combo) {
        let what = format!(
            "{} on {}",
            r.summary["backend"]
                .as_str()
                .unwrap_or("an unrecorded backend"),
            crate::run::machine::describe(&r.summary["machine"])
        );
        match seen.iter_mut().find(|(w, _)| *w == what) {
            Some((_, n)) => *n += 1,
            None => seen.push((what, 1)),
        }
    }
    seen.iter()
        .map(|(w, n)| format!("{w} ({n} run{})", if *n == 1 { "" } else { "s" }))
        .collect::<Vec<_>>()
        .join("; ")
}

/// The first statistics sample of the bubbling bed (s): the paper averages the last 10 s of
/// 30 s, so a run averages its last 10 s, but none of its start-up (the case's
/// `statistics.start`, `start_up`); a run too short for both averages from a third of its time.
pub fn averaging_start(end_time: f64, start_up: f64) -> f64 {
    (end_time - 10.0).max(start_up.min(end_time / 3.0))
}

/// The case of one run of the matrix.
pub fn combo_case(combo: &Combo, o: &ReportOptions) -> Result<Case> {
    let file = combo.bed.case_file();
    let base = o.cases.load(file, &[])?;
    let scale = |n: usize, f: f64| ((n as f64 * f).round() as usize).max(2);
    let end = match combo.bed {
        Bed::Jet => base.gas.jet_start_time + o.jet_end_time,
        Bed::Bubbling => o.bubbling_end_time,
    };
    let mut set = vec![
        format!("model.stress={}", combo.model.as_str()),
        format!("particles.restitution={}", combo.restitution),
        format!("output.end_time={end}"),
        format!("domain.nx={}", scale(base.domain.nx, o.resolution)),
        format!("domain.ny={}", scale(base.domain.ny, o.resolution)),
        format!("bed.parcels={}", scale(base.bed.parcels, o.parcels)),
        "output.snapshot_csv=true".into(),
        "output.snapshots=true".into(),
    ];
    match combo.bed {
        Bed::Bubbling => set.push(format!(
            "statistics.start={}",
            averaging_start(end, base.statistics.start)
        )),
        // The single bubble is sampled from the jet's opening: that is its t = 0.
        Bed::Jet => set.push(format!("statistics.start={}", base.gas.jet_start_time)),
    }
    set.extend(o.sets.iter().cloned());
    Ok(o.cases.load(file, &set)?)
}

/// One finished run as the report reads it.
struct RunData {
    combo: Combo,
    case: Case,
    dir: PathBuf,
    summary: serde_json::Value,
}

impl RunData {
    fn grid(&self) -> Grid {
        crate::solver::case_grid(&self.case)
    }
    /// The snapshot field nearest to `time` (s) and its time.
    fn snapshot(&self, time: f64) -> Result<(f64, Vec<f32>)> {
        let dt = self.case.output.interval;
        let k = (time / dt).round().max(0.0) as usize;
        let path = crate::io::output::snapshot_png_path(&self.dir, k).with_extension("csv");
        let t = Table::read(&path)?;
        let v = t.column("solids_fraction")?;
        Ok((k as f64 * dt, v.into_iter().map(|x| x as f32).collect()))
    }
    fn statistic(&self, key: &str) -> f64 {
        self.summary["statistics"][key].as_f64().unwrap_or(f64::NAN)
    }
    fn averages(&self) -> Result<Table> {
        Table::read(&self.dir.join("statistics/time_averages.csv"))
    }
}

fn fig(o: &ReportOptions, name: &str) -> PathBuf {
    o.out_dir.join("figures").join(name)
}

/// Run the matrix and write the report. Returns the path of report.md.
pub fn report(o: &ReportOptions) -> Result<PathBuf> {
    // The report folder is this report's until it is written (each run's folder is locked by
    // its run).
    let _lock = crate::io::output::lock_out_dir(&o.out_dir, "report")?;
    if o.out_dir.join("report.md").exists() && !o.force {
        return Err(Error::Output(format!(
            "{} exists; pass --force to replace the report",
            o.out_dir.join("report.md").display()
        )));
    }
    for s in &o.sets {
        let key = s.split('=').next().unwrap_or("").trim();
        if ["model.stress", "particles.restitution", "output.end_time"].contains(&key) {
            return Err(Error::Input(format!(
                "--set {s}: the report sets {key} itself for each run of its matrix"
            )));
        }
    }
    let cases: Vec<(Combo, Case)> = matrix()
        .into_iter()
        .map(|c| Ok((c, combo_case(&c, o)?)))
        .collect::<Result<_>>()?;
    std::fs::create_dir_all(o.out_dir.join("figures"))
        .map_err(|e| Error::Output(format!("cannot create '{}': {e}", o.out_dir.display())))?;
    let start = Instant::now();
    let batch: Vec<BatchRun> = cases
        .iter()
        .filter(|(combo, _)| combo.computed_by() == *combo)
        .map(|(combo, case)| BatchRun {
            name: combo.name(),
            dir: o.runs_dir.join(combo.name()),
            case: case.clone(),
            backend: o.backend,
        })
        .collect();
    run_batch(&batch, o.jobs, o.progress, "report")?;
    let runs: Vec<RunData> = cases
        .into_iter()
        .map(|(combo, case)| {
            let dir = o.runs_dir.join(combo.computed_by().name());
            let text = std::fs::read_to_string(dir.join("summary.json"))
                .map_err(|e| Error::Input(format!("{}: {e}", dir.display())))?;
            let summary = serde_json::from_str(&text)
                .map_err(|e| Error::Input(format!("{}: {e}", dir.display())))?;
            Ok(RunData {
                combo,
                case,
                dir,
                summary,
            })
        })
        .collect::<Result<_>>()?;
    let mut md = String::from("# fluidbed report: the paper's comparison\n\n");
    let jet = &runs
        .iter()
        .find(|r| r.combo.bed == Bed::Jet)
        .expect("jet runs")
        .case;
    let bub = &runs
        .iter()
        .find(|r| r.combo.bed == Bed::Bubbling)
        .expect("bubbling runs")
        .case;
    md.push_str(&format!(
        "Three solid-stress models × e = 0.90, 0.99 on both beds ({} combinations in {} runs, `{}`: `mppic` has no restitution coefficient, so its e = 0.99 rows read its e = 0.90 run), made by `{}` in {:.0} s of wall time; the runs themselves took {:.0} s (each run's own wall time, summed over the {} runs, whether run now or reused).\n\n\
         - jet bed: {} × {} cells, {} parcels, {} s simulated, the jet opened at {} s (the background alone fluidizing the bed before), statistics every {} s from {:.2} s;\n\
         - bubbling bed: {} × {} cells, {} parcels, {} s simulated, statistics every {} s from {:.2} s.\n\n\
         Each run's own files (probes.csv, statistics/, probes/, snapshots/, summary.json, case.toml) are in `{}`. The runs were computed by {}; this report was written on {}.\n\n",
        runs.len(),
        batch.len(),
        o.backend_label(),
        std::env::args().collect::<Vec<_>>().join(" "),
        start.elapsed().as_secs_f64(),
        runs.iter()
            .filter(|r| r.combo.computed_by() == r.combo)
            .map(|r| r.summary["wall_time"].as_f64().unwrap_or(0.0))
            .sum::<f64>(),
        batch.len(),
        jet.domain.nx,
        jet.domain.ny,
        jet.bed.parcels,
        jet.output.end_time,
        jet.gas.jet_start_time,
        jet.statistics.interval,
        jet.statistics.start,
        bub.domain.nx,
        bub.domain.ny,
        bub.bed.parcels,
        bub.output.end_time,
        bub.statistics.interval,
        bub.statistics.start,
        o.runs_dir.display(),
        computed_on(&runs),
        crate::run::machine::describe(&crate::run::machine::summary()),
    ));
    figure_1(o, &mut md)?;
    let jet_runs: Vec<&RunData> = runs.iter().filter(|r| r.combo.bed == Bed::Jet).collect();
    let bubbling: Vec<&RunData> = runs
        .iter()
        .filter(|r| r.combo.bed == Bed::Bubbling)
        .collect();
    figure_2(o, &jet_runs, &mut md)?;
    bubbling_figures(o, &bubbling, &mut md)?;
    figure_6(o, &runs, &mut md)?;
    findings::findings_section(o, &jet_runs, &bubbling, &mut md)?;
    budget::stress_budget_section(o, &runs, &mut md)?;
    md.push_str("## Runs\n\n| run | steps | wall time (s) | max εp seen | pressure drop mean ± std (Pa) | bubbles per sample |\n|---|---|---|---|---|---|\n");
    for r in &runs {
        md.push_str(&format!(
            "| {} | {} | {:.0} | {:.3} | {:.0} ± {:.0} | {:.2} |\n",
            r.combo.name(),
            r.summary["steps"],
            r.summary["wall_time"].as_f64().unwrap_or(f64::NAN),
            r.summary["extremes"]["max_solids_fraction"]
                .as_f64()
                .unwrap_or(f64::NAN),
            r.statistic("pressure_drop_mean"),
            r.statistic("pressure_drop_std"),
            r.statistic("bubbles_per_sample"),
        ));
    }
    let path = o.out_dir.join("report.md");
    write_atomic(&path, md.as_bytes())?;
    Ok(path)
}

impl ReportOptions {
    fn backend_label(&self) -> &'static str {
        match self.backend {
            BackendChoice::Auto => "--backend auto",
            BackendChoice::Gpu => "--backend gpu",
            BackendChoice::Cpu => "--backend cpu",
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_matrix_has_twelve_distinct_runs() {
        let m = matrix();
        assert_eq!(m.len(), 12);
        let mut names: Vec<String> = m.iter().map(Combo::name).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), 12);
        assert!(names.contains(&"hernandez_bubbling_ktgf-stress_e0.99".to_string()));
        // Ten are computed: mppic's second e reads its first.
        let computed: Vec<Combo> = m
            .iter()
            .filter(|c| c.computed_by() == **c)
            .copied()
            .collect();
        assert_eq!(computed.len(), 10);
        assert!(computed
            .iter()
            .all(|c| c.model != StressModel::Mppic || c.restitution == RESTITUTIONS[0]));
    }

    #[test]
    fn averaging_window_follows_the_paper_for_long_runs() {
        // The paper's window; 10 s after a 1 s start-up; a run too short for both.
        assert_eq!(averaging_start(30.0, 1.0), 20.0);
        assert_eq!(averaging_start(11.5, 1.0), 1.5);
        assert_eq!(averaging_start(4.0, 1.0), 1.0);
        assert_eq!(averaging_start(1.5, 1.0), 0.5);
    }
}
