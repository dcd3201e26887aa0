//! The passes of the time step (SPEC §3.3), one folder each: its CPU twin (`cpu.rs`), the Rust
//! half of its GPU kernel (`gpu.rs`) and its WGSL (`<pass>.wgsl`), entry points and CPU functions
//! sharing names. `crate::solver` runs them through `crate::backend::Backend`; the backends
//! (`crate::cpu::CpuBackend`, `crate::gpu::GpuBackend`) reach them as `crate::cpu::<pass>` and
//! `crate::gpu::<pass>`. The WGSL the kernels include stays in the top-level `shaders/`.
//!
//! In step order:
//! - [`sort`] (pass 0, every `numerics.sort_interval` steps): counting sort of the parcels by cell.
//! - [`scatter`] (pass 1): parcels → fixed-point cell sums, decoded to εp, v̄p, β.
//! - [`packing_correction`] (passes 1b, 1c): the implicit packing correction and its move.
//! - [`stress`] (pass 2): the model's solid stress and a_int at faces.
//! - [`gas_predictor`] (pass 3): u* with implicit drag, K = εg² Δt_eff at faces.
//! - [`pressure_assemble`] (pass 4a): the pressure equation's right-hand side and diagonal.
//! - [`pressure_solve`] (pass 4b): the pressure PCG and its multigrid V-cycle.
//! - [`correct`] (pass 5): face velocities from u* and the new pressure.
//! - [`gather_advect`] (pass 6): gather, implicit drag, move, walls, outlet.
//! - [`packing_projection`] (pass 6b): the guard at εmax as a projection of the new velocities.
//! - [`statistics`] (not part of the step; at the run loop's sample times): the time averages.

pub mod correct;
pub mod gas_predictor;
pub mod gather_advect;
pub mod packing_correction;
pub mod packing_projection;
pub mod pressure_assemble;
pub mod pressure_solve;
pub mod scatter;
pub mod sort;
pub mod statistics;
pub mod stress;
