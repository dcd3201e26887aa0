// pressure_gradient.wgsl — ∂p/∂n at the faces, for the passes that bind `pressure` as an
// array<f32> (correct.wgsl, gather_advect.wgsl): composed after common.wgsl, it declares no
// binding and no entry point of its own. CPU twins: src/grid/operators.rs
// pressure_gradient_x, pressure_gradient_y.

// ∂p/∂x at x-face (i, j); zero on the walls.
fn pressure_gradient_x(i: u32, j: u32) -> f32 {
    if (xface_on_side_wall(i)) {
        return 0.0;
    }
    return (pressure[cell(i, j)] - pressure[cell(i - 1u, j)]) / params.dx;
}

// ∂p/∂y at y-face (i, j): the outlet sees p = 0 half a cell above the top centres; the bottom
// face repeats the first face above it (the outlet's in a one-row column).
fn pressure_gradient_y(i: u32, j_face: u32) -> f32 {
    let j = max(j_face, 1u);
    if (yface_is_outlet(j)) {
        return -pressure[cell(i, j - 1u)] / (0.5 * params.dy);
    }
    return (pressure[cell(i, j)] - pressure[cell(i, j - 1u)]) / params.dy;
}
