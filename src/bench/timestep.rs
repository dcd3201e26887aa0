//! `fluidbed bench timestep`: what a setting does to the time step and to the wall time per
//! simulated second, the cost a user pays. Each variant (a list of `--set` overrides) runs on
//! each backend from the seeded bed, or from a checkpoint (a bed that has bubbled for seconds:
//! the start-up's steps are not the developed bed's); all are first advanced untimed by
//! `warmup_time`, then the timed window is taken in rounds that alternate between them, each
//! round advancing every run to the same simulated time, so a change in a shared machine's load
//! falls on all alike.

use crate::backend::Backend;
use crate::init::seed_parcels;
use crate::io::case::load_case;
use crate::io::checkpoint::Checkpoint;
use crate::solver::Solver;
use crate::state::DtLimit;
use crate::{Error, Result};
use std::path::Path;
use std::time::Instant;

/// One set of overrides under a name (e.g. "before": explicit packing).
#[derive(Clone, Debug)]
pub struct Variant {
    pub name: String,
    pub sets: Vec<String>,
}

impl Variant {
    /// `NAME=KEY=VALUE,KEY=VALUE` (or just `NAME` for the case as it is).
    pub fn parse(s: &str) -> Result<Variant> {
        let (name, sets) = match s.split_once('=') {
            Some((name, rest)) => (name, rest.split(',').map(str::to_string).collect()),
            None => (s, Vec::new()),
        };
        if name.is_empty() {
            return Err(Error::Input(format!(
                "--variant {s:?}: expected NAME or NAME=KEY=VALUE[,KEY=VALUE...]"
            )));
        }
        Ok(Variant {
            name: name.to_string(),
            sets,
        })
    }
}

/// What one variant on one backend did over the timed window.
#[derive(Clone, Debug)]
pub struct TimestepResult {
    pub variant: String,
    pub backend: String,
    /// Steps in the timed window.
    pub steps: usize,
    /// Simulated time at the start of the timed window (s).
    pub window_start: f64,
    /// Simulated time of the window (s).
    pub simulated: f64,
    /// Wall time of the window's steps (s).
    pub wall: f64,
    pub median_dt: f64,
    pub min_dt: f64,
    /// Steps whose Δt each bound set, in `DtLimit::ALL` order.
    pub limits: [usize; 7],
    /// The largest cell solids fraction the steps reported.
    pub peak_solids_fraction: f32,
    /// Pressure CG iterations over the window's steps.
    pub pressure_iterations: u64,
    /// Packing-correction CG iterations (first solves and repeats) over the window's steps.
    pub packing_iterations: u64,
    /// Repeated packing corrections (each one more solve and parcel move).
    pub packing_repeats: u64,
    /// Velocity-projection CG iterations over the window's steps (`numerics.packing_projection`).
    pub projection_iterations: u64,
    /// Readbacks that waited for the device over the window's steps (`Backend::host_syncs`).
    pub host_syncs: u64,
}

impl TimestepResult {
    pub fn wall_per_simulated_second(&self) -> f64 {
        self.wall / self.simulated
    }
    pub fn steps_per_simulated_second(&self) -> f64 {
        self.steps as f64 / self.simulated
    }
    /// Mean of `n` over the window's steps.
    fn per_step(&self, n: u64) -> f64 {
        n as f64 / self.steps.max(1) as f64
    }
}

struct Runner {
    solver: Solver<Box<dyn Backend>>,
    variant: String,
    backend: String,
    start: f64,
    dts: Vec<f64>,
    wall: f64,
    limits: [usize; 7],
    peak: f32,
    pressure_iterations: u64,
    packing_iterations: u64,
    packing_repeats: u64,
    projection_iterations: u64,
    host_syncs: u64,
}

impl Runner {
    /// Step until the simulated time reaches `t`; timed steps are recorded.
    fn advance_to(&mut self, t: f64, timed: bool) -> Result<()> {
        while self.solver.time < t {
            let clock = Instant::now();
            let syncs = self.solver.backend.host_syncs();
            let r = self.solver.step()?;
            if timed {
                self.host_syncs += self.solver.backend.host_syncs() - syncs;
                self.wall += clock.elapsed().as_secs_f64();
                self.dts.push(r.dt as f64);
                let k = DtLimit::ALL.iter().position(|l| *l == r.dt_limit).unwrap();
                self.limits[k] += 1;
                self.peak = self.peak.max(r.stats.max_solids_fraction);
                self.pressure_iterations += r.cg.iterations as u64;
                self.packing_iterations += r.packing.iterations as u64;
                self.packing_repeats += r.packing_repeats as u64;
                self.projection_iterations += r.projection.iterations as u64;
            }
            if self.solver.steps > 10_000_000 {
                return Err(Error::Input("bench timestep: over 10⁷ steps".into()));
            }
        }
        Ok(())
    }
}

/// Makes the backend named "cpu" or "gpu" for a case's parameters.
pub type MakeBackend<'a> = &'a dyn Fn(&str, &crate::params::Params) -> Result<Box<dyn Backend>>;

/// What to run: the case, overrides for every variant, the variants, the backends by name
/// ("cpu", "gpu"), the untimed simulated time, the timed window (s) and its rounds; and the
/// state to start from (the seeded bed without one).
pub struct TimestepBench<'a> {
    pub case: &'a Path,
    pub from: Option<&'a Checkpoint>,
    pub sets: &'a [String],
    pub variants: &'a [Variant],
    pub backends: &'a [&'a str],
    pub warmup_time: f64,
    pub time: f64,
    pub rounds: usize,
}

/// A variant's parameters with what the solver changes from step to step taken from a
/// checkpoint's: the step and the one before it (the growth bound and the drag's lag), the
/// ramped inflow and the per-step weights, which the next step would otherwise start from
/// the case's values.
fn resumed_params(
    variant: crate::params::Params,
    saved: &crate::params::Params,
) -> crate::params::Params {
    let mut p = variant;
    p.dt = saved.dt;
    p.dt_prev = saved.dt_prev;
    p.inlet_velocity = saved.inlet_velocity;
    p.jet_velocity = saved.jet_velocity;
    p.packing_velocity_weight = saved.packing_velocity_weight;
    p.max_stress_accel = saved.max_stress_accel;
    p.projection_floor = saved.projection_floor;
    p
}

/// Every variant on every backend `make_backend` gives, warmed up to `warmup_time`, then timed
/// over `time` simulated seconds in `rounds` alternating rounds.
pub fn timestep_bench(
    b: &TimestepBench,
    make_backend: MakeBackend,
    progress: &dyn Fn(&str),
) -> Result<Vec<TimestepResult>> {
    let start = b.from.map_or(0.0, |c| c.header.solver.time);
    let (warmup_time, time) = (start + b.warmup_time, b.time);
    let mut runners = Vec::new();
    for v in b.variants {
        let sets: Vec<String> = b.sets.iter().chain(v.sets.iter()).cloned().collect();
        let case = load_case(b.case, &sets)?;
        let params = crate::params::Params::from_case(&case, &crate::solver::case_grid(&case));
        for &name in b.backends {
            let backend = make_backend(name, &params)?;
            let name = backend.name();
            let solver = match b.from {
                None => Solver::new(&case, backend, &seed_parcels(&case))?,
                Some(c) => {
                    let mut state = c.header.solver;
                    state.params = resumed_params(params, &state.params);
                    let h = &c.header;
                    Solver::resume(&case, backend, &c.parcels, &c.fields, &state, &h.statistics)?
                }
            };
            runners.push(Runner {
                solver,
                variant: v.name.clone(),
                backend: name,
                start: 0.0,
                dts: Vec::new(),
                wall: 0.0,
                limits: [0; 7],
                peak: 0.0,
                pressure_iterations: 0,
                packing_iterations: 0,
                packing_repeats: 0,
                projection_iterations: 0,
                host_syncs: 0,
            });
        }
    }
    for r in runners.iter_mut() {
        progress(&format!(
            "warming up {} on {} to t = {warmup_time} s",
            r.variant, r.backend
        ));
        r.advance_to(warmup_time, false)?;
        r.start = r.solver.time;
    }
    let rounds = b.rounds.max(1);
    for k in 1..=rounds {
        let t = warmup_time + time * k as f64 / rounds as f64;
        progress(&format!("round {k} of {rounds}: every run to t = {t:.4} s"));
        for r in runners.iter_mut() {
            r.advance_to(t, true)?;
        }
    }
    Ok(runners
        .into_iter()
        .map(|mut r| {
            let min_dt = r.dts.iter().cloned().fold(f64::MAX, f64::min);
            TimestepResult {
                variant: r.variant,
                backend: r.backend,
                steps: r.dts.len(),
                window_start: r.start,
                simulated: r.solver.time - r.start,
                wall: r.wall,
                median_dt: crate::bench::throughput::median(&mut r.dts),
                min_dt,
                limits: r.limits,
                peak_solids_fraction: r.peak,
                pressure_iterations: r.pressure_iterations,
                packing_iterations: r.packing_iterations,
                packing_repeats: r.packing_repeats,
                projection_iterations: r.projection_iterations,
                host_syncs: r.host_syncs,
            }
        })
        .collect())
}

/// The table of results, with each variant's wall time per simulated second against the first
/// variant's on the same backend.
pub fn timestep_table(results: &[TimestepResult]) -> String {
    let mut s = String::from(
        "| variant | backend | steps | median Δt (s) | min Δt (s) | steps per simulated s | wall s per simulated s | vs first variant | peak εp | Δt set by (steps) | pressure CG iterations per step | packing CG iterations per step | packing repeats | projection CG iterations per step | host synchronizations per step |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in results {
        let first = results
            .iter()
            .find(|f| f.backend == r.backend)
            .map(|f| f.wall_per_simulated_second())
            .unwrap_or(f64::NAN);
        let limits: Vec<String> = DtLimit::ALL
            .iter()
            .zip(r.limits.iter())
            .filter(|(_, n)| **n > 0)
            .map(|(l, n)| format!("{} {n}", l.as_str()))
            .collect();
        s.push_str(&format!(
            "| {} | {} | {} | {:.3e} | {:.3e} | {:.0} | {:.1} | {:.2} | {:.4} | {} | {:.2} | {:.2} | {} | {:.1} | {:.2} |\n",
            r.variant,
            r.backend,
            r.steps,
            r.median_dt,
            r.min_dt,
            r.steps_per_simulated_second(),
            r.wall_per_simulated_second(),
            r.wall_per_simulated_second() / first,
            r.peak_solids_fraction,
            limits.join(", "),
            r.per_step(r.pressure_iterations),
            r.per_step(r.packing_iterations),
            r.packing_repeats,
            r.per_step(r.projection_iterations),
            r.per_step(r.host_syncs),
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn variants_parse_name_and_overrides() {
        let v =
            Variant::parse("before=numerics.packing=explicit,model.free_path_limit=false").unwrap();
        assert_eq!(v.name, "before");
        assert_eq!(
            v.sets,
            vec!["numerics.packing=explicit", "model.free_path_limit=false"]
        );
        let v = Variant::parse("shipped").unwrap();
        assert!(v.sets.is_empty());
        assert!(Variant::parse("=a=b").is_err());
    }
}
