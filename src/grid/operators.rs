//! Operators on the staggered grid, named by what they compute and where it lands (decision
//! 0019: a third axis adds operators beside these, not copies). WGSL twins in
//! `shaders/pressure_gradient.wgsl`.

use super::Grid;

/// ∂p/∂x at x-face (i, j); zero on the walls (no flow through them). `correct`, `gather_advect`
/// and the stress budget use it; the WGSL twin is `shaders/pressure_gradient.wgsl`'s.
#[inline]
pub fn pressure_gradient_x(g: &Grid, pr: &[f32], i: usize, j: usize) -> f32 {
    if g.xface_on_side_wall(i) {
        0.0
    } else {
        (pr[g.cell(i, j)] - pr[g.cell(i - 1, j)]) / g.dx
    }
}

/// ∂p/∂y at y-face (i, j): the outlet face sees p = 0 half a cell above the top centres; the
/// bottom face repeats the first face above it (the outlet's in a one-row column), so parcels
/// on the distributor feel the same support as those just above. `correct` uses it at every face
/// above the distributor; the WGSL twin is `shaders/pressure_gradient.wgsl`'s.
#[inline]
pub fn pressure_gradient_y(g: &Grid, pr: &[f32], i: usize, j: usize) -> f32 {
    let j = j.max(1);
    if g.yface_is_outlet(j) {
        -pr[g.cell(i, j - 1)] / (0.5 * g.dy)
    } else {
        (pr[g.cell(i, j)] - pr[g.cell(i, j - 1)]) / g.dy
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// p = a·x + b·y at the centres: the interior faces see a and b (exact for a linear field, up
    /// to f32 rounding of values of order 10², so 1e-3 relative), the side walls 0, the outlet
    /// face the drop to p = 0 half a cell above the top centres, the distributor face its
    /// neighbour's.
    #[test]
    fn pressure_gradient_at_faces() {
        let g = Grid::new(4, 3, 0.4, 0.3, 0.01);
        let (a, b) = (-50.0f32, -900.0f32);
        let mut p = vec![0.0f32; g.n_cells()];
        for j in 0..g.ny {
            for i in 0..g.nx {
                let (x, y) = g.cell_centre(i, j);
                p[g.cell(i, j)] = 400.0 + a * x + b * y;
            }
        }
        let close = |got: f32, want: f32| (got - want).abs() <= 1e-3 * want.abs().max(1.0);
        for j in 0..g.ny {
            assert_eq!(pressure_gradient_x(&g, &p, 0, j), 0.0);
            assert_eq!(pressure_gradient_x(&g, &p, g.nx, j), 0.0);
            for i in 1..g.nx {
                assert!(close(pressure_gradient_x(&g, &p, i, j), a));
            }
        }
        for i in 0..g.nx {
            for j in 1..g.ny {
                assert!(close(pressure_gradient_y(&g, &p, i, j), b));
            }
            let top = p[g.cell(i, g.ny - 1)];
            assert!(close(
                pressure_gradient_y(&g, &p, i, g.ny),
                -top / (0.5 * g.dy)
            ));
            assert_eq!(
                pressure_gradient_y(&g, &p, i, 0),
                pressure_gradient_y(&g, &p, i, 1)
            );
        }
    }
}
