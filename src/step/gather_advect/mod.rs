//! Pass 6 of SPEC §3.3, `gather_advect`: the CIC gather of the gas velocity, ∇p, a_int and εp to
//! each parcel, the implicit drag, the move, the walls and the outlet; on the GPU the moved
//! parcels' sums for the next step's scatter. `cpu.rs` the CPU twin, `gpu.rs` the Rust half of
//! `gather_advect.wgsl`.

pub mod cpu;
pub mod gpu;
