//! Helpers shared by the integration tests (each test file includes this with `mod common;`).
//!
//! - [`backends`]: the backend factory the verification suite is written over (`cpu`, `gpu`);
//! - [`compare`]: GPU-against-CPU comparisons of arrays (relative bound, ulps, `flat`);
//! - [`rng`]: the seeded test RNG;
//! - [`wgsl_harness`]: the shipped WGSL closures evaluated on the device, one entry point each;
//! - here: cases from `cases/`, the reduced bubbling bed, `download`, temporary output folders.
//!
//! Not every test file uses every helper, hence the `dead_code` allowances.

#![allow(dead_code)]

pub mod backends;
pub mod compare;
pub mod rng;
pub mod wgsl_harness;

use fluidbed::backend::Backend;
use fluidbed::io::case::{load_case, Case};
use fluidbed::state::{Fields, Parcels};
use std::path::{Path, PathBuf};

/// The small column the command-line tests run: 10 × 20 cells of 1 cm, a 0.08 m bed of 2 000
/// parcels at 0.55, gas at 0.5 m/s; `name` and the sections after `[bed]` (`rest`) are the test's.
pub fn small_column_case(name: &str, rest: &str) -> String {
    const HEAD: &str = r#"[domain]
width = 0.1
height = 0.2
depth = 0.005
nx = 10
ny = 20
[gas]
inlet_velocity = 0.5
[particles]
diameter = 500e-6
density = 2660.0
[bed]
height = 0.08
solids_fraction = 0.55
parcels = 2000
"#;
    format!("name = \"{name}\"\n{HEAD}{rest}")
}

/// A CG's limits: relative tolerance, iteration cap, iterations between convergence checks.
pub fn cg(
    tolerance: f32,
    max_iterations: u32,
    check_interval: u32,
) -> fluidbed::numerics::CgLimits {
    fluidbed::numerics::CgLimits {
        tolerance,
        max_iterations,
        check_interval,
    }
}

/// A case from `cases/` with `--set`-style overrides.
pub fn shipped_case(name: &str, overrides: &[&str]) -> Case {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    load_case(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("cases")
            .join(name),
        &o,
    )
    .unwrap_or_else(|e| panic!("cases/{name} with {overrides:?}: {e}"))
}

/// The guard the whole-run and correction tests were written against: the shared limiter from
/// 0.95 εmax with the implicit correction, instead of the paper beds' projection at εmax, and
/// the limiter's Ps = 100 Pa of the cases then (they ship 10 Pa since docs/decisions/0024).
pub const LIMITER: [&str; 4] = [
    "model.limiter_threshold=0.95",
    "numerics.packing_projection=false",
    "numerics.packing_projection_operator=faces",
    "model.mppic_pressure=100",
];

/// [`reduced_bubbling_bed`] with the [`LIMITER`] as its guard.
pub fn reduced_bubbling_bed_with_limiter(extra: &[&str]) -> Case {
    let mut o = LIMITER.to_vec();
    o.extend_from_slice(extra);
    reduced_bubbling_bed(&o)
}

/// The bubbling bed at reduced size: 30 × 42 cells, 20 000 parcels, plus `extra` overrides.
pub fn reduced_bubbling_bed(extra: &[&str]) -> Case {
    let mut o = vec!["domain.nx=30", "domain.ny=42", "bed.parcels=20000"];
    o.extend_from_slice(extra);
    shipped_case("hernandez_bubbling.toml", &o)
}

/// A backend's whole state, read back.
pub fn download(b: &mut dyn Backend) -> (Parcels, Fields) {
    let mut p = Parcels::default();
    let mut f = Fields::default();
    b.download(&mut p, &mut f).unwrap();
    (p, f)
}

/// A fresh path under the system temporary folder, unique to this test process and `tag`
/// (`fluidbed-<tag>-<pid>`); anything a previous run left there is removed. The folder itself
/// is not created: the binary under test creates its output folder.
pub fn temp_out_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fluidbed-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}
