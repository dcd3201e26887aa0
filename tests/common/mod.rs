//! Helpers shared by the integration tests (each test file includes this with `mod common;`).

use fluidbed::case::{load_case, Case};
use std::path::Path;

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

/// The bubbling bed at reduced size: 30 × 42 cells, 20 000 parcels, plus `extra` overrides.
#[allow(dead_code)] // not every test file uses it
pub fn reduced_bubbling_bed(extra: &[&str]) -> Case {
    let mut o = vec!["domain.nx=30", "domain.ny=42", "bed.parcels=20000"];
    o.extend_from_slice(extra);
    shipped_case("hernandez_bubbling.toml", &o)
}
