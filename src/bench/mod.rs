//! The benchmarks: what the `fluidbed bench` commands measure (issue 28 groups them here).
//!
//! - `throughput`: median wall time per step, parcel-steps per second and the split of a step
//!   by pass (`bench throughput`);
//! - `timestep`: Δt and wall time per simulated second of variants side by side
//!   (`bench timestep`);
//! - `stability/`: the stress suite (`bench stability`);
//! - `accuracy/`: run time against error (`bench accuracy`).
//!
//! The kernel benchmark (`bench kernel`) stays in `gpu/kernel_bench.rs`: it times the GPU
//! backend's kernels from inside it, so it is part of the GPU side.

pub mod accuracy;
pub mod stability;
pub mod throughput;
pub mod timestep;
