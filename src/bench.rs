//! `fluidbed bench throughput`: median wall time per step and parcel-steps per second on a case,
//! after warm-up steps (the first steps also settle the bed onto the limiter).

use crate::backend::Backend;
use crate::case::Case;
use crate::init::seed_parcels;
use crate::solver::Solver;
use std::time::Instant;

/// Timing of one backend on one case.
#[derive(Clone, Debug)]
pub struct Throughput {
    pub backend: String,
    pub parcels: usize,
    pub cells: usize,
    pub steps_timed: usize,
    /// Median wall time of one step (s).
    pub median_step: f64,
    pub min_step: f64,
    pub max_step: f64,
    /// Median CG iterations per step.
    pub median_cg_iterations: f64,
}

impl Throughput {
    pub fn parcel_steps_per_second(&self) -> f64 {
        self.parcels as f64 / self.median_step
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Run `warmup` untimed steps, then time `steps` steps one by one.
pub fn throughput<B: Backend>(case: &Case, backend: B, warmup: usize, steps: usize) -> Throughput {
    let parcels = seed_parcels(case);
    let name = backend.name();
    let mut s = Solver::new(case, backend, &parcels);
    for _ in 0..warmup {
        s.step();
    }
    let mut times = Vec::with_capacity(steps);
    let mut cg = Vec::with_capacity(steps);
    for _ in 0..steps {
        let t = Instant::now();
        let r = s.step();
        times.push(t.elapsed().as_secs_f64());
        cg.push(r.cg.iterations as f64);
    }
    let min_step = times.iter().cloned().fold(f64::MAX, f64::min);
    let max_step = times.iter().cloned().fold(0.0, f64::max);
    Throughput {
        backend: name,
        parcels: case.bed.parcels,
        cells: case.domain.nx * case.domain.ny,
        steps_timed: steps,
        median_step: median(&mut times),
        min_step,
        max_step,
        median_cg_iterations: median(&mut cg),
    }
}
