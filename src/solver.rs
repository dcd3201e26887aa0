//! The time step of SPEC §3.3, written once against [`Backend`], and the adaptive Δt.

use crate::backend::Backend;
use crate::case::{Case, Numerics};
use crate::params::Params;
use crate::state::{CgReport, Fields, Parcels, StepStats};

/// What one step did.
#[derive(Clone, Copy, Debug, Default)]
pub struct StepReport {
    pub dt: f32,
    pub cg: CgReport,
    pub stats: StepStats,
}

/// Drives a backend through time.
pub struct Solver<B: Backend> {
    pub backend: B,
    pub params: Params,
    pub numerics: Numerics,
    /// Simulated time (s).
    pub time: f64,
    pub steps: u64,
    /// Parcels removed through the outlet since the start.
    pub parcels_removed: u64,
    /// Stats of the last step (they set the next Δt).
    pub last: StepStats,
    pub cg_iterations_total: u64,
}

impl<B: Backend> Solver<B> {
    /// Upload the initial state and prime the parcel drag and the lagged εp so the first step
    /// sees a consistent state: scatter, gather with Δt = 0 (evaluates β/εp without moving
    /// anything), scatter again (εp_prev = εp).
    pub fn new(case: &Case, mut backend: B, parcels: &Parcels) -> Self {
        let params = Params::from_case(case, &case_grid(case));
        let fields = Fields::new(&params.grid());
        backend.upload(parcels, &fields);
        let mut prime = params;
        prime.dt = 0.0;
        backend.set_params(&prime);
        backend.scatter();
        backend.gather_advect();
        backend.scatter();
        let mut last = backend.step_stats();
        last.max_parcel_speed = 0.0;
        Solver {
            backend,
            params,
            numerics: case.numerics.clone(),
            time: 0.0,
            steps: 0,
            parcels_removed: 0,
            last,
            cg_iterations_total: 0,
        }
    }

    /// Δt for the next step: the largest allowed by dt_max and the gas, parcel and stress-wave
    /// Courant numbers, the explicit solids-viscosity limit, and at most 20 % growth per step.
    pub fn next_dt(&self) -> f32 {
        let n = &self.numerics;
        let h = self.params.dx.min(self.params.dy) as f64;
        let s = &self.last;
        let mut dt = n.dt_max;
        let bound = |dt: f64, cfl: f64, speed: f32| if speed > 0.0 { dt.min(cfl * h / speed as f64) } else { dt };
        dt = bound(dt, n.cfl_gas, s.max_gas_speed);
        dt = bound(dt, n.cfl_parcel, s.max_parcel_speed);
        dt = bound(dt, n.cfl_stress, s.max_stress_wave_speed);
        if s.max_solids_viscosity > 0.0 {
            dt = dt.min(0.2 * h * h / s.max_solids_viscosity as f64);
        }
        if self.steps > 0 {
            dt = dt.min(1.2 * self.params.dt as f64);
        }
        dt as f32
    }

    /// One step n → n+1.
    pub fn step(&mut self) -> StepReport {
        let dt = self.next_dt();
        self.params.dt_prev = if self.steps == 0 { dt } else { self.params.dt };
        self.params.dt = dt;
        let h = self.params.dx.min(self.params.dy);
        self.params.max_stress_accel = self.numerics.cfl_parcel as f32 * h / (dt * dt);
        self.backend.set_params(&self.params);

        self.backend.scatter();
        self.backend.stress();
        self.backend.gas_predictor();
        self.backend.pressure_assemble();
        let n = &self.numerics;
        let cg = self.backend.pressure_solve(n.cg_tolerance as f32, n.cg_max_iterations as u32, n.cg_check_interval as u32);
        self.backend.correct();
        self.backend.gather_advect();
        let stats = self.backend.step_stats();

        self.last = stats;
        self.time += dt as f64;
        self.steps += 1;
        self.parcels_removed += stats.parcels_removed as u64;
        self.cg_iterations_total += cg.iterations as u64;
        StepReport { dt, cg, stats }
    }

    pub fn download(&mut self, parcels: &mut Parcels, fields: &mut Fields) {
        self.backend.download(parcels, fields);
    }
}

/// The grid a case asks for.
pub fn case_grid(case: &Case) -> crate::grid::Grid {
    let d = &case.domain;
    crate::grid::Grid::new(d.nx, d.ny, d.width as f32, d.height as f32, d.depth as f32)
}
