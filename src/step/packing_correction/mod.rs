//! Passes 1b and 1c of SPEC §3.3, the implicit packing correction (`numerics.packing =
//! "implicit"`): `packing_assemble` and the pressure's CG for εp*, `packing_velocity` u_c at
//! faces, then `packing_move` moves the parcels by u_c Δt and scatters them again. `cpu.rs` the
//! CPU twin of both passes; `gpu.rs` the Rust half of `packing_correction.wgsl`, `move_gpu.rs`
//! that of `packing_move.wgsl` (move and re-scatter in one pass over the parcels).

pub mod cpu;
pub mod gpu;
pub mod move_gpu;
