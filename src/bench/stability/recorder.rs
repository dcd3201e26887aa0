//! A backend wrapper that records what the run loop does not keep: every step's Δt and every
//! parcel removed through the outlet. It changes nothing it passes on, so a recorded run is the
//! plain run bit for bit.

use crate::backend::Backend;
use crate::numerics::{CgLimits, Preconditioner};
use crate::params::Params;
use crate::state::{CgReport, Fields, Parcels, Statistics, StepStats};
use crate::Result;
use std::cell::RefCell;
use std::rc::Rc;

/// What a [`Recorded`] backend saw.
#[derive(Clone, Debug, Default)]
pub struct Tally {
    /// The Δt of every step (s), in order: the last `set_params` Δt at each step's reductions
    /// (`step_stats`, once a step; a step may set its parameters more than once, e.g. for the
    /// packing repeats and the projection's passes). The start-up's Δt = 0 priming is left out.
    pub dts: Vec<f32>,
    /// The Δt of the last `set_params` (s).
    pub last_dt: f32,
    /// Whether a step has started (a `set_params` with Δt > 0): an error after it is a
    /// divergence, not a refusal.
    pub stepping: bool,
    /// Parcels the gather removed through the outlet, summed over every step's reductions.
    pub parcels_removed: u64,
    /// Of those, the ones the last step removed: they are still in the grid's εp, which comes
    /// from the scatter at the start of that step.
    pub removed_by_last_step: u64,
}

/// `B`, with a [`Tally`] shared with whoever built it (the run takes the backend by value).
pub struct Recorded<B> {
    pub inner: B,
    pub tally: Rc<RefCell<Tally>>,
}

impl<B: Backend> Recorded<B> {
    pub fn new(inner: B) -> (Self, Rc<RefCell<Tally>>) {
        let tally = Rc::new(RefCell::new(Tally::default()));
        let me = Recorded {
            inner,
            tally: tally.clone(),
        };
        (me, tally)
    }
}

impl<B: Backend> Backend for Recorded<B> {
    fn name(&self) -> String {
        self.inner.name()
    }
    fn set_params(&mut self, params: &Params) -> Result<()> {
        let mut tally = self.tally.borrow_mut();
        tally.last_dt = params.dt;
        tally.stepping |= params.dt > 0.0;
        drop(tally);
        self.inner.set_params(params)
    }
    fn upload(&mut self, parcels: &Parcels, fields: &Fields) -> Result<()> {
        self.inner.upload(parcels, fields)
    }
    fn download(&mut self, parcels: &mut Parcels, fields: &mut Fields) -> Result<()> {
        self.inner.download(parcels, fields)
    }
    fn sort_parcels(&mut self) {
        self.inner.sort_parcels()
    }
    fn scatter(&mut self) {
        self.inner.scatter()
    }
    fn stress(&mut self) {
        self.inner.stress()
    }
    fn stress_stats(&mut self) -> Result<StepStats> {
        self.inner.stress_stats()
    }
    fn gas_predictor(&mut self) {
        self.inner.gas_predictor()
    }
    fn pressure_assemble(&mut self) {
        self.inner.pressure_assemble()
    }
    fn pressure_solve(
        &mut self,
        limits: CgLimits,
        preconditioner: Preconditioner,
    ) -> Result<CgReport> {
        self.inner.pressure_solve(limits, preconditioner)
    }
    fn correct(&mut self) {
        self.inner.correct()
    }
    fn packing_correction(
        &mut self,
        limits: CgLimits,
        preconditioner: Preconditioner,
    ) -> Result<CgReport> {
        self.inner.packing_correction(limits, preconditioner)
    }
    fn packing_move(&mut self) {
        self.inner.packing_move()
    }
    fn gather_advect(&mut self) {
        self.inner.gather_advect()
    }
    fn projection_pass(&mut self, limits: CgLimits, first: bool) -> Result<CgReport> {
        self.inner.projection_pass(limits, first)
    }
    fn projection_move(&mut self) {
        self.inner.projection_move()
    }
    fn step_stats(&mut self) -> Result<StepStats> {
        let stats = self.inner.step_stats()?;
        let mut tally = self.tally.borrow_mut();
        if tally.last_dt > 0.0 {
            let dt = tally.last_dt;
            tally.dts.push(dt);
        }
        tally.parcels_removed += stats.parcels_removed as u64;
        tally.removed_by_last_step = stats.parcels_removed as u64;
        drop(tally);
        Ok(stats)
    }
    fn sample_statistics(&mut self, threshold: f32) -> Result<()> {
        self.inner.sample_statistics(threshold)
    }
    fn statistics(&mut self) -> Result<Statistics> {
        self.inner.statistics()
    }
    fn set_statistics(&mut self, statistics: &Statistics) -> Result<()> {
        self.inner.set_statistics(statistics)
    }
    fn solids_fraction(&mut self) -> Result<Vec<f32>> {
        self.inner.solids_fraction()
    }
    fn set_skips(&mut self, skips: crate::backend::Skips) {
        self.inner.set_skips(skips)
    }
    fn skips(&self) -> crate::backend::Skips {
        self.inner.skips()
    }
}
