//! The multigrid hierarchy of the pressure preconditioner, shared by both backends: which
//! levels exist, where each lives in the level-concatenated buffers, and the smoother's
//! constants. The passes are `crate::cpu::multigrid` and `src/step/pressure_solve/multigrid.wgsl`.
//!
//! Why multigrid: Jacobi-PCG needs ~O(N_y) iterations on this operator (Dirichlet only at the
//! outlet, conductances that drop ~1000× from the freeboard into the bed): ~300 per step on the
//! 90 × 140 bed, and every iteration is a global synchronisation. One V-cycle of unsmoothed
//! aggregation (2 × 2 cells per coarse cell, Galerkin coarse operators, one damped-Jacobi sweep
//! before and after, symmetric Gauss–Seidel on the coarsest level, the coarse correction scaled
//! by [`COARSE_CORRECTION_SCALE`]) costs about three fine-grid sweeps and cuts the count to
//! about eight (docs/decisions/0016).
//!
//! Coarse operators are Galerkin, A_c = Pᵀ A P with P piecewise constant on the 2 × 2 blocks:
//! still a five-point stencil, whose conductance between two coarse cells is the sum of the
//! fine conductances crossing their shared edge, and whose diagonal is the children's diagonals
//! less twice the conductances inside the block. A_c is SPD whenever A is, and the V-cycle is a
//! fixed, symmetric, positive-definite linear operator (damped Jacobi before and after is its own
//! adjoint; a fixed number of symmetric Gauss–Seidel sweeps from zero is symmetric), so CG stays
//! CG.

crate::shared_struct! {
/// One level: `nx` × `ny` cells stored from `offset` in the concatenated level buffers.
#[derive(Clone, Copy, Debug, PartialEq, Eq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct MgLevel {
    pub nx: u32,
    pub ny: u32,
    pub offset: u32,
    pub cells: u32,
}
}

/// Levels stop coarsening once a level has at most this many cells; it is solved by
/// [`COARSEST_SWEEPS`] symmetric Gauss–Seidel sweeps (one invocation on the GPU).
pub const COARSEST_MAX_CELLS: u32 = 32;
/// From the first level with at most this many cells down to the coarsest, the GPU runs the
/// V-cycle in one workgroup (`mg_coarse_cycle`, one dispatch) instead of one dispatch per level:
/// on lavapipe a dispatch costs more than these levels' work (on 90 × 140: levels 2–5).
pub const COARSE_CYCLE_MAX_CELLS: u32 = 1024;

/// The first level the GPU's one-workgroup coarse cycle covers.
pub fn coarse_cycle_level(levels: &[MgLevel]) -> usize {
    levels
        .iter()
        .position(|l| l.cells <= COARSE_CYCLE_MAX_CELLS)
        .unwrap_or(levels.len() - 1)
}

/// Forward + backward Gauss–Seidel sweep pairs on the coarsest level.
pub const COARSEST_SWEEPS: u32 = 16;
/// Scale s of the prolonged coarse correction, x += s P x_c. Piecewise-constant prolongation
/// corrects a smooth error by only about half (the coarse operator of aggregates is about twice
/// too stiff for smooth modes), so the correction is over-relaxed, as is usual for unsmoothed
/// aggregation. Any s > 0 keeps M symmetric positive definite (with a convergent smoother,
/// I − M A = E*(I − s P M_c Pᵀ A)E and the middle factor is ≤ I; tested); below 2 the two-level
/// cycle is also a convergent iteration on its own; docs/decisions/0016 has the iteration
/// counts that chose 1.7.
pub const COARSE_CORRECTION_SCALE: f32 = 1.7;
/// Damping ω of the Jacobi smoother (x += ω D⁻¹ r): below 1 so the smoother damps the
/// checkerboard mode of a five-point stencil (λ(D⁻¹A) ≤ 2) instead of flipping it.
pub const SMOOTHING_WEIGHT: f32 = 0.8;

/// The levels of a grid of nx × ny cells, finest first: each coarse cell covers 2 × 2 cells of
/// the level above (one column or row of 1 × 2 / 2 × 1 / 1 × 1 blocks at an odd edge).
pub fn levels(nx: u32, ny: u32) -> Vec<MgLevel> {
    let mut out = vec![MgLevel {
        nx,
        ny,
        offset: 0,
        cells: nx * ny,
    }];
    loop {
        let l = *out.last().expect("level 0");
        if l.cells <= COARSEST_MAX_CELLS || (l.nx == 1 && l.ny == 1) {
            return out;
        }
        let (cx, cy) = (l.nx.div_ceil(2), l.ny.div_ceil(2));
        out.push(MgLevel {
            nx: cx,
            ny: cy,
            offset: l.offset + l.cells,
            cells: cx * cy,
        });
    }
}

/// Cells of all levels together (the length of each level-concatenated buffer).
pub fn total_cells(levels: &[MgLevel]) -> usize {
    levels.iter().map(|l| l.cells as usize).sum()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_of_the_bubbling_bed() {
        let l = levels(90, 140);
        let dims: Vec<(u32, u32)> = l.iter().map(|l| (l.nx, l.ny)).collect();
        assert_eq!(
            dims,
            [(90, 140), (45, 70), (23, 35), (12, 18), (6, 9), (3, 5)]
        );
        assert_eq!(l[1].offset, 12600);
        assert_eq!(l[2].offset, 12600 + 3150);
        assert_eq!(total_cells(&l), 12600 + 3150 + 805 + 216 + 54 + 15);
    }

    #[test]
    fn tiny_grids_have_one_level() {
        assert_eq!(levels(4, 8).len(), 1);
        assert_eq!(levels(1, 1).len(), 1);
        assert_eq!(levels(1, 40).last().unwrap().cells, 20);
    }
}
