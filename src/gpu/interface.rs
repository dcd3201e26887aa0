//! The generated head of every shader: the WGSL declarations of the structs shared with Rust
//! ([`crate::shared_struct!`]: `Params`, `CgScalars`, `MgLevel`, `StepStats`, `Statistics`) and the constants both sides
//! use, each taken from its Rust definition. `shaders/common.wgsl` and the pass files come after
//! it ([`super::compose`]), so a shader reads `params.dt` or `CIC_BITS` exactly as Rust defines
//! them; a name that exists on one side only fails shader validation (`tests/shader_interface.rs`
//! validates every composed shader with naga, no adapter needed).

use super::buffers::CONDUCTANCE_TEXTURE_WIDTH;
use super::pressure_solve::{
    CgScalars, PLANE_BB, PLANE_DAD, PLANE_DP, PLANE_RR, PLANE_RZ, PRECONDITIONER_JACOBI,
    PRECONDITIONER_MULTIGRID,
};
use super::scatter::SCATTER_RUN;
use super::stress::{
    DISPATCH_CELLS, DISPATCH_CORNERS, DISPATCH_FACES, DISPATCH_GATHER,
    MAX_WORKGROUPS_PER_DIMENSION, ROWS_GATHER, ROWS_NEEDED_LAST, ROWS_OCCUPIED, ROWS_STRESS,
};
use super::WORKGROUP_SIZE;
use crate::cg::ROUNDOFF_FLOOR;
use crate::grid::{CENTRE_OFFSET, CIC_BITS, CIC_ONE, FACE_OFFSET};
use crate::multigrid::{MgLevel, COARSEST_SWEEPS, COARSE_CORRECTION_SCALE, SMOOTHING_WEIGHT};
use crate::params::{
    Params, CONVECTION_UPWIND, CONVECTION_VAN_LEER, STRESS_KTGF_PRESSURE, STRESS_KTGF_STRESS,
    STRESS_MPPIC,
};
use crate::physics::closures::STIFFNESS_MIN_GAP;
use crate::physics::packing::{
    FREE_SURFACE_EMPTY, LAYER_FRACTION, PROJECTION_DENSE_MARGIN, PROJECTION_EXCESS_COUNTS,
    PROJECTION_EXCESS_FLOOR, SECANT_MIN_DIFFERENCE,
};
use crate::state::*;
use crate::wgsl::{declaration, SharedStruct};
use crate::wgsl_consts;

/// Slot constants of the `step_stats` atomics: `STAT_<FIELD>` = the word of that
/// [`StepStats`] field, and `STAT_SLOTS`.
fn step_stat_slots() -> String {
    let mut s = String::new();
    for f in StepStats::FIELDS {
        assert_eq!(f.size, 4, "StepStats::{} is not one 32-bit word", f.name);
        let slot = (f.offset / 4) as u32;
        s.push_str(&crate::wgsl::WgslConst::wgsl_const(
            &slot,
            &format!("STAT_{}", f.name.to_uppercase()),
        ));
    }
    let slots = (std::mem::size_of::<StepStats>() / 4) as u32;
    s.push_str(&crate::wgsl::WgslConst::wgsl_const(&slots, "STAT_SLOTS"));
    s
}

/// Words of the `step_stats` buffer.
pub const STAT_SLOTS: usize = std::mem::size_of::<StepStats>() / 4;

/// The text composed in front of every shader.
pub fn prelude() -> String {
    let mut s = String::from(
        "// ---- generated from the Rust definitions (src/gpu/interface.rs); do not edit ----\n",
    );
    s.push_str(&declaration::<Params>());
    s.push_str(&declaration::<CgScalars>());
    s.push_str(&declaration::<MgLevel>());
    // The `step_stats` words as a struct (the kernels address them by the STAT_* slots below).
    s.push_str(&declaration::<StepStats>());
    s.push_str(&declaration::<Statistics>());
    s.push_str(&wgsl_consts![
        WG = WORKGROUP_SIZE,
        STRESS_MPPIC,
        STRESS_KTGF_PRESSURE,
        STRESS_KTGF_STRESS,
        CONVECTION_UPWIND,
        CONVECTION_VAN_LEER,
        CIC_BITS,
        CIC_ONE,
        CENTRE_OFFSET,
        FACE_OFFSET,
        ACC_SOLIDS = ACC_SOLIDS as u32,
        ACC_MOMENTUM_X = ACC_MOMENTUM_X as u32,
        ACC_MOMENTUM_Y = ACC_MOMENTUM_Y as u32,
        ACC_DRAG = ACC_DRAG as u32,
        ACC_DRAG_MOMENTUM_X = ACC_DRAG_MOMENTUM_X as u32,
        ACC_DRAG_MOMENTUM_Y = ACC_DRAG_MOMENTUM_Y as u32,
        ACC_PLANES = ACC_PLANES as u32,
        SCATTER_RUN,
        CONDUCTANCE_TEXTURE_WIDTH,
        MG_OMEGA = SMOOTHING_WEIGHT,
        MG_COARSEST_SWEEPS = COARSEST_SWEEPS,
        MG_COARSE_SCALE = COARSE_CORRECTION_SCALE,
        PRECONDITIONER_JACOBI,
        PRECONDITIONER_MULTIGRID,
        PLANE_DAD,
        PLANE_RZ,
        PLANE_RR,
        PLANE_BB,
        PLANE_DP,
        ROUNDOFF_FLOOR_EPS = ROUNDOFF_FLOOR * f32::EPSILON,
        STIFFNESS_MIN_GAP,
        SECANT_MIN_DIFFERENCE,
        FREE_SURFACE_EMPTY,
        LAYER_FRACTION,
        PROJECTION_DENSE_MARGIN,
        PROJECTION_EXCESS_FLOOR,
        PROJECTION_EXCESS_COUNTS,
        MOMENT_PLANES = crate::physics::packing::PROJECTION_MOMENT_PLANES as u32,
        ROWS_OCCUPIED,
        ROWS_NEEDED_LAST,
        ROWS_STRESS,
        ROWS_GATHER,
        DISPATCH_CELLS,
        DISPATCH_FACES,
        DISPATCH_CORNERS,
        DISPATCH_GATHER,
        MAX_WORKGROUPS_PER_DIMENSION,
    ]);
    s.push_str(&step_stat_slots());
    s.push_str("// ---- end of the generated part ----\n");
    s
}
