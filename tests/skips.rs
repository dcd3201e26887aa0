//! Skipping what a scene does not need (issue 13) changes no bit: the same steps with
//! `Backend::set_skip_empty(true)` (the default) and `false`, on the CPU and on the GPU, give
//! identical parcels, fields and step reports.
//!
//! What is skipped: the stress pass above the highest row holding solids (plus one row, and the
//! rows the previous pass needed). Those cells and faces have εp = 0, and the full pass gives
//! them values that do not depend on anything else (Θ = θmin, zero stress and a_int), so the
//! values they keep are the full pass's bit for bit; no tolerance is needed.
//!
//! The scene exercises both directions of the bound: the reduced bubbling bed (its freeboard
//! above 0.3 m is more than half the grid), plus a few parcels thrown up near the outlet,
//! which leave the domain within a few steps, so the highest occupied row drops from the top
//! of the grid to the bed in one step (the rows it leaves must be reset to the empty values),
//! and a few falling through the freeboard (the bound moves down row by row).
//!
//! On the GPU the test also reads back the rows each stress pass covered (the device computes
//! them), so a bound that did not skip would fail too.
//!
//! The GPU half skips (with a printed line) when no adapter exists, unless
//! FLUIDBED_REQUIRE_GPU=1.

use fluidbed::backend::Backend;
use fluidbed::case::Case;
use fluidbed::cpu::stress::{occupied_rows, stress_rows_needed};
use fluidbed::cpu::CpuBackend;
use fluidbed::gpu::buffers::read_vec;
use fluidbed::gpu::stress::{ROWS_STRESS, ROWS_WORDS};
use fluidbed::gpu::{require_gpu_or_skip, GpuBackend};
use fluidbed::init::seed_parcels;
use fluidbed::params::Params;
use fluidbed::solver::{case_grid, Solver};
use fluidbed::state::{Fields, Parcels};

mod common;

const STEPS: usize = 30;

/// The seeded bed with parcels moved into the freeboard: every 500th thrown up from just
/// below the outlet, every 500th (offset) falling from 0.55 m.
fn scene(case: &Case) -> Parcels {
    let mut p = seed_parcels(case);
    let (w, h) = (case.domain.width as f32, case.domain.height as f32);
    for k in (0..p.len()).step_by(500) {
        let x = w * ((k / 500) as f32 * 0.37).fract();
        p.pos[k] = [x, h - 0.004];
        p.vel[k] = [0.0, 3.0];
        if k + 250 < p.len() {
            p.pos[k + 250] = [x, 0.45];
            p.vel[k + 250] = [0.0, -2.0];
        }
    }
    p
}

/// Step a solver, recording after each step the occupied rows and the whole state; `covered`
/// says how many rows the step's stress pass covered, where the backend can tell.
fn run<B: Backend>(
    case: &Case,
    mut backend: B,
    skip: bool,
    covered: impl Fn(&B) -> Option<usize>,
) -> Vec<(usize, Parcels, Fields)> {
    backend.set_skip_empty(skip);
    let g = case_grid(case);
    let mut s = Solver::new(case, backend, &scene(case)).unwrap();
    let mut needed_last = g.ny;
    (0..STEPS)
        .map(|_| {
            s.step().unwrap();
            let (p, f) = common::download(&mut s.backend);
            // The fields' εp is the one the stress pass saw (the gather moves only parcels).
            let occupied = occupied_rows(&g, &f);
            let needed = stress_rows_needed(&g, occupied);
            if let Some(rows) = covered(&s.backend) {
                let want = if skip { needed.max(needed_last) } else { g.ny };
                assert_eq!(rows, want, "rows the stress pass covered, step {}", s.steps);
            }
            needed_last = needed;
            (occupied, p, f)
        })
        .collect()
}

/// The GPU's `ROWS_STRESS` word: the rows its last stress pass covered.
fn gpu_rows_covered(b: &GpuBackend) -> Option<usize> {
    let words: Vec<u32> =
        read_vec(&b.ctx, b.buffers.buffer("stress_rows"), ROWS_WORDS as usize).unwrap();
    Some(words[ROWS_STRESS as usize] as usize)
}

/// The parcels in a canonical order (by the bits of every member): the GPU sort orders the
/// parcels within one cell by atomic order, which changes no result but the array order.
fn canonical(p: &Parcels) -> Vec<[u32; 6]> {
    let mut v: Vec<[u32; 6]> = (0..p.len())
        .map(|k| {
            let ([x, y], [u, w]) = (p.pos[k], p.vel[k]);
            let b = [x, y, u, w, p.drag[k]].map(f32::to_bits);
            [b[0], b[1], b[2], b[3], b[4], p.alive[k]]
        })
        .collect();
    v.sort_unstable();
    v
}

/// The first member of either state whose bytes differ, by name.
fn first_difference(a: &(usize, Parcels, Fields), b: &(usize, Parcels, Fields)) -> Option<String> {
    if canonical(&a.1) != canonical(&b.1) {
        return Some("parcels".into());
    }
    Fields::MEMBERS
        .iter()
        .zip(a.2.member_bytes().into_iter().zip(b.2.member_bytes()))
        .find(|(_, (x, y))| x != y)
        .map(|(m, _)| m.name.to_string())
}

/// The skipped and the full run agree bit for bit at every step, and the scene moved the bound
/// both ways: it starts at the top of the grid, drops by more than one row in a step, and
/// stays well below the top (so rows were skipped).
fn check(
    label: &str,
    ny: usize,
    skipped: &[(usize, Parcels, Fields)],
    full: &[(usize, Parcels, Fields)],
) {
    for (step, (a, b)) in skipped.iter().zip(full).enumerate() {
        if let Some(name) = first_difference(a, b) {
            panic!("{label}: step {}: {name} differs with skipping", step + 1);
        }
    }
    let rows: Vec<usize> = skipped.iter().map(|s| s.0).collect();
    assert_eq!(
        rows[0], ny,
        "{label}: the thrown parcels start in the top row: {rows:?}"
    );
    assert!(
        rows.windows(2).any(|w| w[1] + 1 < w[0]),
        "{label}: the bound never dropped by more than one row: {rows:?}"
    );
    assert!(
        *rows.last().unwrap() < ny * 3 / 4,
        "{label}: the freeboard was not skipped: {rows:?}"
    );
}

fn models() -> Vec<(&'static str, Case)> {
    ["ktgf-stress", "ktgf-pressure", "mppic"]
        .into_iter()
        .map(|m| (m, format!("model.stress={m}")))
        .map(|(m, set)| (m, common::reduced_bubbling_bed(&[&set])))
        .chain([(
            "mppic, explicit packing",
            common::reduced_bubbling_bed(&["model.stress=mppic", "numerics.packing=explicit"]),
        )])
        .collect()
}

#[test]
fn skipping_changes_no_bit_on_the_cpu() {
    for (label, case) in models() {
        let params = Params::from_case(&case, &case_grid(&case));
        let skipped = run(&case, CpuBackend::new(params), true, |_| None);
        let full = run(&case, CpuBackend::new(params), false, |_| None);
        check(&format!("cpu, {label}"), case.domain.ny, &skipped, &full);
    }
}

#[test]
fn skipping_changes_no_bit_on_the_gpu() {
    for (label, case) in models() {
        let params = Params::from_case(&case, &case_grid(&case));
        let gpu = || {
            let ctx = require_gpu_or_skip("skipping_changes_no_bit_on_the_gpu")?;
            Some(GpuBackend::new(ctx, &params).expect("GPU backend builds"))
        };
        let (Some(a), Some(b)) = (gpu(), gpu()) else {
            return;
        };
        let skipped = run(&case, a, true, gpu_rows_covered);
        let full = run(&case, b, false, gpu_rows_covered);
        check(&format!("gpu, {label}"), case.domain.ny, &skipped, &full);
    }
}
