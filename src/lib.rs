//! fluidbed: a Dense Discrete Phase Model (hybrid Lagrangian–Eulerian) solver for bubbling
//! fluidized beds, with the solid stress from the kinetic theory of granular flow.
//!
//! See `docs/architecture.md` for the passes, the modules and the data layout.

pub mod analysis;
pub mod backend;
pub mod bench;
pub mod cg;
pub mod cli;
pub mod cpu;
pub mod error;
pub mod gpu;
pub mod grid;
pub mod init;
pub mod io;
pub mod multigrid;
pub mod numerics;
pub mod params;
pub mod physics;
pub mod record;
pub mod run;
pub mod solver;
pub mod state;
pub mod step;
pub mod wgsl;

pub use error::{Error, Result};
