//! The `Backend` trait: one method per pass of the time step (SPEC §3.3). The algorithm in
//! `solver.rs` is written once against it; `cpu` and `gpu` implement the passes over the same
//! buffers (`state.rs`) in the same order. Recording a pass cannot fail; the methods that move
//! data between host and device (or wait for it) return [`Result`].

use crate::numerics::{CgLimits, Preconditioner};
use crate::params::Params;
use crate::state::{CgReport, Fields, Parcels, Statistics, StepStats};
use crate::Result;

/// Work a step may leave out because it is known to change nothing the model uses (issue 13;
/// docs/architecture.md "What is skipped"). Each is on by default; off means the full work is
/// done, so a benchmark can time each one with and without.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Skips {
    /// The stress pass only in the rows up to the solids (`stress_rows_bound`).
    pub stress_rows: bool,
    /// No Θ, closures or viscosities a model does not use (`mppic`), no viscous terms
    /// (`ktgf-pressure`). Off: every model computes what `ktgf-stress` does, and keeps only its
    /// own terms (the rest goes to fields it does not read, or nowhere on the CPU).
    pub model_terms: bool,
    /// No packing move and second scatter when the packing solve took no iteration.
    pub second_scatter: bool,
    /// GPU: `gather_prepare` only in the rows a parcel's CIC stencil can touch.
    pub interpolation_rows: bool,
}

impl Skips {
    pub const ALL: Skips = Skips {
        stress_rows: true,
        model_terms: true,
        second_scatter: true,
        interpolation_rows: true,
    };
    pub const NONE: Skips = Skips {
        stress_rows: false,
        model_terms: false,
        second_scatter: false,
        interpolation_rows: false,
    };
    /// The names `--skip-both` takes, each with the skips that leave only it off.
    pub const NAMES: [&'static str; 4] = [
        "stress-rows",
        "model-terms",
        "second-scatter",
        "interpolation-rows",
    ];
    /// All on but the named one (`None` for an unknown name).
    pub fn all_but(name: &str) -> Option<Skips> {
        let mut s = Skips::ALL;
        match name {
            "stress-rows" => s.stress_rows = false,
            "model-terms" => s.model_terms = false,
            "second-scatter" => s.second_scatter = false,
            "interpolation-rows" => s.interpolation_rows = false,
            _ => return None,
        }
        Some(s)
    }
}

impl Default for Skips {
    fn default() -> Self {
        Skips::ALL
    }
}

/// A pass's dispatches since the last count: the bytes of storage they bind (what the pass
/// moves if each streams its buffers once) and how many there were (each one a launch, and on
/// most devices a barrier, whatever its size).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PassTraffic {
    pub bytes: u64,
    pub dispatches: u64,
}

impl std::ops::AddAssign for PassTraffic {
    fn add_assign(&mut self, other: PassTraffic) {
        self.bytes += other.bytes;
        self.dispatches += other.dispatches;
    }
}

impl std::ops::Sub for PassTraffic {
    type Output = PassTraffic;
    fn sub(self, earlier: PassTraffic) -> PassTraffic {
        PassTraffic {
            bytes: self.bytes - earlier.bytes,
            dispatches: self.dispatches - earlier.dispatches,
        }
    }
}

pub trait Backend {
    /// Human-readable backend and adapter name.
    fn name(&self) -> String;
    /// Upload the uniform parameters (once per step: Δt changes).
    fn set_params(&mut self, params: &Params) -> Result<()>;
    /// Replace the whole state.
    fn upload(&mut self, parcels: &Parcels, fields: &Fields) -> Result<()>;
    /// Read the whole state back (output and tests only; never inside the time loop).
    fn download(&mut self, parcels: &mut Parcels, fields: &mut Fields) -> Result<()>;
    /// Read the grid fields back, not the parcels (the stress budget at a statistics sample).
    fn download_fields(&mut self, fields: &mut Fields) -> Result<()> {
        self.download(&mut Parcels::default(), fields)
    }

    /// Reorder the parcels by the cell of their CIC base node (dead parcels last). Changes no
    /// result (sums are integers, parcels independent), only memory order.
    fn sort_parcels(&mut self);
    /// 1. Parcels → fixed-point sums of εp, εp v, β, β v; decoded into cell fields.
    fn scatter(&mut self);
    /// 2. εg, the model's solid stress (Θ, p_p, μp, λp for KTGF) and its divergence at faces.
    fn stress(&mut self);
    /// The reductions gathered so far in this step (after `stress`: max εp, stress wave speed,
    /// solids viscosity, packing rate), which set this step's Δt.
    fn stress_stats(&mut self) -> Result<StepStats>;
    /// 3. Gas momentum predictor u* with implicit drag; pressure-equation face coefficients.
    fn gas_predictor(&mut self);
    /// 4a. Right-hand side and diagonal of the pressure equation.
    fn pressure_assemble(&mut self);
    /// 4b. Preconditioned CG for the pressure (multigrid V-cycle or Jacobi), warm-started from the
    /// last pressure.
    fn pressure_solve(
        &mut self,
        limits: CgLimits,
        preconditioner: Preconditioner,
    ) -> Result<CgReport>;
    /// 5. Correct the face velocities with the new pressure gradient.
    fn correct(&mut self);
    /// 1b. Implicit packing correction (`numerics.packing = "implicit"`), after the scatter:
    /// assemble the packing system from εp (with the last step's Δt) and solve it with the
    /// pressure's CG, into `packing_fraction`.
    fn packing_correction(
        &mut self,
        limits: CgLimits,
        preconditioner: Preconditioner,
    ) -> Result<CgReport>;
    /// 1c. The correction velocity at faces from the solve, every parcel moved by it, and the
    /// moved parcels scattered again (pass 1; one pass over the parcels on the GPU).
    fn packing_move(&mut self);
    /// 6. Gather ug, ∇p, a_int to parcels; implicit drag; move; walls; outlet.
    ///
    /// With the projection (`Params::packing_projection`) only the velocities: it moves them.
    fn gather_advect(&mut self);
    /// 6b. With `Params::packing_projection`, after `gather_advect`: one pass of the velocity
    /// projection at εmax (after the first, the last pass's push added to the velocities; then
    /// εp* of the move, the excess past `Params::projection_floor`, the solve with the pressure's
    /// CG, multigrid, from what φ holds, on the `projection_*` fields, and w = −∇φ per face).
    fn projection_pass(&mut self, limits: CgLimits, first: bool) -> Result<CgReport>;
    /// 6c. After the last pass: every parcel moved with its velocity plus w, as `gather_advect`
    /// moves it without the projection.
    fn projection_move(&mut self);
    /// Reductions of the step just taken (resets them for the next).
    fn step_stats(&mut self) -> Result<StepStats>;

    /// Add one statistics sample of the current state to the running sums (the `Fields`
    /// `*_sum`/`*_count` members and [`Statistics`]), with this bubble threshold (solids
    /// fraction). Nothing is read back.
    fn sample_statistics(&mut self, threshold: f32) -> Result<()>;
    /// The scalar statistics so far (the per-cell sums come with `download`).
    fn statistics(&mut self) -> Result<Statistics>;
    /// Replace the scalar statistics (a restart; the sums come with `upload`).
    fn set_statistics(&mut self, statistics: &Statistics) -> Result<()>;
    /// The cell solids fraction alone (a small readback, for bubble tracking).
    fn solids_fraction(&mut self) -> Result<Vec<f32>>;

    /// Which work that is known to change nothing to skip (all by default, [`Skips`]). Turned
    /// off only to measure what a skip saves (`fluidbed bench throughput --skip-both NAME`) and
    /// to test what it changes (`tests/skips.rs`).
    fn set_skips(&mut self, _skips: Skips) {}
    /// The skips in force (the solver reads [`Skips::second_scatter`]).
    fn skips(&self) -> Skips {
        Skips::ALL
    }

    /// Start measuring the time of every pass (benchmarks). `Err` says why it cannot.
    fn enable_profiling(&mut self) -> Result<()> {
        Err(crate::Error::Input(format!(
            "{} cannot time its passes",
            self.name()
        )))
    }
    /// Seconds spent in each pass since the last call, by pass name (empty without profiling).
    fn take_pass_times(&mut self) -> Result<Vec<(&'static str, f64)>> {
        Ok(Vec::new())
    }
    /// What the dispatches of each pass bound and how many there were since the last call, by
    /// pass name (`bench throughput`'s traffic table; empty where a backend does not count).
    fn take_pass_traffic(&mut self) -> Vec<(&'static str, PassTraffic)> {
        Vec::new()
    }
    /// Host synchronizations since the backend was made: readbacks that wait for the device
    /// to finish what was submitted (none on the CPU). A benchmark counts them per step.
    fn host_syncs(&self) -> u64 {
        0
    }
}

/// A boxed backend is a backend, so the CLI can choose one at run time (`Box<dyn Backend>`).
impl<B: Backend + ?Sized> Backend for Box<B> {
    fn name(&self) -> String {
        (**self).name()
    }
    fn set_params(&mut self, params: &Params) -> Result<()> {
        (**self).set_params(params)
    }
    fn upload(&mut self, parcels: &Parcels, fields: &Fields) -> Result<()> {
        (**self).upload(parcels, fields)
    }
    fn download(&mut self, parcels: &mut Parcels, fields: &mut Fields) -> Result<()> {
        (**self).download(parcels, fields)
    }
    fn download_fields(&mut self, fields: &mut Fields) -> Result<()> {
        (**self).download_fields(fields)
    }
    fn sort_parcels(&mut self) {
        (**self).sort_parcels()
    }
    fn scatter(&mut self) {
        (**self).scatter()
    }
    fn stress(&mut self) {
        (**self).stress()
    }
    fn stress_stats(&mut self) -> Result<StepStats> {
        (**self).stress_stats()
    }
    fn gas_predictor(&mut self) {
        (**self).gas_predictor()
    }
    fn pressure_assemble(&mut self) {
        (**self).pressure_assemble()
    }
    fn pressure_solve(
        &mut self,
        limits: CgLimits,
        preconditioner: Preconditioner,
    ) -> Result<CgReport> {
        (**self).pressure_solve(limits, preconditioner)
    }
    fn correct(&mut self) {
        (**self).correct()
    }
    fn packing_correction(
        &mut self,
        limits: CgLimits,
        preconditioner: Preconditioner,
    ) -> Result<CgReport> {
        (**self).packing_correction(limits, preconditioner)
    }
    fn packing_move(&mut self) {
        (**self).packing_move()
    }
    fn gather_advect(&mut self) {
        (**self).gather_advect()
    }
    fn projection_pass(&mut self, limits: CgLimits, first: bool) -> Result<CgReport> {
        (**self).projection_pass(limits, first)
    }
    fn projection_move(&mut self) {
        (**self).projection_move()
    }
    fn step_stats(&mut self) -> Result<StepStats> {
        (**self).step_stats()
    }
    fn sample_statistics(&mut self, threshold: f32) -> Result<()> {
        (**self).sample_statistics(threshold)
    }
    fn statistics(&mut self) -> Result<Statistics> {
        (**self).statistics()
    }
    fn set_statistics(&mut self, statistics: &Statistics) -> Result<()> {
        (**self).set_statistics(statistics)
    }
    fn solids_fraction(&mut self) -> Result<Vec<f32>> {
        (**self).solids_fraction()
    }
    fn set_skips(&mut self, skips: Skips) {
        (**self).set_skips(skips)
    }
    fn skips(&self) -> Skips {
        (**self).skips()
    }
    fn enable_profiling(&mut self) -> Result<()> {
        (**self).enable_profiling()
    }
    fn take_pass_times(&mut self) -> Result<Vec<(&'static str, f64)>> {
        (**self).take_pass_times()
    }
    fn take_pass_traffic(&mut self) -> Vec<(&'static str, PassTraffic)> {
        (**self).take_pass_traffic()
    }
    fn host_syncs(&self) -> u64 {
        (**self).host_syncs()
    }
}
