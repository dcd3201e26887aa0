//! `sort_parcels` (pass 0 of SPEC §3.3, every `numerics.sort_interval` steps): a counting sort
//! of the parcels by the cell of their CIC base node, dead parcels last. It changes no result.
//! `cpu.rs` the CPU twin, `gpu.rs` the Rust half of `sort.wgsl`.

pub mod cpu;
pub mod gpu;
