//! The CPU reference backend: the passes of SPEC §3.3 over the shared SoA buffers, one module
//! per pass, each function named after its WGSL entry point.

pub mod cg;
pub mod gas;
pub mod gather_advect;
pub mod scatter;
pub mod stress;

use crate::backend::Backend;
use crate::params::Params;
use crate::state::*;

/// Single-threaded reference implementation.
pub struct CpuBackend {
    pub params: Params,
    pub parcels: Parcels,
    pub fields: Fields,
    cg: cg::CgWork,
    stats: StepStats,
}

impl CpuBackend {
    pub fn new(params: Params) -> Self {
        let grid = params.grid();
        CpuBackend {
            params,
            parcels: Parcels::default(),
            fields: Fields::new(&grid),
            cg: Default::default(),
            stats: Default::default(),
        }
    }
}

impl Backend for CpuBackend {
    fn name(&self) -> String {
        "cpu (reference, 1 thread)".into()
    }
    fn set_params(&mut self, params: &Params) {
        self.params = *params;
    }
    fn upload(&mut self, parcels: &Parcels, fields: &Fields) {
        self.parcels = parcels.clone();
        self.fields = fields.clone();
    }
    fn download(&mut self, parcels: &mut Parcels, fields: &mut Fields) {
        parcels.clone_from(&self.parcels);
        fields.clone_from(&self.fields);
    }
    fn scatter(&mut self) {
        scatter::scatter(&self.params, &self.parcels, &mut self.fields.accumulators);
        let m = scatter::scatter_decode(&self.params, &mut self.fields);
        self.stats.max_solids_fraction = self.stats.max_solids_fraction.max(m);
    }
    fn stress(&mut self) {
        let (c, nu, rate) = stress::stress_cells(&self.params, &mut self.fields);
        stress::stress_faces(&self.params, &mut self.fields);
        self.stats.max_stress_wave_speed = self.stats.max_stress_wave_speed.max(c);
        self.stats.max_solids_viscosity = self.stats.max_solids_viscosity.max(nu);
        self.stats.max_packing_rate = self.stats.max_packing_rate.max(rate);
    }
    fn gas_predictor(&mut self) {
        gas::gas_predictor(&self.params, &mut self.fields);
    }
    fn pressure_assemble(&mut self) {
        gas::pressure_assemble(&self.params, &mut self.fields);
    }
    fn pressure_solve(
        &mut self,
        tolerance: f32,
        max_iterations: u32,
        check_interval: u32,
    ) -> CgReport {
        let g = self.params.grid();
        cg::pressure_solve(
            &g,
            &mut self.fields,
            &mut self.cg,
            tolerance,
            max_iterations,
            check_interval,
        )
    }
    fn correct(&mut self) {
        let v = gas::correct(&self.params, &mut self.fields);
        self.stats.max_gas_speed = self.stats.max_gas_speed.max(v);
    }
    fn gather_advect(&mut self) {
        gather_advect::gather_advect(
            &self.params,
            &self.fields,
            &mut self.parcels,
            &mut self.stats,
        );
    }
    fn stress_stats(&mut self) -> StepStats {
        self.stats
    }
    fn step_stats(&mut self) -> StepStats {
        std::mem::take(&mut self.stats)
    }
}
