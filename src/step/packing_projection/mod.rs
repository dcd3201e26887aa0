//! Pass 6b of SPEC §3.3, `packing_projection` (`numerics.packing_projection`): the guard at εmax
//! as a projection of the parcels' new velocities, solved by the pressure's CG. `cpu.rs` the CPU
//! twin, `gpu.rs` the Rust half of `packing_projection.wgsl`; with
//! `numerics.packing_projection_operator = "parcels"` the operator assembled from the parcels:
//! `parcels_cpu.rs` its CPU twin, `projection_parcels.wgsl` and `projection_parcels_cg.wgsl` its
//! kernels (their Rust half is in `gpu.rs`).

pub mod cpu;
pub mod gpu;
pub mod parcels_cpu;
