//! Steady stepping holds the process memory flat on the GPU backend: every pass, dispatched
//! over and over, adds nothing to the resident memory.
//!
//! lavapipe (Mesa 22.3, CI's adapter) specialises a kernel whose branch or loop bound reads only
//! uniform values: at every dispatch it compiles the kernel again with those values inlined and
//! keeps the old code, 0.3–0.7 MB a dispatch for the large kernels (docs/decisions/0025). A full
//! run of 16 000 steps then needs more memory than the machine has. The kernels read such
//! values from the storage copy of the parameters instead; this test fails when one does not.
//!
//! Linux only (reads /proc/self/statm); skips with a printed reason without an adapter, unless
//! FLUIDBED_REQUIRE_GPU=1.

use fluidbed::backend::Backend;
use fluidbed::gpu::{require_gpu_or_skip, GpuBackend};
use fluidbed::init::seed_parcels;
use fluidbed::io::case::{Case, Preconditioner};
use fluidbed::params::Params;
use fluidbed::solver::{case_grid, Solver};

mod common;

/// Resident memory of this process (KiB).
fn resident_kib() -> Option<u64> {
    let statm = std::fs::read_to_string("/proc/self/statm").ok()?;
    let pages: u64 = statm.split_whitespace().nth(1)?.parse().ok()?;
    Some(pages * 4)
}

/// Dispatches of each pass per measurement.
const CALLS: usize = 30;

/// Growth a pass may show over [`CALLS`] calls (KiB). A pass that keeps nothing added 0–40 KiB
/// here (the allocator's own slack); the smallest leak seen, `packing_correction` on the face
/// projection, added 1 264 KiB, and `gas_predictor` 8 700.
const ALLOWED_GROWTH_KIB: u64 = 768;

/// Each pass of `case`'s step, called [`CALLS`] times after a few steps: the resident memory
/// each pass added, by name.
fn growth_by_pass(case: &Case, test: &str) -> Option<Vec<(&'static str, u64)>> {
    resident_kib()?;
    let params = Params::from_case(case, &case_grid(case));
    let ctx = require_gpu_or_skip(test)?;
    let gpu = GpuBackend::new(ctx, &params).expect("GPU backend builds");
    let mut s = Solver::new(case, gpu, &seed_parcels(case)).unwrap();
    for _ in 0..5 {
        s.step().unwrap();
        s.backend.sample_statistics(0.3).unwrap();
    }
    let b = &mut s.backend;
    let limits = common::cg(1e-6, 20, 5);
    let pre = Preconditioner::Multigrid;
    let mut out = Vec::new();
    let mut measure = |name: &'static str, b: &mut GpuBackend, f: &dyn Fn(&mut GpuBackend)| {
        // One call first: its first dispatch compiles what later calls reuse.
        f(b);
        b.step_stats().unwrap();
        let before = resident_kib().unwrap();
        for _ in 0..CALLS {
            f(b);
        }
        b.step_stats().unwrap();
        let after = resident_kib().unwrap();
        out.push((name, after.saturating_sub(before)));
    };
    measure("sort_parcels", b, &|b| b.sort_parcels());
    measure("scatter", b, &|b| b.scatter());
    measure("stress", b, &|b| b.stress());
    measure("gas_predictor", b, &|b| b.gas_predictor());
    measure("pressure_assemble", b, &|b| b.pressure_assemble());
    measure("pressure_solve", b, &|b| {
        b.pressure_solve(limits, pre).unwrap();
    });
    measure("correct", b, &|b| b.correct());
    measure("packing_correction", b, &|b| {
        b.packing_correction(limits, pre).unwrap();
    });
    measure("packing_move", b, &|b| b.packing_move());
    measure("gather_advect", b, &|b| b.gather_advect());
    if params.packing_projection != 0 {
        measure("projection_pass", b, &|b| {
            b.projection_pass(limits, true).unwrap();
        });
        measure("projection_move", b, &|b| b.projection_move());
    }
    measure("sample_statistics", b, &|b| {
        b.sample_statistics(0.3).unwrap()
    });
    Some(out)
}

/// The resident memory is the process's: the tests measure one at a time.
static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn assert_flat(case: Case, test: &str) {
    let _alone = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let Some(growth) = growth_by_pass(&case, test) else {
        println!("{test}: skipped (no /proc/self/statm or no adapter)");
        return;
    };
    println!("{test}: KiB added by {CALLS} calls of each pass: {growth:?}");
    let grew: Vec<_> = growth
        .iter()
        .filter(|(_, kib)| *kib > ALLOWED_GROWTH_KIB)
        .collect();
    assert!(
        grew.is_empty(),
        "{test}: these passes grew the resident memory by more than {ALLOWED_GROWTH_KIB} KiB \
         over {CALLS} calls: {grew:?} (a branch on uniform parameters alone? see \
         docs/decisions/0025)"
    );
}

/// The paper beds' default: ktgf-stress, the projection on the parcel operator, van Leer.
#[test]
fn memory_flat_ktgf_stress_with_projection() {
    assert_flat(
        common::reduced_bubbling_bed(&["bed.parcels=4000"]),
        "memory_flat_ktgf_stress_with_projection",
    );
}

/// ktgf-pressure on the face projection with the packing correction.
#[test]
fn memory_flat_ktgf_pressure_face_projection() {
    assert_flat(
        common::reduced_bubbling_bed(&[
            "bed.parcels=4000",
            "model.stress=ktgf-pressure",
            "numerics.packing_projection_operator=faces",
        ]),
        "memory_flat_ktgf_pressure_face_projection",
    );
}

/// mppic on the shared limiter (implicit correction, no projection), upwind convection, a jet.
#[test]
fn memory_flat_mppic_limiter_jet() {
    let mut o = common::LIMITER.to_vec();
    o.extend_from_slice(&[
        "bed.parcels=4000",
        "model.stress=mppic",
        "numerics.convection=upwind",
        "domain.nx=30",
        "domain.ny=42",
    ]);
    assert_flat(
        common::shipped_case("kuipers_single_bubble.toml", &o),
        "memory_flat_mppic_limiter_jet",
    );
}
