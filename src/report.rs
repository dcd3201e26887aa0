//! `fluidbed report`: the paper's comparison from one command. It runs (or reuses finished runs
//! of) the matrix of the three stress models × two restitution coefficients on both beds, reads
//! what each run wrote (time averages, bubble counts, probe profiles, snapshot fields, summary)
//! and writes a folder with `report.md` and its figures: the equivalents of the paper's Fig. 1–6
//! and Table 2.
//!
//! A run is reused when its folder holds a `case.toml` equal to the case the report would run
//! and a `summary.json` whose status is "ok"; otherwise it is run again. Options shorten the
//! matrix (end times, a resolution and a parcel factor) so a reduced report fits a laptop.

use crate::case::{Case, StressModel};
use crate::grid::Grid;
use crate::output::write_atomic;
use crate::plot::{field_maps, line_plot, FieldMap, LinePlot, Series, SeriesStyle};
use crate::postprocess::{compare_profiles, Profile, Table, ValueColumn};
use crate::run::batch::{run_batch, BatchRun};
use crate::run::BackendChoice;
use crate::{Error, Result};
use std::path::PathBuf;
use std::time::Instant;

/// The "Which stress carries the solids" section (issue 27).
mod budget;
/// The "The paper's four findings" section (issue 27).
mod findings;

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
    pub cases: crate::case::CaseSet,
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
    /// Runs at a time (each run uses one thread on the CPU backend).
    pub jobs: usize,
    /// Replace an existing report folder.
    pub force: bool,
    pub progress: bool,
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
        let path = crate::output::snapshot_png_path(&self.dir, k).with_extension("csv");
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

/// Fig. 1 equivalent: the solids mass the grid holds right after seeding against the parcel
/// count (Σ εp V ρp over the cells, against the bed mass the case asks for).
fn figure_1(o: &ReportOptions, md: &mut String) -> Result<()> {
    let mut rows = Vec::new();
    for n in [1_000usize, 5_000, 20_000, 50_000, 100_000, 250_000] {
        let case = o
            .cases
            .load(Bed::Bubbling.case_file(), &[format!("bed.parcels={n}")])?;
        let g = crate::solver::case_grid(&case);
        let params = crate::params::Params::from_case(&case, &g);
        let mut solver = crate::solver::Solver::new(
            &case,
            crate::cpu::CpuBackend::new(params),
            &crate::init::seed_parcels(&case),
        )?;
        let mut parcels = crate::state::Parcels::default();
        let mut fields = crate::state::Fields::new(&g);
        solver.download(&mut parcels, &mut fields)?;
        let grid_mass: f64 = fields
            .solids_fraction
            .iter()
            .map(|&e| e as f64 * g.cell_volume() as f64 * case.particles.density)
            .sum();
        let peak = fields.solids_fraction.iter().fold(0.0f32, |m, &e| m.max(e));
        rows.push((n, grid_mass, case.bed_mass(), peak));
    }
    line_plot(
        &fig(o, "fig1_mass_vs_parcels.png"),
        &LinePlot {
            title: "Bed mass on the grid after seeding (0.3 m static bed)".into(),
            x_label: "parcels".into(),
            y_label: "solids mass (kg)".into(),
            series: vec![
                Series {
                    name: "grid sum of eps_p V rho_p".into(),
                    points: rows.iter().map(|r| (r.0 as f64, r.1)).collect(),
                    style: SeriesStyle::LineAndPoints,
                },
                Series {
                    name: "bed mass of the case".into(),
                    points: rows.iter().map(|r| (r.0 as f64, r.2)).collect(),
                    style: SeriesStyle::Line,
                },
            ],
            x_range: None,
            y_range: Some((0.0, 1.2 * rows[0].2)),
        },
    )?;
    md.push_str("## Fig. 1 — bed mass against the parcel count\n\n");
    md.push_str("fluidbed gives each parcel the real-particle count that makes the bed's mass right for any parcel count, so the mass on the grid does not depend on it. What the count decides is how evenly the bed is represented: with a few parcels per cell single cells overpack (the peak cell εp below), which is why the paper needed at least 250 000 parcels to reach 0.6 everywhere. The grid sum after seeding on the full 90 × 140 grid:\n\n");
    md.push_str("![Fig. 1](figures/fig1_mass_vs_parcels.png)\n\n| parcels | grid mass (kg) | case bed mass (kg) | peak cell εp |\n|---|---|---|---|\n");
    for (n, m, want, peak) in &rows {
        md.push_str(&format!("| {n} | {m:.5} | {want:.5} | {peak:.3} |\n"));
    }
    md.push('\n');
    Ok(())
}

/// One map panel per run: its cell field on its grid, scaled 0..`vmax(run)`.
fn run_maps<'a>(
    fields: &'a [(&RunData, Vec<f32>)],
    label: &str,
    vmax: impl Fn(&RunData) -> f64,
) -> Vec<FieldMap<'a>> {
    fields
        .iter()
        .map(|(r, v)| {
            let g = r.grid();
            FieldMap {
                title: r.combo.label(),
                nx: g.nx,
                ny: g.ny,
                dx: g.dx as f64,
                dy: g.dy as f64,
                values: v,
                vmin: 0.0,
                vmax: vmax(r),
                colour_bar_label: label.into(),
            }
        })
        .collect()
}

/// Panels of one bed's snapshots at `time` for every run.
fn snapshot_panels(o: &ReportOptions, runs: &[&RunData], time: f64, file: &str) -> Result<f64> {
    let mut fields = Vec::new();
    let mut shown = time;
    for r in runs {
        let (t, v) = r.snapshot(time)?;
        shown = t;
        fields.push((*r, v));
    }
    let maps = run_maps(&fields, "solids fraction", |r| {
        r.case.particles.packing_limit
    });
    field_maps(&fig(o, file), &maps, 3)?;
    Ok(shown)
}

/// Bubble-count and diameter series of one run: (time, count), (time, largest diameter).
type BubbleSeries = (Vec<(f64, f64)>, Vec<(f64, f64)>);

/// The series' times count from the jet's opening (`gas.jet_start_time`), the experiment's t = 0.
fn bubble_series(r: &RunData) -> Result<BubbleSeries> {
    let t = Table::read(&r.dir.join("statistics/bubble_counts.csv"))?;
    let opened = r.case.gas.jet_start_time;
    let time: Vec<f64> = t.column("time")?.iter().map(|t| t - opened).collect();
    let count = t.column("bubbles")?;
    let largest = t.column("largest_diameter")?;
    Ok((
        time.iter().copied().zip(count).collect(),
        time.iter().copied().zip(largest).collect(),
    ))
}

/// Fig. 2: the single bubble per model, and its tracked size and the void count in time, all
/// timed from the jet's opening.
fn figure_2(o: &ReportOptions, runs: &[&RunData], md: &mut String) -> Result<()> {
    let after = 0.4f64.min(o.jet_end_time);
    let opened = runs.first().map_or(0.0, |r| r.case.gas.jet_start_time);
    let shown = snapshot_panels(o, runs, opened + after, "fig2_single_bubble.png")? - opened;
    let mut count = Vec::new();
    let mut size = Vec::new();
    for r in runs {
        let (c, d) = bubble_series(r)?;
        count.push(Series {
            name: r.combo.label(),
            points: c,
            style: SeriesStyle::Line,
        });
        size.push(Series {
            name: r.combo.label(),
            points: d.into_iter().map(|(t, d)| (t, 1e3 * d)).collect(),
            style: SeriesStyle::Line,
        });
    }
    line_plot(
        &fig(o, "fig2_bubble_diameter.png"),
        &LinePlot {
            title: "Largest bubble, jet bed".into(),
            x_label: "time after the jet opened (s)".into(),
            y_label: "equivalent diameter (mm)".into(),
            series: size,
            x_range: None,
            y_range: None,
        },
    )?;
    line_plot(
        &fig(o, "fig2_void_count.png"),
        &LinePlot {
            title: "Bubbles (voids below the threshold, freeboard excluded), jet bed".into(),
            x_label: "time after the jet opened (s)".into(),
            y_label: "bubbles".into(),
            series: count,
            x_range: None,
            y_range: None,
        },
    )?;
    md.push_str(&format!(
        "## Fig. 2 — the single bubble (jet bed) {shown:.2} s after the jet opened\n\nThe bed is fluidized by the background flow first; the jet opens at t = {opened:.2} s of the run (`gas.jet_start_time`), and every time here counts from then.\n\n![Fig. 2](figures/fig2_single_bubble.png)\n\n\
         The tracked bubbles (`statistics/bubble_counts.csv` of each run; a bubble is a 4-connected void below the sample's threshold of at least {} cells and {:.0} mm equivalent diameter, the void joined to the freeboard left out):\n\n\
         ![largest bubble](figures/fig2_bubble_diameter.png)\n![bubble count](figures/fig2_void_count.png)\n\n",
        runs.first().map_or(0, |r| r.case.statistics.min_bubble_cells),
        1e3 * runs.first().map_or(0.0, |r| r.case.statistics.min_bubble_diameter),
    ));
    md.push_str("| run | largest bubble at the snapshot (mm) | its interior εp | bubbles at the snapshot | most bubbles at once |\n|---|---|---|---|---|\n");
    for r in runs {
        let (c, d) = bubble_series(r)?;
        let t = Table::read(&r.dir.join("statistics/bubble_counts.csv"))?;
        let interior: Vec<(f64, f64)> = d
            .iter()
            .map(|p| p.0)
            .zip(t.column("largest_interior_solids_fraction")?)
            .collect();
        let at = |s: &[(f64, f64)]| {
            s.iter()
                .min_by(|a, b| (a.0 - shown).abs().total_cmp(&(b.0 - shown).abs()))
                .map_or(f64::NAN, |p| p.1)
        };
        let most = c.iter().fold(0.0f64, |m, p| m.max(p.1));
        let inside = match at(&interior) {
            v if v.is_finite() => format!("{v:.3}"),
            _ => "– (no interior)".into(),
        };
        md.push_str(&format!(
            "| {} | {:.1} | {inside} | {:.0} | {most:.0} |\n",
            r.combo.label(),
            1e3 * at(&d),
            at(&c)
        ));
    }
    md.push('\n');
    Ok(())
}

/// Lateral bubble-probability profile of a bubbling run at 0.25 m.
fn lateral_profile(r: &RunData) -> Result<Profile> {
    Profile::read_csv(
        &r.dir.join("probes/lateral_0.25m_profile.csv"),
        Some("x"),
        ValueColumn::Named("bubble_probability"),
    )
}

/// Figs. 3–5 and Table 2 for the bubbling bed.
fn bubbling_figures(o: &ReportOptions, runs: &[&RunData], md: &mut String) -> Result<()> {
    let t3 = 1.0f64.min(o.bubbling_end_time);
    let shown = snapshot_panels(o, runs, t3, "fig3_bubbling_snapshots.png")?;
    md.push_str(&format!(
        "## Fig. 3 — bubbling bed at t = {shown:.2} s\n\n![Fig. 3](figures/fig3_bubbling_snapshots.png)\n\n"
    ));
    // Fig. 4
    let mut series = Vec::new();
    for r in runs {
        let p = lateral_profile(r)?;
        series.push(Series {
            name: r.combo.label(),
            points: p.points().to_vec(),
            style: SeriesStyle::Line,
        });
    }
    let reference = match &o.reference {
        Some(path) => Some(Profile::read_csv(path, None, ValueColumn::Default)?),
        None => None,
    };
    if let Some(m) = &reference {
        series.push(Series {
            name: format!("measured ({})", m.source),
            points: m.points().to_vec(),
            style: SeriesStyle::Points,
        });
    }
    line_plot(
        &fig(o, "fig4_lateral_bubble_probability.png"),
        &LinePlot {
            title: "Bubble probability 0.25 m above the distributor".into(),
            x_label: "x (m)".into(),
            y_label: "bubble probability".into(),
            series,
            x_range: None,
            y_range: Some((0.0, 1.0)),
        },
    )?;
    let (first, last) = (
        runs[0].statistic("first_sample"),
        runs[0].statistic("last_sample"),
    );
    md.push_str(&format!(
        "## Fig. 4 — lateral bubble probability at 0.25 m\n\nAveraged over {} samples from {first:.2} to {last:.2} s (`probes/lateral_0.25m_profile.csv`).\n\n![Fig. 4](figures/fig4_lateral_bubble_probability.png)\n\n",
        runs[0].statistic("samples")
    ));
    // Fig. 5
    let mut prob = Vec::new();
    let mut eps = Vec::new();
    for r in runs {
        let a = r.averages()?;
        let to32 = |v: Vec<f64>| v.into_iter().map(|x| x as f32).collect::<Vec<f32>>();
        prob.push((*r, to32(a.column("bubble_probability")?)));
        eps.push((*r, to32(a.column("solids_fraction")?)));
    }
    for (list, file, label, vmax) in [
        (
            &prob,
            "fig5_bubble_probability.png",
            "bubble probability",
            None,
        ),
        (
            &eps,
            "fig5_mean_solids_fraction.png",
            "mean solids fraction",
            Some(()),
        ),
    ] {
        let maps = run_maps(list, label, |r| {
            if vmax.is_some() {
                r.case.particles.packing_limit
            } else {
                1.0
            }
        });
        field_maps(&fig(o, file), &maps, 3)?;
    }
    md.push_str("## Fig. 5 — bubble probability and time-averaged solids fraction\n\nThe bubble probability counts the cells of the bubbles the detection counts (as Fig. 2 and `statistics/bubbles.csv`): the freeboard and voids below the minimum size are not bubbles.\n\n![bubble probability](figures/fig5_bubble_probability.png)\n\n![mean solids fraction](figures/fig5_mean_solids_fraction.png)\n\n");
    // Table 2
    let (reference, source) = match reference {
        Some(m) => {
            let s = m.source.clone();
            (m, s)
        }
        None => {
            let r = runs
                .iter()
                .find(|r| r.combo.model == StressModel::KtgfStress && r.combo.restitution > 0.95)
                .ok_or_else(|| {
                    Error::Input("no ktgf-stress, e = 0.99 run for the reference".into())
                })?;
            (lateral_profile(r)?, format!("the {} run", r.combo.label()))
        }
    };
    md.push_str(&format!(
        "## Table 2 — lateral bubble probability at 0.25 m against {source}\n\nRMSD = √(Σ(Y − X)²/N), CV = RMSD / √(ΣX²/N) (eq. 16–17), each run's profile interpolated onto the reference points (`fluidbed compare` computes the same).\n\n| run | RMSD | CV (%) | points |\n|---|---|---|---|\n"
    ));
    if reference.points().iter().all(|p| p.1 == 0.0) {
        md.push_str("| (none: the reference has no bubble at 0.25 m in the averaging window, so CV is undefined) | | | |\n\n");
        return Ok(());
    }
    for r in runs {
        let c = compare_profiles(&lateral_profile(r)?, &reference)?;
        md.push_str(&format!(
            "| {} | {:.4} | {:.1} | {} |\n",
            r.combo.label(),
            c.rmsd,
            100.0 * c.cv,
            c.points_used
        ));
    }
    md.push('\n');
    Ok(())
}

/// Fig. 6: the solids fraction inside bubbles against the restitution coefficient.
fn figure_6(o: &ReportOptions, runs: &[RunData], md: &mut String) -> Result<()> {
    let mut series = Vec::new();
    md.push_str("## Fig. 6 — solids fraction inside bubbles against the restitution coefficient\n\nThe mean εp over the bubbles' interior cells, averaged over the samples (`interior_solids_fraction_in_bubbles` in summary.json): a bubble's region is its void and the solids it encloses, its interior that region without its rim (the cells with a face on the emulsion outside), so the measure is bounded by εmax, not by the threshold. In brackets the mean over the void cells (`solids_fraction_in_bubbles`), which every void cell keeps below the threshold (≈ 0.3).\n\n| bed | model | e = 0.90 | e = 0.99 |\n|---|---|---|---|\n");
    for bed in [Bed::Jet, Bed::Bubbling] {
        for model in MODELS {
            let points: Vec<(f64, f64)> = runs
                .iter()
                .filter(|r| r.combo.bed == bed && r.combo.model == model)
                .map(|r| {
                    (
                        r.combo.restitution,
                        r.statistic("interior_solids_fraction_in_bubbles"),
                    )
                })
                .collect();
            let void_means: Vec<f64> = runs
                .iter()
                .filter(|r| r.combo.bed == bed && r.combo.model == model)
                .map(|r| r.statistic("solids_fraction_in_bubbles"))
                .collect();
            let cell = |k: usize| match (points.get(k), void_means.get(k)) {
                (Some((_, v)), Some(w)) if v.is_finite() => format!("{v:.3} ({w:.3})"),
                (_, Some(w)) if w.is_finite() => format!("– (no interior; {w:.3})"),
                _ => "– (no bubble)".into(),
            };
            md.push_str(&format!(
                "| {} | {} | {} | {} |\n",
                bed.label(),
                model.as_str(),
                cell(0),
                cell(1)
            ));
            series.push(Series {
                name: format!("{}, {}", bed.label(), model.as_str()),
                points,
                style: SeriesStyle::LineAndPoints,
            });
        }
    }
    line_plot(
        &fig(o, "fig6_solids_in_bubbles.png"),
        &LinePlot {
            title: "Solids fraction inside bubbles".into(),
            x_label: "restitution coefficient".into(),
            y_label: "mean solids fraction in bubble interiors".into(),
            series,
            x_range: Some((0.88, 1.0)),
            y_range: None,
        },
    )?;
    md.push_str("\n![Fig. 6](figures/fig6_solids_in_bubbles.png)\n\n");
    Ok(())
}

/// Run the matrix and write the report. Returns the path of report.md.
pub fn report(o: &ReportOptions) -> Result<PathBuf> {
    // The report folder is this report's until it is written (each run's folder is locked by
    // its run).
    let _lock = crate::output::lock_out_dir(&o.out_dir, "report")?;
    if o.out_dir.join("report.md").exists() && !o.force {
        return Err(Error::Output(format!(
            "{} exists; pass --force to replace the report",
            o.out_dir.join("report.md").display()
        )));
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
        "Three solid-stress models × e = 0.90, 0.99 on both beds ({} combinations in {} runs, `{}`: `mppic` has no restitution coefficient, so its e = 0.99 rows read its e = 0.90 run), made by `{}` in {:.0} s of wall time for the matrix.\n\n\
         - jet bed: {} × {} cells, {} parcels, {} s simulated, the jet opened at {} s (the background alone fluidizing the bed before), statistics every {} s from {:.2} s;\n\
         - bubbling bed: {} × {} cells, {} parcels, {} s simulated, statistics every {} s from {:.2} s.\n\n\
         Each run's own files (probes.csv, statistics/, probes/, snapshots/, summary.json, case.toml) are in `{}`.\n\n",
        runs.len(),
        batch.len(),
        o.backend_label(),
        std::env::args().collect::<Vec<_>>().join(" "),
        start.elapsed().as_secs_f64(),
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
        o.runs_dir.display()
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
