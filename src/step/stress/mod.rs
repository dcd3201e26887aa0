//! Pass 2 of SPEC §3.3, `stress`: the model's solid stress (Θ, p_p, εpμp, εpλp or the MP-PIC τ,
//! the packing limiter) at cells and corners, then a_int = ∇·τp/(εpρp) at faces, with
//! Johnson–Jackson at the side walls. `cpu.rs` the CPU twin, `gpu.rs` the Rust half of
//! `stress.wgsl`.

pub mod cpu;
pub mod gpu;
