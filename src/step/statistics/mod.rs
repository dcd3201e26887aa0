//! `statistics_sample` and `statistics_pressure_drop` (not part of the step; at the run loop's
//! sample times): one sample of the time averages of SPEC §6. `cpu.rs` the CPU twins, `gpu.rs`
//! the Rust half of `statistics.wgsl`.

pub mod cpu;
pub mod gpu;
