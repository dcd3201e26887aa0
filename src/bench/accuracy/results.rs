//! One bed's sweep run (or reused) and measured: its rows, the error floor and the
//! recommendations.

use super::*;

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

pub(super) fn backend_of(s: &Settings) -> BackendChoice {
    if s.backend == "gpu" {
        BackendChoice::Gpu
    } else {
        BackendChoice::Cpu
    }
}

/// Run (or reuse) one bed's sweep and measure it.
pub(super) fn bed_result(o: &AccuracyOptions, bed: Bed) -> Result<BedResult> {
    let base = o.cases.load(crate::analysis::report::case_file(bed), &[])?;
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
                (&o.cases, crate::analysis::report::case_file(bed)),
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
