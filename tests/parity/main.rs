//! Every GPU pass against its CPU twin on the same input (issue 3), one file per pass, plus the
//! CG on manufactured solutions, each solved on both backends. The input is a realistic mid-run
//! state: the reduced bubbling bed (30 × 42 cells, 20 000 parcels) after 150 CPU steps with a
//! short inflow ramp, so the bed is moving, the limiter is active, Θ and the viscosities are
//! non-zero and gas flows everywhere.
//!
//! Tolerances: both backends evaluate the same f32 formulas in the same order, but WGSL allows
//! pow/exp2/log2 a few ulp, sqrt and division 2.5 ulp (Vulkan precision rules), and the shader
//! compiler may fuse multiply-adds. One such step perturbs a value by ~1e-7 relative; the longest
//! chains here (Θ from a quadratic root through μp, λp, then a difference of neighbouring cells
//! divided by dx) stack ~10–100 of them, so cell fields are compared to 1e-5 of the field's
//! largest magnitude, and face accelerations (differences of near-equal stresses, which turn
//! the absolute error of the stress into an error of its gradient) to 1e-4 of theirs. The
//! compact viscous stencil's corner σxy (an average of four εpμp times two differences) and the
//! wall slip (one more closure evaluation) add a few steps to those chains, not a new kind.
//!
//! Skips (with a printed line) when no adapter exists, unless FLUIDBED_REQUIRE_GPU=1.

use fluidbed::backend::{Backend, PassTraffic};
use fluidbed::cpu::CpuBackend;
use fluidbed::gpu::{require_gpu_or_skip, GpuBackend};
use fluidbed::init::seed_parcels;
use fluidbed::io::case::{Case, Preconditioner};
use fluidbed::params::{
    inflow_ramps, Params, CONVECTION_UPWIND, CONVECTION_VAN_LEER, STRESS_KTGF_PRESSURE,
    STRESS_KTGF_STRESS, STRESS_MPPIC,
};
use fluidbed::solver::{case_grid, Solver};
use fluidbed::state::{Fields, Parcels, StepStats};

#[path = "../common/mod.rs"]
mod common;

use common::compare::{assert_close, assert_stat, flat};
use common::download;

mod closures;
mod correct;
mod gas_predictor;
mod gather_advect;
mod packing;
mod packing_projection;
mod pressure_solve;
mod scatter;
mod smoke;
mod sort;
mod statistics;
mod stress;

fn reduced_bed() -> Case {
    common::reduced_bubbling_bed_with_limiter(&["gas.inflow_ramp_time=0.01"])
}

/// The state (and the Params of its last step) after `steps` CPU steps.
fn mid_run_state(steps: usize) -> (Case, Params, Parcels, Fields) {
    let case = reduced_bed();
    let be = CpuBackend::new(Params::from_case(&case, &case_grid(&case)));
    let mut s = Solver::new(&case, be, &seed_parcels(&case)).unwrap();
    for _ in 0..steps {
        s.step().unwrap();
    }
    let mut parcels = Parcels::default();
    let mut fields = Fields::new(&case_grid(&case));
    s.download(&mut parcels, &mut fields).unwrap();
    (case, s.params, parcels, fields)
}

/// Both backends loaded with the same state and parameters.
fn both(
    name: &str,
    params: &Params,
    parcels: &Parcels,
    fields: &Fields,
) -> Option<(CpuBackend, GpuBackend)> {
    let ctx = require_gpu_or_skip(name)?;
    let mut gpu = GpuBackend::new(ctx, params).expect("GPU backend builds");
    let mut cpu = CpuBackend::new(*params);
    for b in [&mut cpu as &mut dyn Backend, &mut gpu as &mut dyn Backend] {
        b.upload(parcels, fields).unwrap();
        b.set_params(params).unwrap();
    }
    Some((cpu, gpu))
}

/// The gas predictor run on both backends from one state: the CPU's fields, then the GPU's
/// (None where no adapter exists: `both` printed why).
fn gas_predicted_on_both(
    name: &str,
    params: &Params,
    parcels: &Parcels,
    fields: &Fields,
) -> Option<(Fields, Fields)> {
    let (mut cpu, mut gpu) = both(name, params, parcels, fields)?;
    cpu.gas_predictor();
    gpu.gas_predictor();
    Some((download(&mut cpu).1, download(&mut gpu).1))
}
