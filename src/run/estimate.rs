//! `fluidbed check`'s wall-time estimate: the case is started on the backend a run would use,
//! a few steps are taken untimed (pipelines warm, the first Δt growth), a few more are timed,
//! and the run's wall time is the start-up plus the median step time times the steps the end
//! time needs at the timed steps' mean Δt. Δt changes as the bed bubbles (the gas Courant number
//! follows the bubbles' gas), so this is an estimate, and it says so.

use super::{create_backend, BackendChoice};
use crate::init::seed_parcels;
use crate::io::case::Case;
use crate::params::Params;
use crate::solver::{case_grid, Solver};
use crate::Result;
use std::time::Instant;

/// Steps taken untimed before the timed ones, and timed steps, by default.
pub const WARMUP_STEPS: usize = 3;
pub const TIMED_STEPS: usize = 10;

/// What the timed steps give (SI: seconds).
#[derive(Clone, Debug, PartialEq)]
pub struct StepProjection {
    /// The median wall time of one timed step (s).
    pub median_step_seconds: f64,
    /// The mean Δt of the timed steps (s): their simulated time over their count.
    pub mean_dt: f64,
    /// Steps to cover `duration` at `mean_dt`.
    pub steps: f64,
    /// `steps` × `median_step_seconds` (s).
    pub step_seconds: f64,
}

/// Project the timed steps onto a run of `duration` simulated seconds: the median of
/// `step_seconds` (robust to one step slowed by the machine) times `duration / mean Δt`.
/// None without a step or with a Δt that is not positive.
pub fn project_steps(step_seconds: &[f64], dts: &[f64], duration: f64) -> Option<StepProjection> {
    if step_seconds.is_empty() || dts.is_empty() {
        return None;
    }
    let mut sorted = step_seconds.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    let median = if n % 2 == 1 {
        sorted[n / 2]
    } else {
        0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
    };
    let mean_dt = dts.iter().sum::<f64>() / dts.len() as f64;
    if mean_dt.is_nan() || mean_dt <= 0.0 {
        return None;
    }
    // The relative slack (above f32's 6e-8: Δt comes from the f32 uniform block) keeps 0.5 s
    // at 2e-4 s 2500 steps, not 2501 from the rounding.
    let steps = (duration.max(0.0) / mean_dt * (1.0 - 1e-6)).ceil();
    Some(StepProjection {
        median_step_seconds: median,
        mean_dt,
        steps,
        step_seconds: steps * median,
    })
}

/// A measured estimate of a run's wall time.
#[derive(Clone, Debug)]
pub struct WallTimeEstimate {
    /// The backend that took the steps (`Backend::name`).
    pub backend: String,
    pub warmup: usize,
    pub timed: usize,
    /// Backend creation, seeding and the solver's start-up (s): a run pays it once.
    pub startup_seconds: f64,
    pub projection: StepProjection,
    pub end_time: f64,
}

impl WallTimeEstimate {
    /// The estimated wall time of the whole run (s).
    pub fn wall_seconds(&self) -> f64 {
        self.startup_seconds + self.projection.step_seconds
    }

    /// The line `check` prints after its label.
    pub fn line(&self) -> String {
        let p = &self.projection;
        format!(
            "~{} on {}: start-up {:.1} s + {:.0} steps x {:.2} ms (the median of {} timed steps after {} warm-up; {:.0} steps at their mean dt {:.3e} s to end_time {} s); an estimate: dt changes as the bed bubbles, outputs are not counted",
            duration(self.wall_seconds()),
            self.backend,
            self.startup_seconds,
            p.steps,
            1e3 * p.median_step_seconds,
            self.timed,
            self.warmup,
            p.steps,
            p.mean_dt,
            self.end_time
        )
    }
}

/// Seconds as `0.4 s`, `42 s`, `12.5 min` or `3.2 h`.
fn duration(s: f64) -> String {
    if s < 10.0 {
        format!("{s:.1} s")
    } else if s < 120.0 {
        format!("{s:.0} s")
    } else if s < 7200.0 {
        format!("{:.1} min", s / 60.0)
    } else {
        format!("{:.1} h", s / 3600.0)
    }
}

/// Start `case` on the backend `choice` gives (as `run` would, without its notice), take
/// `warmup` untimed and `timed` timed steps, and project them onto the whole run. None when
/// `timed` is 0.
pub fn estimate_wall_time(
    case: &Case,
    choice: BackendChoice,
    warmup: usize,
    timed: usize,
) -> Result<Option<WallTimeEstimate>> {
    if timed == 0 {
        return Ok(None);
    }
    let start = Instant::now();
    let params = Params::from_case(case, &case_grid(case));
    let backend = create_backend(choice, &params, false)?;
    let name = backend.name();
    let mut solver = Solver::new(case, backend, &seed_parcels(case))?;
    let startup_seconds = start.elapsed().as_secs_f64();
    for _ in 0..warmup {
        solver.step()?;
    }
    let (mut seconds, mut dts) = (Vec::with_capacity(timed), Vec::with_capacity(timed));
    for _ in 0..timed {
        let t = Instant::now();
        // A step returns once its reductions (which set the next Δt) are on the host, so the
        // GPU's work is inside the timing.
        let r = solver.step()?;
        seconds.push(t.elapsed().as_secs_f64());
        dts.push(r.dt as f64);
    }
    let end_time = case.output.end_time;
    Ok(
        project_steps(&seconds, &dts, end_time).map(|projection| WallTimeEstimate {
            backend: name,
            warmup,
            timed,
            startup_seconds,
            projection,
            end_time,
        }),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hand values: steps of 4, 1, 3, 2 ms (median 2.5 ms) at Δt 1e-4, 2e-4, 1e-4, 2e-4 s
    /// (mean 1.5e-4 s): 0.3 s takes 2000 steps, 5 s of wall time.
    #[test]
    fn median_step_times_steps_at_the_mean_dt() {
        let p = project_steps(&[4e-3, 1e-3, 3e-3, 2e-3], &[1e-4, 2e-4, 1e-4, 2e-4], 0.3).unwrap();
        assert!((p.median_step_seconds - 2.5e-3).abs() < 1e-15, "{p:?}");
        assert!((p.mean_dt - 1.5e-4).abs() < 1e-18, "{p:?}");
        assert_eq!(p.steps, 2000.0);
        // 0.5 s at 2e-4 s is 2500 steps, though 0.5 / 2e-4 rounds to a little above 2500.
        assert_eq!(project_steps(&[1.0], &[2e-4], 0.5).unwrap().steps, 2500.0);
        assert!((p.step_seconds - 5.0).abs() < 1e-12, "{p:?}");
        // An odd count takes the middle step: one slow step (a loaded machine) does not count.
        let odd = project_steps(&[1e-3, 9.0, 2e-3], &[1e-4; 3], 0.01).unwrap();
        assert_eq!((odd.median_step_seconds, odd.steps), (2e-3, 100.0));
        assert!(project_steps(&[], &[], 1.0).is_none());
        assert!(project_steps(&[1e-3], &[0.0], 1.0).is_none());
    }

    #[test]
    fn the_line_says_estimate_and_names_the_backend() {
        let e = WallTimeEstimate {
            backend: "cpu".into(),
            warmup: 3,
            timed: 10,
            startup_seconds: 0.4,
            projection: project_steps(&[0.01; 10], &[1e-4; 10], 1.0).unwrap(),
            end_time: 1.0,
        };
        // 0.4 s + 10 000 steps x 10 ms = 100.4 s.
        assert!((e.wall_seconds() - 100.4).abs() < 1e-9);
        let line = e.line();
        assert!(
            line.starts_with("~100 s on cpu: start-up 0.4 s + 10000 steps x 10.00 ms"),
            "{line}"
        );
        assert!(line.contains("estimate") && line.contains("dt changes as the bed bubbles"));
        assert_eq!(duration(600.0), "10.0 min");
        assert_eq!(duration(0.42), "0.4 s");
        assert_eq!(duration(9000.0), "2.5 h");
    }
}
