//! Physics: the pure rules the passes call on both backends (issue 28 groups them here).
//!
//! - [`closures`]: drag, g0, p_p, μp, λp, Θ, the MP-PIC τ and the limiter;
//! - [`packing`]: the packing correction's and the projection's shared rules and constants.
//!
//! The grid operators and the one interpolation kernel stay in `grid/`, next to the grid they
//! index.

pub mod closures;
pub mod packing;
