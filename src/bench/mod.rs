//! The benchmarks: what the `fluidbed bench` commands measure (issue 28 groups them here).
//!
//! - `throughput`: median wall time per step, parcel-steps per second and the split of a step
//!   by pass (`bench throughput`);
//! - `timestep`: Δt and wall time per simulated second of variants side by side
//!   (`bench timestep`);
//! - `stability/`: the stress suite (`bench stability`);
//! - `accuracy/`: run time against error (`bench accuracy`);
//! - `bandwidth`: the memory bandwidth `throughput`'s traffic table is measured against;
//! - `kernel`: one GPU kernel dispatched over and over (`bench kernel`), through the GPU
//!   backend's public pipelines and buffers.

pub mod accuracy;
pub mod bandwidth;
pub mod kernel;
pub mod stability;
pub mod throughput;
pub mod timestep;
