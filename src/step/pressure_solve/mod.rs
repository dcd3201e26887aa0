//! Pass 4b of SPEC §3.3, `pressure_solve`: preconditioned conjugate gradients for the pressure,
//! preconditioned by one multigrid V-cycle or Jacobi; the packing correction and the projection
//! solve with the same CG. `cpu.rs` the CPU twin of the CG, `multigrid_cpu.rs` that of the
//! V-cycle; `gpu.rs` the Rust half of `pressure_solve.wgsl` and `multigrid.wgsl`.

pub mod cpu;
pub mod gpu;
pub mod multigrid_cpu;
