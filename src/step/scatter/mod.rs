//! Pass 1 of SPEC §3.3, `scatter`: parcels → fixed-point integer cell sums of εp, εp v, β, β v,
//! decoded (`scatter_decode`) to εp, v̄p, β and the drag-weighted parcel velocity. `cpu.rs` the
//! CPU twin, `gpu.rs` the Rust half of `scatter.wgsl` (with the include-only
//! `shaders/scatter_sums_*.wgsl` and `shaders/scatter_run.wgsl`, which the passes that move
//! parcels share).

pub mod cpu;
pub mod gpu;
