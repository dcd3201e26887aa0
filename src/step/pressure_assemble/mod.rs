//! Pass 4a of SPEC §3.3, `pressure_assemble`: the right-hand side and diagonal of the pressure
//! equation ∇·(εg² Δt_eff ∇p) = ∇·(εg u*) + ∂εg/∂t, and the solve's starting pressure. `cpu.rs`
//! the CPU twin, `gpu.rs` the Rust half of `pressure_assemble.wgsl`.

pub mod cpu;
pub mod gpu;
