//! `fluidbed bench throughput`: median wall time per step and parcel-steps per second on a case,
//! after warm-up steps (pipelines compiled and warm, bed settled onto the limiter), and the split
//! of a step by pass: GPU timestamp queries on the GPU backend, host timers on the CPU backend.
//!
//! The wall-time steps run without profiling; the split comes from as many further steps with
//! profiling on, so the timestamps cannot slow the headline number.

use crate::backend::{Backend, PassTraffic};
use crate::init::seed_parcels;
use crate::io::case::Case;
use crate::solver::Solver;
use crate::Result;
use std::time::Instant;

/// The passes of SPEC §3.3 in step order (the names backends report).
pub const PASSES: [&str; 11] = [
    "sort_parcels",
    "scatter",
    "packing_correction",
    "packing_move",
    "stress",
    "gas_predictor",
    "pressure_assemble",
    "pressure_solve",
    "correct",
    "gather_advect",
    // 6b–c: the projection's passes and the move, with the guard at εmax.
    "packing_projection",
];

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
    /// Mean seconds per step in each pass (in [`PASSES`] order; empty if the backend cannot
    /// time its passes; a mean, so a pass that runs every few steps, like the sort, counts), and
    /// the mean wall time of the profiled steps.
    pub passes: Vec<(&'static str, f64)>,
    pub profiled_step: f64,
    /// How the split was measured, or why there is none.
    pub split_source: String,
    /// Each pass's dispatches and the bytes of storage they bound, means per profiled step (in
    /// [`PASSES`] order; empty where the backend does not count, `Backend::take_pass_traffic`).
    pub pass_traffic: Vec<PassMeans>,
}

/// A pass's mean traffic per step.
#[derive(Clone, Copy, Debug)]
pub struct PassMeans {
    pub pass: &'static str,
    pub bytes: f64,
    pub dispatches: f64,
}

impl Throughput {
    pub fn parcel_steps_per_second(&self) -> f64 {
        self.parcels as f64 / self.median_step
    }
}

pub fn median(v: &mut [f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Shuffle the parcel order (deterministic Fisher–Yates): the memory order of a bed that has
/// mixed for a long time, to measure what `numerics.sort_interval` buys.
pub fn shuffle(parcels: &mut crate::state::Parcels, seed: u64) {
    let mut rng = crate::init::SplitMix64(seed);
    for k in (1..parcels.len()).rev() {
        let j = (rng.next_u64() % (k as u64 + 1)) as usize;
        parcels.pos.swap(k, j);
        parcels.vel.swap(k, j);
        parcels.drag.swap(k, j);
        parcels.alive.swap(k, j);
    }
}

/// One backend under test: a solver warmed up on the case, and the step times taken so far.
pub struct Timer<B: Backend> {
    solver: Solver<B>,
    name: String,
    times: Vec<f64>,
    cg: Vec<f64>,
}

impl<B: Backend> Timer<B> {
    /// Set up the case on `backend` and run `warmup` untimed steps. `shuffled`: start from a
    /// randomly ordered parcel array.
    pub fn new(case: &Case, backend: B, warmup: usize, shuffled: bool) -> Result<Self> {
        let mut parcels = seed_parcels(case);
        if shuffled {
            shuffle(&mut parcels, 0x5EED);
        }
        let name = backend.name();
        let mut solver = Solver::new(case, backend, &parcels)?;
        for _ in 0..warmup {
            solver.step()?;
        }
        Ok(Timer {
            solver,
            name,
            times: Vec::new(),
            cg: Vec::new(),
        })
    }

    /// The name it reports under.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Report under this name instead of the backend's (e.g. two settings of one backend).
    pub fn rename(&mut self, name: String) {
        self.name = name;
    }

    /// Time `steps` more steps one by one.
    pub fn time(&mut self, steps: usize) -> Result<()> {
        for _ in 0..steps {
            let t = Instant::now();
            let r = self.solver.step()?;
            self.times.push(t.elapsed().as_secs_f64());
            self.cg.push(r.cg.iterations as f64);
        }
        Ok(())
    }

    /// Then `steps` profiled steps for the per-pass split, and the result.
    pub fn finish(mut self, steps: usize, split_source: &str) -> Result<Throughput> {
        let s = &mut self.solver;
        let min_step = self.times.iter().cloned().fold(f64::MAX, f64::min);
        let max_step = self.times.iter().cloned().fold(0.0, f64::max);
        let mut traffic = vec![PassTraffic::default(); PASSES.len()];
        let mut counted = false;
        let (passes, profiled_step, split_source) = match s.backend.enable_profiling() {
            Err(why) => (Vec::new(), f64::NAN, why.to_string()),
            Ok(()) => {
                s.backend.take_pass_times()?;
                s.backend.take_pass_traffic();
                let mut per_pass: Vec<Vec<f64>> = vec![Vec::new(); PASSES.len()];
                let mut walls = Vec::new();
                for _ in 0..steps {
                    let t = Instant::now();
                    s.step()?;
                    walls.push(t.elapsed().as_secs_f64());
                    for (label, t) in s.backend.take_pass_traffic() {
                        counted = true;
                        if let Some(k) = PASSES.iter().position(|p| *p == label) {
                            traffic[k] += t;
                        }
                    }
                    let times = s.backend.take_pass_times()?;
                    for (k, pass) in PASSES.iter().enumerate() {
                        let t = times
                            .iter()
                            .filter(|(l, _)| l == pass)
                            .map(|(_, t)| t)
                            .fold(0.0, |a, b| a + b);
                        per_pass[k].push(t);
                    }
                }
                (
                    PASSES
                        .iter()
                        .zip(per_pass.iter())
                        .map(|(p, v)| (*p, v.iter().sum::<f64>() / v.len() as f64))
                        .collect(),
                    walls.iter().sum::<f64>() / walls.len() as f64,
                    split_source.to_string(),
                )
            }
        };
        Ok(Throughput {
            backend: self.name,
            parcels: s.params.n_parcels as usize,
            cells: (s.params.nx * s.params.ny) as usize,
            steps_timed: self.times.len(),
            median_step: median(&mut self.times),
            min_step,
            max_step,
            median_cg_iterations: median(&mut self.cg),
            passes,
            profiled_step,
            split_source,
            pass_traffic: if counted {
                PASSES
                    .iter()
                    .zip(traffic)
                    .map(|(pass, t)| PassMeans {
                        pass,
                        bytes: t.bytes as f64 / steps as f64,
                        dispatches: t.dispatches as f64 / steps as f64,
                    })
                    .collect()
            } else {
                Vec::new()
            },
        })
    }
}

/// Time backends side by side: each is set up and warmed up, then the timed steps are taken in
/// `rounds` rounds that alternate between the backends, so that a change in the machine's load
/// (a shared VM's neighbours) falls on all of them alike; then each runs its profiled steps.
pub fn throughput_interleaved(
    mut timers: Vec<(Timer<Box<dyn Backend>>, &'static str)>,
    steps: usize,
    rounds: usize,
) -> Result<Vec<Throughput>> {
    let rounds = rounds.clamp(1, steps.max(1));
    for r in 0..rounds {
        // Steps of this round: `steps` spread as evenly as the rounds allow.
        let n = steps * (r + 1) / rounds - steps * r / rounds;
        for (t, _) in timers.iter_mut() {
            t.time(n)?;
        }
    }
    timers
        .into_iter()
        .map(|(t, source)| t.finish(steps, source))
        .collect()
}

/// The two Markdown tables of a benchmark: per backend, and per pass.
pub fn report_tables(results: &[Throughput]) -> String {
    let mut s = String::new();
    s.push_str("| backend | median step (ms) | min (ms) | max (ms) | parcel-steps/s | median CG iterations |\n");
    s.push_str("|---|---|---|---|---|---|\n");
    for t in results {
        s.push_str(&format!(
            "| {} | {:.2} | {:.2} | {:.2} | {:.3e} | {} |\n",
            t.backend,
            1e3 * t.median_step,
            1e3 * t.min_step,
            1e3 * t.max_step,
            t.parcel_steps_per_second(),
            t.median_cg_iterations
        ));
    }
    if results.len() == 2 && results[1].median_step > 0.0 {
        let r = results[0].median_step / results[1].median_step;
        s.push_str(&format!(
            "\nmedian step time, {} ÷ {}: {:.2} ({} is {:.2}× faster)\n",
            results[0].backend,
            results[1].backend,
            r,
            if r > 1.0 {
                &results[1].backend
            } else {
                &results[0].backend
            },
            if r > 1.0 { r } else { 1.0 / r },
        ));
    }
    s.push_str("\nper pass, mean ms per step over the profiled steps (");
    let sources: Vec<String> = results
        .iter()
        .map(|t| format!("{}: {}", t.backend, t.split_source))
        .collect();
    s.push_str(&sources.join("; "));
    s.push_str(")\n\n| pass |");
    for t in results {
        s.push_str(&format!(" {} |", t.backend));
    }
    s.push_str("\n|---|");
    for _ in results {
        s.push_str("---|");
    }
    s.push('\n');
    let cell = |t: &Throughput, k: usize| -> String {
        t.passes
            .get(k)
            .map(|(_, v)| format!("{:.3}", 1e3 * v))
            .unwrap_or_else(|| "–".into())
    };
    for (k, pass) in PASSES.iter().enumerate() {
        s.push_str(&format!("| {pass} |"));
        for t in results {
            s.push_str(&format!(" {} |", cell(t, k)));
        }
        s.push('\n');
    }
    s.push_str("| host, submits and readbacks (profiled step − Σ passes) |");
    for t in results {
        if t.passes.is_empty() {
            s.push_str(" – |");
        } else {
            let sum: f64 = t.passes.iter().map(|(_, v)| v).sum();
            s.push_str(&format!(" {:.3} |", 1e3 * (t.profiled_step - sum)));
        }
    }
    s.push_str("\n| profiled step (wall, mean) |");
    for t in results {
        if t.passes.is_empty() {
            s.push_str(" – |");
        } else {
            s.push_str(&format!(" {:.3} |", 1e3 * t.profiled_step));
        }
    }
    s.push('\n');
    s
}

/// The traffic table: per pass of each backend that counts its traffic, the dispatches and the
/// bytes bound per step, the time the bytes take at `bandwidth` (B/s, a streaming copy's), the
/// measured time against it and per dispatch; then the whole profiled step.
pub fn traffic_table(results: &[Throughput], bandwidth: f64, source: &str) -> String {
    let mut s = String::new();
    for t in results.iter().filter(|t| !t.pass_traffic.is_empty()) {
        s.push_str(&format!(
            "\nbytes moved per step, {} (each dispatch's bound storage once), against {:.1} GB/s ({source})\n\n",
            t.backend,
            bandwidth / 1e9
        ));
        s.push_str(
            "| pass | dispatches a step | MB a step | at the bandwidth (ms) | measured (ms) | measured ÷ bandwidth time | measured per dispatch (µs) |\n|---|---|---|---|---|---|---|\n",
        );
        let (mut total, mut total_dispatches) = (0.0, 0.0);
        for (k, m) in t.pass_traffic.iter().enumerate() {
            total += m.bytes;
            total_dispatches += m.dispatches;
            let at = 1e3 * m.bytes / bandwidth;
            let measured = t.passes.get(k).map_or(f64::NAN, |(_, v)| 1e3 * v);
            if m.bytes == 0.0 && measured.abs() < 1e-6 {
                continue;
            }
            s.push_str(&format!(
                "| {} | {:.1} | {:.2} | {:.3} | {:.3} | {:.1} | {:.1} |\n",
                m.pass,
                m.dispatches,
                m.bytes / 1e6,
                at,
                measured,
                measured / at,
                1e3 * measured / m.dispatches
            ));
        }
        let at = 1e3 * total / bandwidth;
        let measured = 1e3 * t.profiled_step;
        s.push_str(&format!(
            "| whole step (profiled wall) | {total_dispatches:.1} | {:.2} | {:.3} | {:.3} | {:.1} | {:.1} |\n",
            total / 1e6,
            at,
            measured,
            measured / at,
            1e3 * measured / total_dispatches
        ));
    }
    s
}

/// Peak resident memory of this process (Linux `VmHWM`, bytes), if known. For a CPU adapter such
/// as lavapipe the GPU buffers live in host memory, so this is the whole footprint.
pub fn peak_resident_bytes() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}
