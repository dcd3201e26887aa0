//! Pass 5 of SPEC §3.3, `correct`: the face velocities u = u* − (K/εg)∇p from the new pressure,
//! and the largest gas speed. `cpu.rs` the CPU twin, `gpu.rs` the Rust half of `correct.wgsl`
//! (with the include-only `shaders/pressure_gradient.wgsl`).

pub mod cpu;
pub mod gpu;
