//! The conjugate gradients' stopping rule, shared by both backends: the CPU solve
//! (`crate::cpu::pressure_solve`) calls [`stopping_residual`]; the GPU's
//! (`src/step/pressure_solve/pressure_solve.wgsl` `start_scalars`) reads `ROUNDOFF_FLOOR_EPS` =
//! [`ROUNDOFF_FLOOR`] · ε32 from the generated prelude (`crate::gpu::interface`).

/// Round-off floor factor: the residual of an f32 operator applied to p cannot be resolved below
/// about ε32 ‖|A||p|‖ ≈ 2 ε32 ‖D p‖ (D the diagonal); iterating past a few times that refines
/// noise, not the solution. The stopping test is ‖r‖ ≤ max(tol ‖b‖, FLOOR · ε32 ‖D p₀‖).
pub const ROUNDOFF_FLOOR: f32 = 8.0;

/// The residual norm at which a solve stops (shared by both backends).
pub fn stopping_residual(tol: f32, b_norm: f64, diag_p_norm: f64) -> f64 {
    (tol as f64 * b_norm).max(ROUNDOFF_FLOOR as f64 * f32::EPSILON as f64 * diag_p_norm)
}
