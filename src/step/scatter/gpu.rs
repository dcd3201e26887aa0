//! Pass 1, `scatter` — the Rust half of `scatter.wgsl` (CPU twins in
//! `crate::cpu::scatter`): parcels → fixed-point cell sums (deterministic i32 atomics), then the
//! decode into εp, v̄p, β and the drag-weighted parcel velocity, with the max-εp reduction
//! folded into `step_stats`.
//!
//! Entry points: `scatter_clear` (one invocation per accumulator count), `scatter` (one per
//! [`SCATTER_RUN`] consecutive parcels, summing runs of parcels with the same target cells
//! privately before the atomics), `scatter_decode` (one per cell). The CPU `scatter` (which clears first) corresponds to
//! `scatter_clear` + `scatter`.

use crate::gpu::{compose, GpuBuffers, GpuContext, Kernel, Shader};
use crate::state::ACC_PLANES;

/// Source of `scatter.wgsl` (composed with common.wgsl at pipeline creation).
pub const SCATTER_WGSL: &str = include_str!("scatter.wgsl");
/// How the sums are stored and added: one i32 atomic per plane and cell, or (where the adapter
/// has 64-bit atomics) one i64 atomic per pair of planes and cell: half the atomics per run
/// (the atomics are about half of the scatter's time on lavapipe, docs/decisions/0018).
pub const SCATTER_SUMS_I32_WGSL: &str = include_str!("../../../shaders/scatter_sums_i32.wgsl");
pub const SCATTER_SUMS_I64_WGSL: &str = include_str!("../../../shaders/scatter_sums_i64.wgsl");

/// Whether this device stores the sums in pairs of planes per 64-bit atomic.
pub fn paired_accumulators(ctx: &GpuContext) -> bool {
    ctx.features
        .contains(wgpu::Features::SHADER_INT64 | wgpu::Features::SHADER_INT64_ATOMIC_ALL_OPS)
}

/// The plane-layout sums (plane-major, `ACC_PLANES` × `n_cells`) in the paired layout: for pair
/// P (planes 2P, 2P + 1) and cell c, the i64 (s₂P₊₁ · 2³² + s₂P) as two little-endian words at
/// 2 (P n + c). Adding such i64s adds both planes exactly: the low word is Σ s₂P mod 2³² and the
/// high word Σ s₂P₊₁ less the borrow of a negative low sum, so as long as every plane's sum fits
/// in an i32 (the fixed-point scales guarantee it, `Params::check_fixed_point`) both unpack
/// exactly ([`unpack_accumulators`]; same algebra as `acc_count` in scatter_sums_i64.wgsl).
pub fn pack_accumulators(planes: &[i32], n_cells: usize) -> Vec<i32> {
    let mut words = vec![0i32; planes.len()];
    if planes.is_empty() {
        return words;
    }
    for pair in 0..ACC_PLANES / 2 {
        for c in 0..n_cells {
            let lo = planes[2 * pair * n_cells + c] as i64;
            let hi = planes[(2 * pair + 1) * n_cells + c] as i64;
            let v = (hi << 32).wrapping_add(lo) as u64;
            let k = 2 * (pair * n_cells + c);
            words[k] = v as u32 as i32;
            words[k + 1] = (v >> 32) as u32 as i32;
        }
    }
    words
}

/// Inverse of [`pack_accumulators`].
pub fn unpack_accumulators(words: &[i32], n_cells: usize) -> Vec<i32> {
    let mut planes = vec![0i32; words.len()];
    if words.is_empty() {
        return planes;
    }
    for pair in 0..ACC_PLANES / 2 {
        for c in 0..n_cells {
            let k = 2 * (pair * n_cells + c);
            let v = ((words[k + 1] as u32 as u64) << 32 | words[k] as u32 as u64) as i64;
            let lo = (v << 32) >> 32;
            planes[2 * pair * n_cells + c] = lo as i32;
            planes[(2 * pair + 1) * n_cells + c] = (v.wrapping_sub(lo) >> 32) as i32;
        }
    }
    planes
}

/// Parcels per `scatter` invocation (`SCATTER_RUN` in the shader).
pub const SCATTER_RUN: u32 = 32;

/// How a pass adds parcels to the sums (`run_add`; scatter, packing_move and gather_advect).
pub const SCATTER_RUN_WGSL: &str = include_str!("../../../shaders/scatter_run.wgsl");

/// The i64-pair (`paired`) or the i32 way of storing the sums, then scatter_run.wgsl: what a
/// pass file that adds parcels to the sums is composed after.
pub fn sums_sources(paired: bool) -> [&'static str; 2] {
    let sums = if paired {
        SCATTER_SUMS_I64_WGSL
    } else {
        SCATTER_SUMS_I32_WGSL
    };
    [sums, SCATTER_RUN_WGSL]
}

/// scatter.wgsl with the i64-pair (`paired`) or the i32 way of storing the sums.
pub fn shader_source(paired: bool) -> String {
    let [sums, run] = sums_sources(paired);
    compose(&[sums, run, SCATTER_WGSL])
}

pub struct ScatterKernels {
    pub scatter_clear: Kernel,
    pub scatter: Kernel,
    pub scatter_decode: Kernel,
}

impl ScatterKernels {
    pub fn new(ctx: &GpuContext, b: &GpuBuffers) -> Result<ScatterKernels, String> {
        let label = if b.paired_accumulators {
            "scatter.wgsl + scatter_sums_i64.wgsl"
        } else {
            "scatter.wgsl + scatter_sums_i32.wgsl"
        };
        let shader = Shader::new(ctx, label, &shader_source(b.paired_accumulators))?;
        let k = |entry| Kernel::new(ctx, &shader, entry, b);
        Ok(ScatterKernels {
            scatter_clear: k("scatter_clear")?,
            scatter: k("scatter")?,
            scatter_decode: k("scatter_decode")?,
        })
    }

    /// Zero the accumulators.
    pub fn encode_clear(&self, pass: &mut wgpu::ComputePass<'_>, b: &GpuBuffers) {
        let slots = if b.paired_accumulators {
            ACC_PLANES as u32 / 2
        } else {
            ACC_PLANES as u32
        };
        self.scatter_clear.dispatch(pass, slots * b.n_cells());
    }

    /// Zero the accumulators and add every live parcel into them.
    pub fn encode_accumulate(&self, pass: &mut wgpu::ComputePass<'_>, b: &GpuBuffers) {
        self.encode_clear(pass, b);
        self.scatter
            .dispatch(pass, b.n_parcels().div_ceil(SCATTER_RUN));
    }

    /// The whole pass: clear, scatter, decode (wgpu orders the dispatches' storage accesses).
    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, b: &GpuBuffers) {
        self.encode_accumulate(pass, b);
        self.scatter_decode.dispatch(pass, b.n_cells());
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Packing round-trips, and adding packed values as i64 (what the device's atomicAdd does)
    /// unpacks to the sums of the planes, with negative and large counts in both halves.
    #[test]
    fn paired_sums_unpack_to_the_plane_sums() {
        let n = 3;
        let counts: [[i32; ACC_PLANES]; 4] = [
            [5, -7, 1 << 30, -(1 << 30), 0, -1],
            [-5, 7, -(1 << 29), 1 << 29, i32::MIN / 4, 1],
            [123_456_789, -987_654, 3, -3, i32::MAX / 4, i32::MIN / 4],
            [-1, -1, -1, -1, -1, -1],
        ];
        let mut planes_sum = vec![0i32; ACC_PLANES * n];
        let mut packed_sum = vec![0i64; ACC_PLANES / 2 * n];
        for (r, cs) in counts.iter().enumerate() {
            let c = r % n;
            let mut planes = vec![0i32; ACC_PLANES * n];
            for (plane, &v) in cs.iter().enumerate() {
                planes[plane * n + c] = v;
                planes_sum[plane * n + c] += v;
            }
            let words = pack_accumulators(&planes, n);
            assert_eq!(unpack_accumulators(&words, n), planes, "round trip");
            for (slot, w) in words.chunks(2).enumerate() {
                let v = ((w[1] as u32 as u64) << 32 | w[0] as u32 as u64) as i64;
                packed_sum[slot] = packed_sum[slot].wrapping_add(v);
            }
        }
        let words: Vec<i32> = packed_sum
            .iter()
            .flat_map(|&v| [v as u64 as u32 as i32, (v as u64 >> 32) as u32 as i32])
            .collect();
        assert_eq!(unpack_accumulators(&words, n), planes_sum);
    }
}
