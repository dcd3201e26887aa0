//! The time step of SPEC §3.3, written once against [`Backend`], and the adaptive Δt.

use crate::backend::Backend;
use crate::grid::Grid;
use crate::numerics::{CgLimits, StepNumerics};
use crate::params::{Params, PROJECTION_OPERATOR_PARCELS};
use crate::physics::packing::{projection_floor, PROJECTION_MAX_ITERATIONS, PROJECTION_TOLERANCE};
use crate::state::{CgReport, DtLimit, Fields, Parcels, Statistics, StepStats};
use crate::Result;
use serde::{Deserialize, Serialize};

/// How far past εmax the parcels may leave a cell after the packing correction before it is
/// repeated within the step: a quarter of the bound every output is held to
/// (`params::PACKING_TOLERANCE`).
pub const PACKING_OVERSHOOT: f32 = 0.005;

/// A CG of the case's iteration cap and check interval, to `tolerance`.
fn cg_limits(n: &StepNumerics, tolerance: f64) -> CgLimits {
    CgLimits {
        tolerance: tolerance as f32,
        max_iterations: n.cg_max_iterations as u32,
        check_interval: n.cg_check_interval as u32,
    }
}

/// The projection's CG (its tolerance and cap are the physics', not the case's).
fn projection_limits(check_interval: u32) -> CgLimits {
    CgLimits {
        tolerance: PROJECTION_TOLERANCE,
        max_iterations: PROJECTION_MAX_ITERATIONS as u32,
        check_interval,
    }
}

/// What one step did.
#[derive(Clone, Copy, Debug, Default)]
pub struct StepReport {
    pub dt: f32,
    /// The bound that set `dt`.
    pub dt_limit: DtLimit,
    pub cg: CgReport,
    /// The packing solve (zero iterations where it did not run); with repeats, the iterations
    /// of every solve of the step and the last one's residual.
    pub packing: CgReport,
    /// Packing corrections repeated in this step (`PACKING_OVERSHOOT`).
    pub packing_repeats: u32,
    /// The velocity projection's solve (zero iterations where it did not run or had nothing
    /// to push apart).
    pub projection: CgReport,
    pub stats: StepStats,
}

/// What the solver runs with besides the backend and the state: the uniform block it starts
/// from, the numerics it reads each step and the inflow's ramps. `crate::io::case` maps a case
/// onto it (`From<&Case>`), so the step knows no case format.
#[derive(Clone, Debug)]
pub struct SolverSettings {
    /// The uniform block at the start (Δt = dt_max, the inflow unramped).
    pub params: Params,
    pub numerics: StepNumerics,
    /// The background's ramp time, the jet's opening time and its ramp time (s).
    pub inflow_ramp_time: f64,
    pub jet_start_time: f64,
    pub jet_ramp_time: f64,
}

/// The solver's own state (`Solver` fields that are not the backend's buffers): what a
/// checkpoint (`crate::io::checkpoint`) keeps of it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SolverState {
    pub time: f64,
    pub steps: u64,
    pub parcels_removed: u64,
    pub cg_iterations_total: u64,
    /// Reductions of the last step (they bound the next Δt).
    pub last: StepStats,
    /// The uniform block as the last step left it (Δt, the previous Δt, the ramped inflow).
    pub params: Params,
}

/// Drives a backend through time.
pub struct Solver<B: Backend> {
    pub backend: B,
    pub params: Params,
    pub numerics: StepNumerics,
    /// Simulated time (s).
    pub time: f64,
    pub steps: u64,
    /// Parcels removed through the outlet since the start.
    pub parcels_removed: u64,
    /// Stats of the last step (they set the next Δt).
    pub last: StepStats,
    pub cg_iterations_total: u64,
    /// Inflow velocities before the ramp (m/s).
    inlet_velocity: f32,
    jet_velocity: f32,
    /// The background's ramp time, the jet's opening time and its ramp time (s).
    inflow_ramp_time: f64,
    jet_start_time: f64,
    jet_ramp_time: f64,
}

impl<B: Backend> Solver<B> {
    /// Upload the initial state and prime the parcel drag and the lagged εp so the first step
    /// sees a consistent state: scatter, gather with Δt = 0 (evaluates β/εp without moving
    /// anything), scatter again (εp_prev = εp).
    /// `settings` is a [`SolverSettings`] or anything that maps onto one (a `&Case`).
    pub fn new(
        settings: impl Into<SolverSettings>,
        mut backend: B,
        parcels: &Parcels,
    ) -> Result<Self> {
        let settings = settings.into();
        let params = settings.params;
        let fields = Fields::new(&params.grid());
        backend.upload(parcels, &fields)?;
        let mut prime = params;
        prime.dt = 0.0;
        backend.set_params(&prime)?;
        backend.scatter();
        backend.gather_advect();
        if params.packing_projection != 0 {
            // At Δt = 0 it has nothing to push apart; it only completes pass 6.
            backend.projection_pass(projection_limits(1), true)?;
            backend.projection_move();
        }
        backend.scatter();
        let mut last = backend.step_stats()?;
        last.max_parcel_speed = 0.0;
        Ok(Solver {
            backend,
            params,
            numerics: settings.numerics,
            time: 0.0,
            steps: 0,
            parcels_removed: 0,
            last,
            cg_iterations_total: 0,
            inlet_velocity: params.inlet_velocity,
            jet_velocity: params.jet_velocity,
            inflow_ramp_time: settings.inflow_ramp_time,
            jet_start_time: settings.jet_start_time,
            jet_ramp_time: settings.jet_ramp_time,
        })
    }

    /// Continue from a checkpointed state (`crate::io::checkpoint`): the state is uploaded as it
    /// was, without the start-up priming, so the next step is the one the interrupted run would
    /// have taken.
    pub fn resume(
        settings: impl Into<SolverSettings>,
        mut backend: B,
        parcels: &Parcels,
        fields: &Fields,
        state: &SolverState,
        statistics: &Statistics,
    ) -> Result<Self> {
        let settings = settings.into();
        let start = settings.params;
        let params = state.params;
        if (params.nx, params.ny, params.n_parcels) != (start.nx, start.ny, start.n_parcels) {
            return Err(crate::Error::Input(format!(
                "the checkpoint holds {} x {} cells and {} parcels, the case {} x {} and {}",
                params.nx, params.ny, params.n_parcels, start.nx, start.ny, start.n_parcels
            )));
        }
        backend.upload(parcels, fields)?;
        backend.set_params(&params)?;
        backend.set_statistics(statistics)?;
        Ok(Solver {
            backend,
            params,
            numerics: settings.numerics,
            time: state.time,
            steps: state.steps,
            parcels_removed: state.parcels_removed,
            last: state.last,
            cg_iterations_total: state.cg_iterations_total,
            inlet_velocity: start.inlet_velocity,
            jet_velocity: start.jet_velocity,
            inflow_ramp_time: settings.inflow_ramp_time,
            jet_start_time: settings.jet_start_time,
            jet_ramp_time: settings.jet_ramp_time,
        })
    }

    /// What a checkpoint keeps of the solver.
    pub fn state(&self) -> SolverState {
        SolverState {
            time: self.time,
            steps: self.steps,
            parcels_removed: self.parcels_removed,
            cg_iterations_total: self.cg_iterations_total,
            last: self.last,
            params: self.params,
        }
    }

    /// Δt for this step: the largest allowed by dt_max, the gas and parcel Courant numbers (from
    /// the last step), and, from this step's stress pass, the stress-wave Courant number, the
    /// explicit solids-viscosity limit (`viscous_number`) and the packing-approach limit; at
    /// most 20 % growth.
    pub fn step_dt(&self, stress: &StepStats) -> (f32, DtLimit) {
        let n = &self.numerics;
        let h = self.params.dx.min(self.params.dy) as f64;
        let mut s = self.last;
        s.max_stress_wave_speed = stress.max_stress_wave_speed;
        s.max_solids_viscosity = stress.max_solids_viscosity;
        s.max_packing_rate = stress.max_packing_rate;
        let implicit = self.params.packing_implicit != 0;
        let mut dt = n.dt_max;
        let mut limit = DtLimit::DtMax;
        // The smallest bound wins; on a tie the earlier one is named.
        let mut apply = |bound: f64, which: DtLimit| {
            if bound < dt {
                dt = bound;
                limit = which;
            }
        };
        // The implicit correction bounds packing itself; the approach limit is for explicit runs.
        if s.max_packing_rate > 0.0 && !implicit {
            apply(
                n.cfl_stress / s.max_packing_rate as f64,
                DtLimit::PackingApproach,
            );
        }
        let courant = |cfl: f64, speed: f32| {
            if speed > 0.0 {
                cfl * h / speed as f64
            } else {
                f64::INFINITY
            }
        };
        apply(courant(n.cfl_gas, s.max_gas_speed), DtLimit::GasCourant);
        apply(
            courant(n.cfl_parcel, s.max_parcel_speed),
            DtLimit::ParcelCourant,
        );
        apply(
            courant(n.cfl_stress, s.max_stress_wave_speed),
            DtLimit::StressWave,
        );
        apply(
            crate::numerics::viscous_step_bound(n.viscous_number, h, s.max_solids_viscosity as f64),
            DtLimit::SolidsViscosity,
        );
        if self.steps > 0 {
            apply(1.2 * self.params.dt as f64, DtLimit::Growth);
        }
        (dt as f32, limit)
    }

    /// The packing correction's solve (pass 1b) with the case's tolerances.
    fn packing_solve(&mut self) -> Result<CgReport> {
        let n = &self.numerics;
        self.backend
            .packing_correction(cg_limits(n, n.packing_tolerance), n.cg_preconditioner)
    }

    /// One step n → n+1.
    pub fn step(&mut self) -> Result<StepReport> {
        let every = self.numerics.sort_interval as u64;
        if every > 0 && self.steps.is_multiple_of(every) {
            self.backend.sort_parcels();
        }
        self.backend.scatter();
        // With the face projection the correction still runs, on positions only (below):
        // without it the projection's pull-back of the scatter's noise kept a bed at rest
        // moving (docs/decisions/0020). The parcel operator holds εmax alone (0022).
        let correction = self.params.packing_implicit != 0
            && !(self.params.packing_projection != 0
                && self.params.projection_operator == PROJECTION_OPERATOR_PARCELS);
        let packing = if correction {
            let r = self.packing_solve()?;
            // Zero iterations: εp already solves the system to the tolerance (no cell stiff
            // enough to need a correction), so nothing moves.
            if r.iterations > 0 || !self.backend.skips().second_scatter {
                self.backend.packing_move();
            }
            r
        } else {
            CgReport::default()
        };
        self.backend.stress();
        let mut stress = self.backend.stress_stats()?;
        // One correction is a linearised solve: where the re-scattered parcels still leave a
        // cell more than PACKING_OVERSHOOT past εmax, correct again from that state with the
        // same Δt (a fixed-point iteration on the nonlinear εp of the moved parcels).
        let mut packing = packing;
        let mut packing_repeats = 0;
        let repeats = if correction {
            self.numerics.packing_repeats
        } else {
            0
        };
        for _ in 0..repeats {
            if stress.max_solids_fraction <= self.params.packing_limit + PACKING_OVERSHOOT {
                break;
            }
            let r = self.packing_solve()?;
            if r.iterations == 0 {
                break;
            }
            // A repeat refines where the parcels go; how much of its u_c they keep as velocity
            // is the case's (each added in full can kick a parcel past the Courant speed).
            let weight = self.numerics.packing_repeat_velocity as f32;
            if self.params.packing_velocity_weight != weight {
                self.params.packing_velocity_weight = weight;
                self.backend.set_params(&self.params)?;
            }
            self.backend.packing_move();
            self.backend.stress();
            stress = self.backend.stress_stats()?;
            packing.iterations += r.iterations;
            packing.relative_residual = r.relative_residual;
            packing.converged &= r.converged;
            packing_repeats += 1;
        }
        // The next step's first correction keeps all of its u_c (the upload below carries it),
        // none with the projection: its velocities are already non-compressive at εmax, so the
        // correction fixes positions only.
        self.params.packing_velocity_weight = if self.params.packing_projection != 0 {
            0.0
        } else {
            1.0
        };
        let (dt, dt_limit) = self.step_dt(&stress);
        self.params.dt_prev = if self.steps == 0 { dt } else { self.params.dt };
        self.params.dt = dt;
        let h = self.params.dx.min(self.params.dy);
        let courant_accel = self.numerics.cfl_parcel as f32 * h / (dt * dt);
        self.params.max_stress_accel = if self.params.packing_implicit != 0 {
            courant_accel
        } else {
            (self.numerics.max_stress_acceleration as f32).min(courant_accel)
        };
        // The inflow at the end of the step; the velocities are reset from the case because a
        // checkpoint written before the ramp shares existed holds ramped ones.
        (self.params.background_ramp, self.params.jet_ramp) = crate::params::inflow_ramps(
            self.time + dt as f64,
            self.inflow_ramp_time,
            self.jet_start_time,
            self.jet_ramp_time,
        );
        self.params.inlet_velocity = self.inlet_velocity;
        self.params.jet_velocity = self.jet_velocity;
        self.backend.set_params(&self.params)?;
        self.backend.gas_predictor();
        self.backend.pressure_assemble();
        let n = &self.numerics;
        let cg = self
            .backend
            .pressure_solve(cg_limits(n, n.cg_tolerance), n.cg_preconditioner)?;
        self.backend.correct();
        self.backend.gather_advect();
        let projection = if self.params.packing_projection != 0 {
            self.packing_projection()?
        } else {
            CgReport::default()
        };
        let stats = self.backend.step_stats()?;

        self.last = stats;
        self.time += dt as f64;
        self.steps += 1;
        self.parcels_removed += stats.parcels_removed as u64;
        self.cg_iterations_total += cg.iterations as u64;
        Ok(StepReport {
            dt,
            dt_limit,
            cg,
            packing,
            packing_repeats,
            projection,
            stats,
        })
    }

    /// Pass 6b: the projection's passes (the first removes every excess past its floor; a
    /// later one runs while a cell is still more than `PROJECTION_REPEAT_EXCESS` past εmax, up
    /// to `numerics.packing_projection_passes`), then the move. The passes' summed report.
    fn packing_projection(&mut self) -> Result<CgReport> {
        let passes = self.numerics.packing_projection_passes.max(1) as u32;
        let check_interval = self.numerics.cg_check_interval as u32;
        let mut report = CgReport {
            converged: true,
            ..Default::default()
        };
        for pass in 0..passes {
            let floor = projection_floor(self.params.solids_decode, pass);
            if self.params.projection_floor != floor {
                self.params.projection_floor = floor;
                self.backend.set_params(&self.params)?;
            }
            let r = self
                .backend
                .projection_pass(projection_limits(check_interval), pass == 0)?;
            report.iterations += r.iterations;
            report.relative_residual = r.relative_residual;
            report.converged &= r.converged;
            if r.iterations == 0 {
                break;
            }
        }
        self.backend.projection_move();
        Ok(report)
    }

    pub fn download(&mut self, parcels: &mut Parcels, fields: &mut Fields) -> Result<()> {
        self.backend.download(parcels, fields)
    }
}

/// The grid a case asks for. `crate::io::case` maps a case onto it (`From<&Case> for Grid`); the
/// name stays here for the callers that knew it before the step stopped reading cases.
pub fn case_grid<'a, C>(case: &'a C) -> Grid
where
    &'a C: Into<Grid>,
{
    case.into()
}
