//! [`GpuBackend`]: the [`Backend`] passes on wgpu. The whole state lives in [`GpuBuffers`]; the
//! host records each pass into one command encoder and submits only where it needs a number
//! back: the stress reductions (they set Δt), the CG scalars every `check_interval` iterations,
//! and the step reductions at the end of the step. `set_params` submits what is pending before
//! it writes the uniform, so no recorded pass sees the next step's Δt.
//!
//! With [`GpuBackend::enable_timestamps`] every pass is its own compute pass with timestamp
//! queries (where the adapter has `TIMESTAMP_QUERY`; lavapipe does); [`GpuBackend::take_timestamps`]
//! returns the device time per pass name.

use super::buffers::{step_stats_from_words, GpuBuffers};
use super::correct::CorrectKernels;
use super::gas_predictor::GasPredictorKernels;
use super::gather_advect::GatherAdvectKernels;
use super::interface::STAT_SLOTS;
use super::packing_correction::PackingCorrectionKernels;
use super::packing_move::PackingMoveKernels;
use super::packing_projection::PackingProjectionKernels;
use super::pressure_assemble::PressureAssembleKernels;
use super::pressure_solve::{CgScalars, PressureSolveKernels};
use super::scatter::ScatterKernels;
use super::sort::SortKernels;
use super::statistics::StatisticsKernels;
use super::stress::StressKernels;
use super::GpuContext;
use crate::backend::{Backend, PassTraffic, Skips};
use crate::numerics::{CgLimits, Preconditioner};
use crate::params::Params;
use crate::state::{CgReport, Fields, Parcels, Statistics, StepStats};
use crate::{Error, Result};

mod solves;

/// Every kernel of the step, one field per pass of SPEC §3.3.
pub struct Kernels {
    pub sort: SortKernels,
    pub scatter: ScatterKernels,
    pub stress: StressKernels,
    /// The stress pass's all-model-terms variant, built when `Skips::model_terms` is first
    /// turned off.
    pub stress_all_terms: Option<StressKernels>,
    pub gas_predictor: GasPredictorKernels,
    pub pressure_assemble: PressureAssembleKernels,
    pub pressure_solve: PressureSolveKernels,
    pub correct: CorrectKernels,
    pub packing_correction: PackingCorrectionKernels,
    pub packing_move: PackingMoveKernels,
    pub gather_advect: GatherAdvectKernels,
    /// Built with the first projection (`numerics.packing_projection`).
    pub packing_projection: Option<PackingProjectionKernels>,
    pub statistics: StatisticsKernels,
}

/// Which linear system a CG solve is on.
#[derive(Clone, Copy, PartialEq, Eq)]
enum CgSystem {
    Pressure,
    Packing,
    Projection,
    /// The projection on the parcel operator: in its first pass of the step or a later one,
    /// and in which round of the pass's active set.
    ProjectionParcels {
        first: bool,
        round: usize,
    },
}

/// Rounds of the parcel operator's active set in a pass.
const ROUNDS: usize = crate::physics::packing::PROJECTION_ACTIVE_SET_ROUNDS;

/// One slot per system of [`CgSystem`], the parcel operator's per pass kind and round.
const CG_HISTORY_SLOTS: usize = 3 + 2 * ROUNDS;

impl CgSystem {
    /// Its slot in `GpuBackend::last_iterations`. The parcel operator's solves each have their
    /// own, since within a step they differ far more than one of them does from one step to
    /// the next: the first pass's first round needs its whole solve, a later pass often none.
    fn history_slot(self) -> usize {
        match self {
            CgSystem::Pressure => 0,
            CgSystem::Packing => 1,
            CgSystem::Projection => 2,
            CgSystem::ProjectionParcels { first, round } => {
                3 + if first { 0 } else { ROUNDS } + round.min(ROUNDS - 1)
            }
        }
    }
}

impl Kernels {
    fn cg(&self, system: CgSystem) -> &PressureSolveKernels {
        match system {
            CgSystem::Pressure => &self.pressure_solve,
            CgSystem::Packing => &self.packing_correction.solve,
            CgSystem::Projection => {
                &self
                    .packing_projection
                    .as_ref()
                    .expect("built before its first solve")
                    .solve
            }
            CgSystem::ProjectionParcels { .. } => {
                &self
                    .packing_projection
                    .as_ref()
                    .and_then(|p| p.parcels.as_ref())
                    .expect("built before its first solve")
                    .solve
            }
        }
    }
}

impl Kernels {
    pub fn new(ctx: &GpuContext, b: &GpuBuffers) -> Result<Kernels, String> {
        Ok(Kernels {
            sort: SortKernels::new(ctx, b)?,
            scatter: ScatterKernels::new(ctx, b)?,
            stress: StressKernels::new(ctx, b, false)?,
            stress_all_terms: None,
            gas_predictor: GasPredictorKernels::new(ctx, b)?,
            pressure_assemble: PressureAssembleKernels::new(ctx, b)?,
            pressure_solve: PressureSolveKernels::new(ctx, b)?,
            correct: CorrectKernels::new(ctx, b)?,
            packing_correction: PackingCorrectionKernels::new(ctx, b)?,
            packing_move: PackingMoveKernels::new(ctx, b)?,
            gather_advect: GatherAdvectKernels::new(ctx, b)?,
            packing_projection: None,
            statistics: StatisticsKernels::new(ctx, b)?,
        })
    }
}

/// Most compute passes timed in one step (CG batches count one each).
const MAX_TIMED_PASSES: u32 = 512;

/// Timestamp queries of the passes recorded since the last read.
struct Profiler {
    queries: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    staging: wgpu::Buffer,
    /// Pass name of each query pair, in order.
    labels: Vec<&'static str>,
    /// Nanoseconds per timestamp tick.
    period_ns: f64,
    /// Accumulated device seconds per pass since the last `take_pass_times`.
    totals: Vec<(&'static str, f64)>,
}

/// The GPU implementation of the time step.
pub struct GpuBackend {
    pub ctx: GpuContext,
    pub buffers: GpuBuffers,
    pub kernels: Kernels,
    encoder: Option<wgpu::CommandEncoder>,
    /// Small MAP_READ buffers for the per-step readbacks.
    stats_staging: wgpu::Buffer,
    cg_staging: wgpu::Buffer,
    profiler: Option<Profiler>,
    /// The dispatches of each pass and the storage bytes they bound since the last
    /// `take_pass_traffic` (`super::Kernel::bound_bytes`).
    pass_traffic: Vec<(&'static str, PassTraffic)>,
    /// CG iterations of the last solve of each system and round ([`CgSystem::history_slot`]):
    /// how many to record before the first readback (`None` before its first solve).
    last_iterations: [Option<u32>; CG_HISTORY_SLOTS],
    /// The work that changes nothing, skipped (`Backend::set_skips`).
    skips: Skips,
    /// Readbacks that waited for the device (`Backend::host_syncs`).
    host_syncs: u64,
    /// Whether the accumulators hold the sums of the parcels as they are: `gather_advect` and
    /// `packing_move` add the parcels they move, so the next `scatter` only decodes. Sorting
    /// keeps them (integer sums do not depend on the order); an upload does not.
    sums_current: bool,
}

impl GpuBackend {
    /// Buffers sized from `params` (checked against the adapter's limits) and every pipeline.
    pub fn new(ctx: GpuContext, params: &Params) -> Result<GpuBackend> {
        let buffers = GpuBuffers::new(&ctx, params).map_err(Error::Gpu)?;
        let kernels = Kernels::new(&ctx, &buffers).map_err(Error::Gpu)?;
        let staging = |label, size| {
            ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        let stats_staging = staging("step_stats staging", STAT_SLOTS as u64 * 4);
        // The scalars, and behind them the parcel projection's join count.
        let cg_staging = staging("cg staging", std::mem::size_of::<CgScalars>() as u64 + 4);
        Ok(GpuBackend {
            ctx,
            buffers,
            kernels,
            encoder: None,
            stats_staging,
            cg_staging,
            profiler: None,
            pass_traffic: Vec::new(),
            last_iterations: [None; CG_HISTORY_SLOTS],
            skips: Skips::ALL,
            host_syncs: 0,
            sums_current: false,
        })
    }

    /// Zero ROWS_OCCUPIED before a decode: the occupied rows are those of the latest scatter
    /// (`scatter_decode` folds them in; the stress pass reads them).
    fn clear_occupied_rows(&mut self) {
        let rows = self.buffers.buffer("stress_rows").clone();
        let at = super::stress::ROWS_OCCUPIED as u64 * 4;
        self.encoder().clear_buffer(&rows, at, Some(4));
    }

    /// Every row unknown (an upload, or skipping switched): the next stress pass and
    /// `gather_prepare` cover the whole grid, and passes without skipping read ROWS_STRESS = ny
    /// and ROWS_GATHER = ny + 1 (every y-face row).
    fn reset_stress_rows(&mut self) {
        self.flush();
        let ny = self.buffers.host_params.ny;
        let mut words = [ny; super::stress::ROWS_WORDS as usize];
        words[super::stress::ROWS_GATHER as usize] = ny + 1;
        self.ctx.queue.write_buffer(
            self.buffers.buffer("stress_rows"),
            0,
            bytemuck::cast_slice(&words),
        );
    }

    /// Time every pass with timestamp queries from now on. `Err` if the adapter has none.
    pub fn enable_timestamps(&mut self) -> Result<()> {
        if !self.ctx.has_timestamps() {
            return Err(Error::Gpu(format!(
                "{} has no TIMESTAMP_QUERY feature: no per-pass GPU times",
                self.ctx.adapter_info.name
            )));
        }
        let d = &self.ctx.device;
        let bytes = 2 * MAX_TIMED_PASSES as u64 * 8;
        self.profiler = Some(Profiler {
            queries: d.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("pass timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: 2 * MAX_TIMED_PASSES,
            }),
            resolve: d.create_buffer(&wgpu::BufferDescriptor {
                label: Some("timestamp resolve"),
                size: bytes,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
            staging: d.create_buffer(&wgpu::BufferDescriptor {
                label: Some("timestamp staging"),
                size: bytes,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            labels: Vec::new(),
            period_ns: self.ctx.queue.get_timestamp_period() as f64,
            totals: Vec::new(),
        });
        Ok(())
    }

    /// Device seconds per pass accumulated since the last call (empty without profiling).
    pub fn take_timestamps(&mut self) -> Result<Vec<(&'static str, f64)>> {
        self.read_timestamps()?;
        Ok(self
            .profiler
            .as_mut()
            .map(|p| std::mem::take(&mut p.totals))
            .unwrap_or_default())
    }

    fn encoder(&mut self) -> &mut wgpu::CommandEncoder {
        let device = &self.ctx.device;
        self.encoder.get_or_insert_with(|| step_encoder(device))
    }

    /// Record one compute pass named after the SPEC pass it belongs to.
    fn pass(
        &mut self,
        label: &'static str,
        record: impl FnOnce(&mut wgpu::ComputePass<'_>, &Kernels, &GpuBuffers),
    ) {
        let slot = match &mut self.profiler {
            Some(p) if (p.labels.len() as u32) < MAX_TIMED_PASSES => {
                p.labels.push(label);
                Some(p.labels.len() as u32 - 1)
            }
            _ => None,
        };
        let device = &self.ctx.device;
        let encoder = self.encoder.get_or_insert_with(|| step_encoder(device));
        let timestamp_writes = match (&self.profiler, slot) {
            (Some(p), Some(k)) => Some(wgpu::ComputePassTimestampWrites {
                query_set: &p.queries,
                beginning_of_pass_write_index: Some(2 * k),
                end_of_pass_write_index: Some(2 * k + 1),
            }),
            _ => None,
        };
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some(label),
            timestamp_writes,
        });
        let before = super::dispatched();
        record(&mut pass, &self.kernels, &self.buffers);
        let traffic = super::dispatched() - before;
        match self.pass_traffic.iter_mut().find(|(l, _)| *l == label) {
            Some((_, t)) => *t += traffic,
            None => self.pass_traffic.push((label, traffic)),
        }
    }

    /// Submit what is recorded (if anything).
    fn flush(&mut self) -> Option<wgpu::SubmissionIndex> {
        self.encoder
            .take()
            .map(|e| self.ctx.queue.submit([e.finish()]))
    }

    /// Submit what is recorded plus a copy of `bytes` of `src` into `staging`, wait, and return
    /// the bytes.
    fn read_small(&mut self, from: wgpu::Buffer, to: wgpu::Buffer, bytes: u64) -> Result<Vec<u8>> {
        self.read_parts(&[(from, bytes)], to)
    }

    /// The leading bytes of several buffers, back to back in `to`, in one read.
    fn read_parts(&mut self, parts: &[(wgpu::Buffer, u64)], to: wgpu::Buffer) -> Result<Vec<u8>> {
        let encoder = self.encoder();
        let mut bytes = 0;
        for (from, n) in parts {
            encoder.copy_buffer_to_buffer(from, 0, &to, bytes, *n);
            bytes += n;
        }
        self.host_syncs += 1;
        let submission = self.flush();
        map_and_read(&self.ctx, &to, bytes, submission)
            .map_err(|e| Error::Gpu(format!("GPU readback failed: {e}")))
    }

    /// Resolve and read the timestamps recorded since the last read into the totals.
    fn read_timestamps(&mut self) -> Result<()> {
        let Some(p) = &self.profiler else {
            return Ok(());
        };
        let n = p.labels.len() as u64;
        if n == 0 {
            return Ok(());
        }
        let (queries, resolve, staging) = (p.queries.clone(), p.resolve.clone(), p.staging.clone());
        let enc = self.encoder();
        enc.resolve_query_set(&queries, 0..2 * n as u32, &resolve, 0);
        enc.copy_buffer_to_buffer(&resolve, 0, &staging, 0, 2 * n * 8);
        let submission = self.flush();
        let bytes = map_and_read(&self.ctx, &staging, 2 * n * 8, submission)
            .map_err(|e| Error::Gpu(format!("reading GPU timestamps failed: {e}")))?;
        let ticks: &[u64] = bytemuck::cast_slice(&bytes);
        let p = self.profiler.as_mut().expect("profiler");
        for (k, label) in p.labels.drain(..).enumerate() {
            let dt = ticks[2 * k + 1].saturating_sub(ticks[2 * k]) as f64 * p.period_ns * 1e-9;
            match p.totals.iter_mut().find(|(l, _)| *l == label) {
                Some((_, t)) => *t += dt,
                None => p.totals.push((label, dt)),
            }
        }
        Ok(())
    }

    fn stats_words(&mut self) -> Result<Vec<u8>> {
        self.read_small(
            self.buffers.buffer("step_stats").clone(),
            self.stats_staging.clone(),
            STAT_SLOTS as u64 * 4,
        )
    }
}

fn step_encoder(device: &wgpu::Device) -> wgpu::CommandEncoder {
    device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
        label: Some("fluidbed step"),
    })
}

/// Map `staging` after `submission`, copy out `bytes`, unmap.
pub fn map_and_read(
    ctx: &GpuContext,
    staging: &wgpu::Buffer,
    bytes: u64,
    submission: Option<wgpu::SubmissionIndex>,
) -> Result<Vec<u8>, String> {
    let (tx, rx) = std::sync::mpsc::channel();
    staging.map_async(wgpu::MapMode::Read, ..bytes, move |r| {
        let _ = tx.send(r);
    });
    ctx.wait(submission)?;
    let r = match rx.try_recv() {
        Ok(r) => r,
        Err(_) => {
            ctx.wait(None)?;
            rx.try_recv().map_err(|_| {
                "the GPU finished but the readback buffer was not mapped".to_string()
            })?
        }
    };
    r.map_err(|e| format!("mapping a readback buffer: {e}"))?;
    let out = staging
        .get_mapped_range(..bytes)
        .map_err(|e| format!("reading a readback buffer: {e}"))?
        .to_vec();
    staging.unmap();
    Ok(out)
}

impl Backend for GpuBackend {
    fn name(&self) -> String {
        format!("gpu ({})", self.ctx.describe())
    }
    fn set_params(&mut self, params: &Params) -> Result<()> {
        self.flush();
        self.buffers
            .write_params(&self.ctx, params)
            .map_err(Error::Gpu)
    }
    fn upload(&mut self, parcels: &Parcels, fields: &Fields) -> Result<()> {
        self.flush();
        self.buffers
            .upload(&self.ctx, parcels, fields)
            .map_err(Error::Gpu)?;
        self.sums_current = false;
        self.reset_stress_rows();
        Ok(())
    }
    fn download(&mut self, parcels: &mut Parcels, fields: &mut Fields) -> Result<()> {
        self.flush();
        self.buffers
            .download(&self.ctx, parcels, fields)
            .map_err(|e| Error::Gpu(format!("GPU download failed: {e}")))
    }
    fn download_fields(&mut self, fields: &mut Fields) -> Result<()> {
        self.flush();
        self.buffers
            .download_fields(&self.ctx, fields)
            .map_err(|e| Error::Gpu(format!("GPU download failed: {e}")))
    }
    fn sort_parcels(&mut self) {
        self.pass("sort_parcels", |pass, k, b| k.sort.encode(pass, b));
    }
    fn scatter(&mut self) {
        self.clear_occupied_rows();
        let decode_only = self.sums_current;
        self.pass("scatter", |pass, k, b| {
            if decode_only {
                k.scatter.scatter_decode.dispatch(pass, b.n_cells());
            } else {
                k.scatter.encode(pass, b);
            }
        });
        self.sums_current = true;
    }
    fn stress(&mut self) {
        let skip = self.skips.stress_rows;
        let all_terms = !self.skips.model_terms;
        self.pass("stress", |pass, k, b| {
            let kernels = match (&k.stress_all_terms, all_terms) {
                (Some(all), true) => all,
                _ => &k.stress,
            };
            kernels.encode(pass, b, skip)
        });
    }
    fn set_skips(&mut self, skips: Skips) {
        if !skips.model_terms && self.kernels.stress_all_terms.is_none() {
            // A shader that validates (tests/shader_interface.rs) builds; failing here is a bug.
            let all = StressKernels::new(&self.ctx, &self.buffers, true)
                .expect("the all-model-terms stress kernels build");
            self.kernels.stress_all_terms = Some(all);
        }
        self.skips = skips;
        self.reset_stress_rows();
    }
    fn skips(&self) -> Skips {
        self.skips
    }
    fn stress_stats(&mut self) -> Result<StepStats> {
        let bytes = self.stats_words()?;
        Ok(step_stats_from_words(&bytes))
    }
    fn gas_predictor(&mut self) {
        self.pass("gas_predictor", |pass, k, b| {
            k.gas_predictor.encode(pass, b)
        });
    }
    fn pressure_assemble(&mut self) {
        self.pass("pressure_assemble", |pass, k, b| {
            k.pressure_assemble.encode(pass, b)
        });
    }
    fn pressure_solve(
        &mut self,
        limits: CgLimits,
        preconditioner: Preconditioner,
    ) -> Result<CgReport> {
        let CgLimits {
            tolerance,
            max_iterations,
            check_interval,
        } = limits;
        self.cg_solve(
            CgSystem::Pressure,
            "pressure_solve",
            "pressure",
            tolerance,
            max_iterations,
            check_interval,
            preconditioner,
        )
    }
    fn packing_correction(
        &mut self,
        limits: CgLimits,
        preconditioner: Preconditioner,
    ) -> Result<CgReport> {
        let CgLimits {
            tolerance,
            max_iterations,
            check_interval,
        } = limits;
        self.pass("packing_correction", |pass, k, b| {
            k.packing_correction.encode_assemble(pass, b)
        });
        self.cg_solve(
            CgSystem::Packing,
            "packing_correction",
            "packing_fraction",
            tolerance,
            max_iterations,
            check_interval,
            preconditioner,
        )
    }
    fn packing_move(&mut self) {
        // The step's εp maxima are those of the scatter that follows (the CPU zeroes them too).
        let stats = self.buffers.buffer("step_stats").clone();
        for offset in [
            std::mem::offset_of!(StepStats, max_solids_fraction),
            std::mem::offset_of!(StepStats, max_gas_fraction),
        ] {
            self.encoder().clear_buffer(&stats, offset as u64, Some(4));
        }
        // The parcels are scattered again in the same pass.
        self.clear_occupied_rows();
        self.pass("packing_move", |pass, k, b| {
            k.packing_correction.encode_velocity(pass, b);
            k.packing_move.encode(pass, b, &k.scatter);
        });
        self.sums_current = true;
    }
    fn correct(&mut self) {
        self.pass("correct", |pass, k, b| k.correct.encode(pass, b));
    }
    fn gather_advect(&mut self) {
        let skip = self.skips.interpolation_rows;
        self.pass("gather_advect", |pass, k, b| {
            k.gather_advect.encode(pass, b, skip, &k.scatter)
        });
        self.sums_current = true;
    }
    fn projection_pass(&mut self, limits: CgLimits, first: bool) -> Result<CgReport> {
        let CgLimits {
            tolerance,
            max_iterations,
            check_interval,
        } = limits;
        let on_parcels = self.buffers.host_params.projection_operator
            == crate::params::PROJECTION_OPERATOR_PARCELS;
        let built = self.kernels.packing_projection.as_ref();
        if built.is_none() || on_parcels && built.is_some_and(|k| k.parcels.is_none()) {
            let k = PackingProjectionKernels::new(&self.ctx, &self.buffers).map_err(Error::Gpu)?;
            self.kernels.packing_projection = Some(k);
        }
        if on_parcels {
            return self.parcel_projection_pass(tolerance, max_iterations, check_interval, first);
        }
        self.pass("packing_projection", |pass, k, b| {
            let p = k.packing_projection.as_ref().expect("built above");
            if !first {
                p.encode_apply(pass, b, &k.scatter);
            }
            p.encode_assemble(pass, b)
        });
        self.face_projection_solve(tolerance, max_iterations, check_interval)
    }
    fn projection_move(&mut self) {
        let on_parcels = self.buffers.host_params.projection_operator
            == crate::params::PROJECTION_OPERATOR_PARCELS;
        self.pass("packing_projection", |pass, k, b| {
            let p = k
                .packing_projection
                .as_ref()
                .expect("a projection pass ran first");
            match (&p.parcels, on_parcels) {
                (Some(parcels), true) => parcels.encode_move(pass, b, &k.scatter),
                _ => p.encode_move(pass, b, &k.scatter),
            }
        });
        self.sums_current = true;
    }
    fn step_stats(&mut self) -> Result<StepStats> {
        let bytes = self.stats_words()?;
        let stats = step_stats_from_words(&bytes);
        let s = self.buffers.buffer("step_stats").clone();
        self.encoder().clear_buffer(&s, 0, None);
        self.read_timestamps()?;
        Ok(stats)
    }
    fn sample_statistics(&mut self, threshold: f32) -> Result<()> {
        // Submit what is recorded first: the write lands before the next submission.
        self.flush();
        let offset = std::mem::offset_of!(Statistics, threshold) as u64;
        self.ctx.queue.write_buffer(
            self.buffers.buffer("statistics"),
            offset,
            bytemuck::bytes_of(&threshold),
        );
        self.pass("statistics", |pass, k, b| k.statistics.encode(pass, b));
        Ok(())
    }
    fn statistics(&mut self) -> Result<Statistics> {
        self.flush();
        let words: Vec<Statistics> =
            super::buffers::read_vec(&self.ctx, self.buffers.buffer("statistics"), 1)
                .map_err(Error::Gpu)?;
        Ok(words[0])
    }
    fn set_statistics(&mut self, statistics: &Statistics) -> Result<()> {
        self.flush();
        self.ctx.queue.write_buffer(
            self.buffers.buffer("statistics"),
            0,
            bytemuck::bytes_of(statistics),
        );
        Ok(())
    }
    fn solids_fraction(&mut self) -> Result<Vec<f32>> {
        self.flush();
        super::buffers::read_vec(
            &self.ctx,
            self.buffers.buffer("solids_fraction"),
            self.buffers.n_cells() as usize,
        )
        .map_err(Error::Gpu)
    }
    fn enable_profiling(&mut self) -> Result<()> {
        self.enable_timestamps()
    }
    fn take_pass_times(&mut self) -> Result<Vec<(&'static str, f64)>> {
        self.take_timestamps()
    }
    fn take_pass_traffic(&mut self) -> Vec<(&'static str, PassTraffic)> {
        std::mem::take(&mut self.pass_traffic)
    }
    fn host_syncs(&self) -> u64 {
        self.host_syncs
    }
}
