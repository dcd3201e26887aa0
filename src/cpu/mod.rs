//! The CPU reference backend: the passes of SPEC §3.3 over the shared SoA buffers, one module
//! per pass (each the `cpu.rs` of its folder under `crate::step`), each function named after its
//! WGSL entry point.

pub mod gas_fraction;

// Each pass's CPU twin lives with its GPU half and its WGSL in `src/step/<pass>/`; these keep
// the paths `crate::cpu::<pass>` every caller uses.
pub use crate::step::correct::cpu as correct;
pub use crate::step::gas_predictor::cpu as gas_predictor;
pub use crate::step::gather_advect::cpu as gather_advect;
pub use crate::step::packing_correction::cpu as packing_correction;
pub use crate::step::packing_projection::cpu as packing_projection;
pub use crate::step::packing_projection::parcels_cpu as projection_parcels;
pub use crate::step::pressure_assemble::cpu as pressure_assemble;
pub use crate::step::pressure_solve::cpu as pressure_solve;
pub use crate::step::pressure_solve::multigrid_cpu as multigrid;
pub use crate::step::scatter::cpu as scatter;
pub use crate::step::sort::cpu as sort;
pub use crate::step::statistics::cpu as statistics;
pub use crate::step::stress::cpu as stress;

use crate::backend::{Backend, Skips};
use crate::numerics::{CgLimits, Preconditioner};
use crate::params::Params;
use crate::state::*;
use crate::Result;

/// Single-threaded reference implementation.
pub struct CpuBackend {
    pub params: Params,
    pub parcels: Parcels,
    pub fields: Fields,
    cg: pressure_solve::CgWork,
    /// The velocity projection's scratch (`numerics.packing_projection`).
    projection: packing_projection::ProjectionWork,
    stats: StepStats,
    statistics: Statistics,
    /// Seconds per pass since the last `take_pass_times`, when profiling.
    timers: Option<Vec<(&'static str, f64)>>,
    /// The work that changes nothing, skipped (`Backend::set_skips`).
    skips: Skips,
    /// Rows the last stress pass needed (`stress::stress_rows_needed`); the whole grid after an
    /// upload, whose fields no pass has seen.
    stress_rows_last: usize,
}

impl CpuBackend {
    /// Run `f` and, when profiling, add its wall time to `pass`.
    /// Pass 1: the sums of every live parcel, decoded, with the εp maxima folded into the stats.
    fn scatter_parcels(&mut self) {
        scatter::scatter(&self.params, &self.parcels, &mut self.fields.accumulators);
        let (m, gas) = scatter::scatter_decode(&self.params, &mut self.fields);
        self.stats.max_solids_fraction = self.stats.max_solids_fraction.max(m);
        self.stats.max_gas_fraction = self.stats.max_gas_fraction.max(gas);
    }

    fn timed<R>(&mut self, pass: &'static str, f: impl FnOnce(&mut Self) -> R) -> R {
        if self.timers.is_none() {
            return f(self);
        }
        let t = std::time::Instant::now();
        let r = f(self);
        let dt = t.elapsed().as_secs_f64();
        let timers = self.timers.as_mut().expect("profiling");
        match timers.iter_mut().find(|(l, _)| *l == pass) {
            Some((_, s)) => *s += dt,
            None => timers.push((pass, dt)),
        }
        r
    }
}

impl CpuBackend {
    pub fn new(params: Params) -> Self {
        let grid = params.grid();
        CpuBackend {
            params,
            parcels: Parcels::default(),
            fields: Fields::new(&grid),
            cg: Default::default(),
            projection: Default::default(),
            stats: Default::default(),
            statistics: Default::default(),
            timers: None,
            skips: Skips::ALL,
            stress_rows_last: grid.ny,
        }
    }
}

impl Backend for CpuBackend {
    fn name(&self) -> String {
        "cpu (reference, 1 thread)".into()
    }
    fn set_params(&mut self, params: &Params) -> Result<()> {
        self.params = *params;
        Ok(())
    }
    fn upload(&mut self, parcels: &Parcels, fields: &Fields) -> Result<()> {
        self.parcels = parcels.clone();
        self.fields = fields.clone();
        self.stress_rows_last = self.params.ny as usize;
        Ok(())
    }
    fn download(&mut self, parcels: &mut Parcels, fields: &mut Fields) -> Result<()> {
        parcels.clone_from(&self.parcels);
        fields.clone_from(&self.fields);
        Ok(())
    }
    fn download_fields(&mut self, fields: &mut Fields) -> Result<()> {
        fields.clone_from(&self.fields);
        Ok(())
    }
    fn sort_parcels(&mut self) {
        self.timed("sort_parcels", |s| {
            sort::sort_parcels(&s.params, &mut s.parcels)
        })
    }
    fn scatter(&mut self) {
        self.timed("scatter", Self::scatter_parcels)
    }
    fn stress(&mut self) {
        self.timed("stress", |s| {
            let g = s.params.grid();
            // Rows above the solids give the empty-cell values; the rows the last pass needed
            // are redone too, so a row the bed has just left is reset to them.
            let rows = if s.skips.stress_rows {
                let needed = stress::stress_rows_needed(&g, stress::occupied_rows(&g, &s.fields));
                let rows = needed.max(s.stress_rows_last);
                s.stress_rows_last = needed;
                rows
            } else {
                g.ny
            };
            let all_terms = !s.skips.model_terms;
            let m = stress::stress_cells(&s.params, &mut s.fields, rows, all_terms);
            stress::stress_faces(&s.params, &mut s.fields, rows, all_terms);
            let st = &mut s.stats;
            st.max_stress_wave_speed = st.max_stress_wave_speed.max(m.wave_speed);
            st.max_solids_viscosity = st.max_solids_viscosity.max(m.viscosity);
            st.max_packing_rate = st.max_packing_rate.max(m.packing_rate);
        })
    }
    fn gas_predictor(&mut self) {
        self.timed("gas_predictor", |s| {
            gas_predictor::gas_predictor(&s.params, &mut s.fields)
        })
    }
    fn pressure_assemble(&mut self) {
        self.timed("pressure_assemble", |s| {
            pressure_assemble::pressure_assemble(&s.params, &mut s.fields)
        })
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
        Ok(self.timed("pressure_solve", |s| {
            let g = s.params.grid();
            pressure_solve::pressure_solve(
                &g,
                &mut s.fields,
                &mut s.cg,
                tolerance,
                max_iterations,
                check_interval,
                preconditioner,
            )
        }))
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
        Ok(self.timed("packing_correction", |s| {
            let g = s.params.grid();
            packing_correction::packing_assemble(&s.params, &mut s.fields);
            let f = &mut s.fields;
            let a = pressure_solve::System {
                coef_x: &f.packing_coef_x,
                coef_y: &f.packing_coef_y,
                diag: &f.packing_diag,
                rhs: &f.packing_rhs,
            };
            pressure_solve::system_solve(
                &g,
                &a,
                &mut f.packing_fraction,
                &mut s.cg,
                tolerance,
                max_iterations,
                check_interval,
                preconditioner,
            )
        }))
    }
    fn packing_move(&mut self) {
        self.timed("packing_move", |s| {
            packing_correction::packing_velocity(&s.params, &mut s.fields);
            packing_correction::packing_move(&s.params, &s.fields, &mut s.parcels, &mut s.stats);
            // Pass 1 on the moved parcels (the GPU does both in one pass over them).
            s.scatter_parcels();
        })
    }
    fn correct(&mut self) {
        self.timed("correct", |s| {
            let v = correct::correct(&s.params, &mut s.fields);
            s.stats.max_gas_speed = s.stats.max_gas_speed.max(v);
        })
    }
    fn gather_advect(&mut self) {
        self.timed("gather_advect", |s| {
            gather_advect::gather_advect(&s.params, &s.fields, &mut s.parcels, &mut s.stats)
        })
    }
    fn projection_pass(&mut self, limits: CgLimits, first: bool) -> Result<CgReport> {
        let (tolerance, max_iterations) = (limits.tolerance, limits.max_iterations);
        Ok(self.timed("packing_projection", |s| {
            packing_projection::projection_pass(
                &s.params,
                &mut s.fields,
                &mut s.parcels,
                &mut s.projection,
                tolerance,
                max_iterations,
                first,
            )
        }))
    }
    fn projection_move(&mut self) {
        self.timed("packing_projection", |s| {
            packing_projection::projection_move(
                &s.params,
                &s.fields,
                &mut s.parcels,
                &s.projection,
                &mut s.stats,
            )
        })
    }
    fn set_skips(&mut self, skips: Skips) {
        self.skips = skips;
        self.stress_rows_last = self.params.ny as usize;
    }
    fn skips(&self) -> Skips {
        self.skips
    }
    fn enable_profiling(&mut self) -> Result<()> {
        self.timers.get_or_insert_with(Vec::new);
        Ok(())
    }
    fn take_pass_times(&mut self) -> Result<Vec<(&'static str, f64)>> {
        Ok(self.timers.as_mut().map(std::mem::take).unwrap_or_default())
    }
    fn stress_stats(&mut self) -> Result<StepStats> {
        Ok(self.stats)
    }
    fn step_stats(&mut self) -> Result<StepStats> {
        Ok(std::mem::take(&mut self.stats))
    }
    fn sample_statistics(&mut self, threshold: f32) -> Result<()> {
        self.timed("statistics", |s| {
            s.statistics.threshold = threshold;
            statistics::statistics_sample(&s.params, &mut s.fields, threshold);
            statistics::statistics_pressure_drop(&s.params, &s.fields, &mut s.statistics);
        });
        Ok(())
    }
    fn statistics(&mut self) -> Result<Statistics> {
        Ok(self.statistics)
    }
    fn set_statistics(&mut self, statistics: &Statistics) -> Result<()> {
        self.statistics = *statistics;
        Ok(())
    }
    fn solids_fraction(&mut self) -> Result<Vec<f32>> {
        Ok(self.fields.solids_fraction.clone())
    }
}
