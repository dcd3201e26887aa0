//! The numerical-method choices the solver and both backends run with, each the value of a
//! `[numerics]` key of the case format (`crate::case` reads them under these names and
//! re-exports them), so a backend depends on the method, not on the case file.

use serde::{Deserialize, Serialize};

/// Preconditioner of the pressure CG (the `[numerics] cg_preconditioner` key).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Preconditioner {
    /// Diagonal scaling.
    Jacobi,
    /// One multigrid V-cycle (`crate::multigrid`).
    Multigrid,
}

/// How over-packing is prevented (the `[numerics] packing` key).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Packing {
    /// The packing stress (the MP-PIC τ for `mppic`, the limiter for the KTGF models) enters
    /// through an implicit grid solve for the solids fraction and a correction velocity (SPEC
    /// §3.3, after OpenFOAM's `PackingModels::Implicit`); Δt is free of its stiffness.
    Implicit,
    /// The packing stress is differentiated explicitly like the rest of the stress, bounded by
    /// the stress-wave and packing-approach limits on Δt and by `max_stress_acceleration`.
    Explicit,
}
