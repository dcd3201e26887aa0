//! Pass 3 of SPEC §3.3, `gas_predictor`: the gas momentum predictor u* with implicit drag and
//! the pressure equation's face coefficients K = εg² Δt_eff. `cpu.rs` the CPU twin, `gpu.rs`
//! the Rust half of `gas_predictor.wgsl`.

pub mod cpu;
pub mod gpu;
