//! The multigrid V-cycle that preconditions the pressure CG (CPU twin of
//! `multigrid.wgsl`; hierarchy and constants in `crate::multigrid`).
//!
//! All levels live in level-concatenated arrays: `conductance` (west, east, south, north; zero
//! where a level has no neighbour), `diagonal`, `rhs` (level 0: the CG residual r) and `solution`
//! (level 0: z = M r). Each function is one entry point of the shader and walks the cells in the
//! same order with the same float operations.

use crate::multigrid::{MgLevel, COARSEST_SWEEPS, COARSE_CORRECTION_SCALE, SMOOTHING_WEIGHT};

/// Index (in the concatenated arrays) of the four neighbours of local cell (i, j) of level `l`,
/// clamped into the level where a neighbour is missing (its conductance is zero there).
fn neighbours(l: &MgLevel, i: u32, j: u32) -> [usize; 4] {
    let at = |i: u32, j: u32| (l.offset + i + j * l.nx) as usize;
    [
        at(i.saturating_sub(1), j),
        at((i + 1).min(l.nx - 1), j),
        at(i, j.saturating_sub(1)),
        at(i, (j + 1).min(l.ny - 1)),
    ]
}

/// D x_c − Σ g x_nb, in the order of the GPU's `apply_stencil`.
fn apply_stencil(diag: f32, x: f32, g: [f32; 4], nb: [f32; 4]) -> f32 {
    let mut s = diag * x;
    for k in 0..4 {
        s -= g[k] * nb[k];
    }
    s
}

/// Children of coarse cell (ci, cj) in the fine level `f`, in the order every pass visits them
/// (row by row): local (i, j) and the flags (right column of the block, top row of the block).
fn children(f: &MgLevel, ci: u32, cj: u32) -> impl Iterator<Item = (u32, u32, bool, bool)> + '_ {
    (0..2u32).flat_map(move |b| {
        (0..2u32).filter_map(move |a| {
            let (i, j) = (2 * ci + a, 2 * cj + b);
            (i < f.nx && j < f.ny).then_some((i, j, a == 1, b == 1))
        })
    })
}

/// `mg_coarsen`: the Galerkin operator of level `c` from level `f` (c = f + 1).
pub fn mg_coarsen(f: &MgLevel, c: &MgLevel, conductance: &mut [[f32; 4]], diagonal: &mut [f32]) {
    for cj in 0..c.ny {
        for ci in 0..c.nx {
            let mut g = [0.0f32; 4];
            let mut sum_diag = 0.0f32;
            let mut inner = 0.0f32;
            for (i, j, right, top) in children(f, ci, cj) {
                let k = (f.offset + i + j * f.nx) as usize;
                let gc = conductance[k];
                sum_diag += diagonal[k];
                if !right {
                    g[0] += gc[0];
                }
                // East: outside the block from the right column or from the last fine column
                // (zero there); otherwise the link to the right child, inside the block.
                if right || i + 1 == f.nx {
                    g[1] += gc[1];
                } else {
                    inner += gc[1];
                }
                if !top {
                    g[2] += gc[2];
                }
                if top || j + 1 == f.ny {
                    g[3] += gc[3];
                } else {
                    inner += gc[3];
                }
            }
            let k = (c.offset + ci + cj * c.nx) as usize;
            conductance[k] = g;
            diagonal[k] = sum_diag - 2.0 * inner;
        }
    }
}

/// Pre-smoothed value ω b / D of a cell of a level whose first guess is zero.
fn presmoothed(rhs: &[f32], diagonal: &[f32], k: usize) -> f32 {
    SMOOTHING_WEIGHT * rhs[k] / diagonal[k]
}

/// `mg_restrict`: one damped-Jacobi sweep from zero on level `f` (x = ω D⁻¹ b, recomputed where
/// needed, never stored), then the residual summed over each 2 × 2 block into level `c`'s rhs.
pub fn mg_restrict(
    f: &MgLevel,
    c: &MgLevel,
    conductance: &[[f32; 4]],
    diagonal: &[f32],
    rhs: &mut [f32],
) {
    for cj in 0..c.ny {
        for ci in 0..c.nx {
            let mut s = 0.0f32;
            for (i, j, _, _) in children(f, ci, cj) {
                let k = (f.offset + i + j * f.nx) as usize;
                let nb = neighbours(f, i, j).map(|m| presmoothed(rhs, diagonal, m));
                let x = presmoothed(rhs, diagonal, k);
                s += rhs[k] - apply_stencil(diagonal[k], x, conductance[k], nb);
            }
            rhs[(c.offset + ci + cj * c.nx) as usize] = s;
        }
    }
}

/// `mg_coarsest`: COARSEST_SWEEPS forward + backward Gauss–Seidel sweeps from zero.
pub fn mg_coarsest(
    l: &MgLevel,
    conductance: &[[f32; 4]],
    diagonal: &[f32],
    rhs: &[f32],
    solution: &mut [f32],
) {
    let range = l.offset as usize..(l.offset + l.cells) as usize;
    solution[range.clone()].fill(0.0);
    let relax = |solution: &mut [f32], local: u32| {
        let (i, j) = (local % l.nx, local / l.nx);
        let k = (l.offset + local) as usize;
        let nb = neighbours(l, i, j);
        let g = conductance[k];
        let mut t = rhs[k];
        for m in 0..4 {
            t += g[m] * solution[nb[m]];
        }
        solution[k] = t / diagonal[k];
    };
    for _ in 0..COARSEST_SWEEPS {
        for local in 0..l.cells {
            relax(solution, local);
        }
        for local in (0..l.cells).rev() {
            relax(solution, local);
        }
    }
}

/// `mg_prolong_smooth`: on level `f`, y = ω D⁻¹ b + (the coarse solution of the parent block),
/// then one damped-Jacobi sweep x = y + ω D⁻¹ (b − A y) into `solution`.
pub fn mg_prolong_smooth(
    f: &MgLevel,
    c: &MgLevel,
    conductance: &[[f32; 4]],
    diagonal: &[f32],
    rhs: &[f32],
    solution: &mut [f32],
) {
    let y = |solution: &[f32], i: u32, j: u32| {
        let k = (f.offset + i + j * f.nx) as usize;
        presmoothed(rhs, diagonal, k)
            + COARSE_CORRECTION_SCALE * solution[(c.offset + i / 2 + (j / 2) * c.nx) as usize]
    };
    for j in 0..f.ny {
        for i in 0..f.nx {
            let k = (f.offset + i + j * f.nx) as usize;
            let yc = y(solution, i, j);
            let nb = [
                y(solution, i.saturating_sub(1), j),
                y(solution, (i + 1).min(f.nx - 1), j),
                y(solution, i, j.saturating_sub(1)),
                y(solution, i, (j + 1).min(f.ny - 1)),
            ];
            let r = rhs[k] - apply_stencil(diagonal[k], yc, conductance[k], nb);
            solution[k] = yc + SMOOTHING_WEIGHT * r / diagonal[k];
        }
    }
}

/// `mg_coarse_cycle`: the V-cycle from level `first` down to the coarsest and back up to `first`
/// (the GPU runs these small levels in one workgroup; here it is the same sequence of passes).
pub fn mg_coarse_cycle(
    levels: &[MgLevel],
    first: usize,
    conductance: &[[f32; 4]],
    diagonal: &[f32],
    rhs: &mut [f32],
    solution: &mut [f32],
) {
    let last = levels.len() - 1;
    for l in first..last {
        mg_restrict(&levels[l], &levels[l + 1], conductance, diagonal, rhs);
    }
    mg_coarsest(&levels[last], conductance, diagonal, rhs, solution);
    for l in (first..last).rev() {
        mg_prolong_smooth(
            &levels[l],
            &levels[l + 1],
            conductance,
            diagonal,
            rhs,
            solution,
        );
    }
}

/// z = M r: one V-cycle over `levels` (rhs of level 0 = r, result in level 0 of `solution`). The
/// GPU runs the same sequence, its small levels as one `mg_coarse_cycle` dispatch.
pub fn v_cycle(
    levels: &[MgLevel],
    conductance: &[[f32; 4]],
    diagonal: &[f32],
    rhs: &mut [f32],
    solution: &mut [f32],
) {
    mg_coarse_cycle(levels, 0, conductance, diagonal, rhs, solution);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::init::SplitMix64;
    use crate::multigrid::{levels, total_cells};

    /// Level-0 conductances and diagonal of a five-point operator on nx × ny cells with the given
    /// horizontal links h(i, j) (between (i, j) and (i+1, j)), vertical links v(i, j) (between
    /// (i, j) and (i, j+1)) and an outlet term t(i) added to the top row's diagonal.
    fn operator(
        nx: u32,
        ny: u32,
        h: impl Fn(u32, u32) -> f32,
        v: impl Fn(u32, u32) -> f32,
        t: impl Fn(u32) -> f32,
    ) -> (Vec<[f32; 4]>, Vec<f32>) {
        let lv = levels(nx, ny);
        let n = total_cells(&lv);
        let mut g = vec![[0.0f32; 4]; n];
        let mut d = vec![0.0f32; n];
        for j in 0..ny {
            for i in 0..nx {
                let c = (i + j * nx) as usize;
                let k = [
                    if i > 0 { h(i - 1, j) } else { 0.0 },
                    if i + 1 < nx { h(i, j) } else { 0.0 },
                    if j > 0 { v(i, j - 1) } else { 0.0 },
                    if j + 1 < ny { v(i, j) } else { 0.0 },
                ];
                g[c] = k;
                d[c] = k.iter().sum::<f32>() + if j + 1 == ny { t(i) } else { 0.0 };
            }
        }
        (g, d)
    }

    /// 3 × 2 cells onto 2 × 1, by hand: the left block holds four cells, the right one the odd
    /// column. Coarse links are the sums of the fine links across block edges; coarse diagonals
    /// are the children's less twice the links inside (= external links + outlet terms).
    #[test]
    fn coarsen_matches_hand_computed_galerkin_operator() {
        let h = |i: u32, j: u32| [[1.0, 3.0], [2.0, 4.0]][j as usize][i as usize];
        let v = |i: u32, _| [5.0, 6.0, 7.0][i as usize];
        let t = |i: u32| [0.5, 0.25, 0.125][i as usize];
        let (mut g, mut d) = operator(3, 2, h, v, t);
        g.resize(8, [0.0; 4]);
        d.resize(8, 0.0);
        let lv = levels(3, 2);
        let coarse = MgLevel {
            nx: 2,
            ny: 1,
            offset: 6,
            cells: 2,
        };
        mg_coarsen(&lv[0], &coarse, &mut g, &mut d);
        assert_eq!(g[6], [0.0, 3.0 + 4.0, 0.0, 0.0]);
        assert_eq!(g[7], [3.0 + 4.0, 0.0, 0.0, 0.0]);
        // 6 + 10 + 7.5 + 12.25 − 2 (1 + 2 + 5 + 6) = 7 + 0.5 + 0.25
        assert_eq!(d[6], 7.75);
        // 10 + 11.125 − 2 · 7 = 7 + 0.125
        assert_eq!(d[7], 7.125);
    }

    /// A random operator on an odd-sized grid (odd edges on every level), conductances spread
    /// over two decades as between freeboard and bed, outlet on top; its full hierarchy.
    fn random_hierarchy(seed: u64) -> (Vec<MgLevel>, Vec<[f32; 4]>, Vec<f32>) {
        let (nx, ny) = (13u32, 21u32);
        let mut rng = SplitMix64(seed);
        let mut link = || 10f32.powf(2.0 * rng.next_f64() as f32 - 1.0);
        let hs: Vec<f32> = (0..nx * ny).map(|_| link()).collect();
        let vs: Vec<f32> = (0..nx * ny).map(|_| link()).collect();
        let (mut g, mut d) = operator(
            nx,
            ny,
            |i, j| hs[(i + j * nx) as usize],
            |i, j| vs[(i + j * nx) as usize],
            |i| 2.0 * vs[i as usize],
        );
        let lv = levels(nx, ny);
        for l in 1..lv.len() {
            mg_coarsen(&lv[l - 1], &lv[l], &mut g, &mut d);
        }
        (lv, g, d)
    }

    fn apply_m(lv: &[MgLevel], g: &[[f32; 4]], d: &[f32], r: &[f32]) -> Vec<f64> {
        let n = total_cells(lv);
        let mut rhs = vec![0.0f32; n];
        rhs[..r.len()].copy_from_slice(r);
        let mut sol = vec![0.0f32; n];
        v_cycle(lv, g, d, &mut rhs, &mut sol);
        sol[..r.len()].iter().map(|&x| x as f64).collect()
    }

    /// CG needs M symmetric and positive definite: uᵀ M v = vᵀ M u and uᵀ M u > 0 for random u, v.
    /// M is symmetric in exact arithmetic; f32 rounding through ~6 levels of sums leaves an
    /// asymmetry of order 1e-6 of |u||M||v|, so 1e-4 of the product of norms bounds it.
    #[test]
    fn v_cycle_is_symmetric_and_positive_definite() {
        let (lv, g, d) = random_hierarchy(7);
        assert!(lv.len() >= 3, "test needs several levels");
        let n = lv[0].cells as usize;
        let mut rng = SplitMix64(11);
        let mut random = || -> Vec<f32> { (0..n).map(|_| rng.next_f64() as f32 - 0.5).collect() };
        let dot = |a: &[f32], b: &[f64]| a.iter().zip(b).map(|(x, y)| *x as f64 * y).sum::<f64>();
        let norm = |a: &[f32]| a.iter().map(|x| (*x as f64).powi(2)).sum::<f64>().sqrt();
        for _ in 0..5 {
            let (u, v) = (random(), random());
            let (mu, mv) = (apply_m(&lv, &g, &d, &u), apply_m(&lv, &g, &d, &v));
            let (uv, vu) = (dot(&u, &mv), dot(&v, &mu));
            let scale = norm(&u) * norm(&v) / d.iter().cloned().fold(f32::MAX, f32::min) as f64;
            assert!((uv - vu).abs() <= 1e-4 * scale, "uᵀMv = {uv}, vᵀMu = {vu}");
            assert!(dot(&u, &mu) > 0.0, "uᵀMu = {} not positive", dot(&u, &mu));
        }
    }
}
