//! Skipping what a scene does not need (issue 13) changes nothing the model uses: the same
//! steps with every skip on (`Skips::ALL`, the default) and with one skip off
//! (`Skips::all_but`), on the CPU and on the GPU, give identical parcels, fields and step
//! reports, bit for bit, except for the fields named per skip, which the model does not read.
//!
//! - stress rows: the stress pass above the highest row holding solids (plus one row, and the
//!   rows the previous pass needed). Those cells and faces have εp = 0, and the full pass gives
//!   them values that do not depend on anything else (Θ = θmin, zero stress and a_int), so the
//!   values they keep are the full pass's. No field excluded.
//! - model terms: off, every model computes what `ktgf-stress` does. Excluded, by name, where
//!   the model leaves them at zero and the full work stores values: `granular_temperature`,
//!   `solids_shear_viscosity`, `solids_bulk_viscosity` (`mppic`), the two viscosities
//!   (`ktgf-pressure`); the test also checks that they do differ (the work was done).
//! - second scatter: off, the packing move and the second scatter run even when the packing
//!   solve took no iteration. Excluded: `packing_velocity_x`, `packing_velocity_y` (the skipped
//!   move leaves the last correction's face velocities there; nothing reads them before the
//!   next move rewrites them). The test checks that such a step happened.
//! - interpolation rows (GPU only; the CPU gathers from the fields with no preparation): the
//!   textures `gather_prepare` fills are not part of the state, so no field is excluded; the
//!   test reads back the rows it covered.
//!
//! The scene exercises both directions of the row bounds: the reduced bubbling bed (its
//! freeboard above 0.3 m is more than half the grid), plus a few parcels thrown up near the
//! outlet, which leave the domain within a few steps, so the highest occupied row drops from
//! the top of the grid to the bed in one step (the rows it leaves must be reset to the empty
//! values), and a few falling through the freeboard (the bound moves down row by row).
//!
//! On the GPU the test also reads back the rows each stress pass and each `gather_prepare`
//! covered (the device computes them), so a bound that did not skip would fail too.
//!
//! The GPU half skips (with a printed line) when no adapter exists, unless
//! FLUIDBED_REQUIRE_GPU=1.

use fluidbed::backend::{Backend, Skips};
use fluidbed::cpu::stress::{occupied_rows, stress_rows_needed};
use fluidbed::cpu::CpuBackend;
use fluidbed::gpu::buffers::read_vec;
use fluidbed::gpu::stress::{ROWS_GATHER, ROWS_STRESS, ROWS_WORDS};
use fluidbed::gpu::{require_gpu_or_skip, GpuBackend};
use fluidbed::init::seed_parcels;
use fluidbed::io::case::Case;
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

/// The state after one step: the occupied rows, the packing solve's iterations, the whole
/// state.
struct Step {
    occupied: usize,
    packing_iterations: u32,
    /// Whether the step ran `packing_move` (and so the second scatter), from the backend's
    /// pass timers (None where the backend has none).
    moved: Option<bool>,
    parcels: Parcels,
    fields: Fields,
}

/// The rows a step's passes covered, where the backend can tell: the stress pass's cell rows
/// and `gather_prepare`'s y-face rows.
#[derive(Debug, PartialEq, Eq)]
struct Covered {
    stress: usize,
    gather: usize,
}

/// Step a solver with these skips, recording the state after each step and checking the
/// rows the passes covered against the bounds' rules where the backend reports them.
fn run<B: Backend>(
    case: &Case,
    mut backend: B,
    skips: Skips,
    covered: impl Fn(&B) -> Option<Covered>,
) -> Vec<Step> {
    backend.set_skips(skips);
    let g = case_grid(case);
    let mut s = Solver::new(case, backend, &scene(case)).unwrap();
    // Pass timers name the passes each step ran (timing changes no result).
    let timed = s.backend.enable_profiling().is_ok();
    if timed {
        s.backend.take_pass_times().unwrap();
    }
    let mut needed_last = g.ny;
    (0..STEPS)
        .map(|_| {
            let report = s.step().unwrap();
            let moved = timed.then(|| {
                s.backend
                    .take_pass_times()
                    .unwrap()
                    .iter()
                    .any(|(pass, _)| *pass == "packing_move")
            });
            let (parcels, fields) = common::download(&mut s.backend);
            // The fields' εp is the one the stress pass and the gather saw (the gather moves
            // only parcels).
            let occupied = occupied_rows(&g, &fields);
            let needed = stress_rows_needed(&g, occupied);
            if let Some(rows) = covered(&s.backend) {
                let want = Covered {
                    stress: if skips.stress_rows {
                        needed.max(needed_last)
                    } else {
                        g.ny
                    },
                    gather: if skips.interpolation_rows {
                        (occupied + 1).min(g.ny + 1)
                    } else {
                        g.ny + 1
                    },
                };
                assert_eq!(rows, want, "rows the passes covered, step {}", s.steps);
            }
            needed_last = needed;
            Step {
                occupied,
                packing_iterations: report.packing.iterations,
                moved,
                parcels,
                fields,
            }
        })
        .collect()
}

/// The GPU's `ROWS_STRESS` and `ROWS_GATHER` words: the rows its last stress pass and
/// `gather_prepare` covered.
fn gpu_rows_covered(b: &GpuBackend) -> Option<Covered> {
    let words: Vec<u32> =
        read_vec(&b.ctx, b.buffers.buffer("stress_rows"), ROWS_WORDS as usize).unwrap();
    Some(Covered {
        stress: words[ROWS_STRESS as usize] as usize,
        gather: words[ROWS_GATHER as usize] as usize,
    })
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

/// The names of the field members whose bytes differ.
fn differing_fields(a: &Fields, b: &Fields) -> Vec<&'static str> {
    Fields::MEMBERS
        .iter()
        .zip(a.member_bytes().into_iter().zip(b.member_bytes()))
        .filter(|(_, (x, y))| x != y)
        .map(|(m, _)| m.name)
        .collect()
}

/// One skip's check: with and without it, the runs agree bit for bit at every step but in
/// the `excluded` fields; those that `must_differ` names differed at some step (the full
/// work stored values there, so it was done).
fn check_equal(
    label: &str,
    skipped: &[Step],
    full: &[Step],
    excluded: &[&str],
    must_differ: &[&str],
) {
    let mut differed: Vec<&str> = Vec::new();
    for (step, (a, b)) in skipped.iter().zip(full).enumerate() {
        assert!(
            canonical(&a.parcels) == canonical(&b.parcels),
            "{label}: step {}: parcels differ with skipping",
            step + 1
        );
        assert_eq!(
            a.packing_iterations,
            b.packing_iterations,
            "{label}: step {}: packing iterations",
            step + 1
        );
        for name in differing_fields(&a.fields, &b.fields) {
            assert!(
                excluded.contains(&name),
                "{label}: step {}: {name} differs with skipping",
                step + 1
            );
            if !differed.contains(&name) {
                differed.push(name);
            }
        }
    }
    for name in must_differ {
        assert!(
            differed.contains(name),
            "{label}: {name} never differed: was the full work done? (differed: {differed:?})"
        );
    }
}

/// The scene moved the row bound both ways: it starts at the top of the grid, drops by more
/// than one row in a step, and stays well below the top (so rows were skipped).
fn check_bound_moved(label: &str, ny: usize, skipped: &[Step]) {
    let rows: Vec<usize> = skipped.iter().map(|s| s.occupied).collect();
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

/// Each model with the limiter and the implicit correction, whose move the second-scatter skip
/// is about (the paper beds' projection has no correction to skip).
fn models() -> Vec<(&'static str, Case)> {
    ["ktgf-stress", "ktgf-pressure", "mppic"]
        .into_iter()
        .map(|m| (m, format!("model.stress={m}")))
        .map(|(m, set)| (m, common::reduced_bubbling_bed_with_limiter(&[&set])))
        .chain([(
            "mppic, explicit packing",
            common::reduced_bubbling_bed_with_limiter(&[
                "model.stress=mppic",
                "numerics.packing=explicit",
            ]),
        )])
        .collect()
}

/// The fields the model-terms skip leaves at zero and the full work fills, per model.
fn model_terms_fields(label: &str) -> &'static [&'static str] {
    if label.starts_with("mppic") {
        &[
            "granular_temperature",
            "solids_shear_viscosity",
            "solids_bulk_viscosity",
        ]
    } else if label == "ktgf-pressure" {
        &["solids_shear_viscosity", "solids_bulk_viscosity"]
    } else {
        &[]
    }
}

/// The packing face velocities: the skipped move leaves the last one's.
const PACKING_VELOCITIES: [&str; 2] = ["packing_velocity_x", "packing_velocity_y"];

/// Every skip with every model it concerns, on one backend: `make` builds a fresh backend,
/// `covered` reads the rows its passes covered.
fn check_every_skip<B: Backend>(
    backend_label: &str,
    make: impl Fn(&Params) -> Option<B>,
    covered: impl Fn(&B) -> Option<Covered> + Copy,
    skip_names: &[&str],
) {
    for (label, case) in models() {
        let params = Params::from_case(&case, &case_grid(&case));
        let Some(b) = make(&params) else {
            return;
        };
        let all = run(&case, b, Skips::ALL, covered);
        check_bound_moved(&format!("{backend_label}, {label}"), case.domain.ny, &all);
        for &name in skip_names {
            let implicit = case.numerics.packing == fluidbed::io::case::Packing::Implicit;
            if name == "second-scatter" && !implicit {
                continue;
            }
            let skips = Skips::all_but(name).unwrap();
            let full = run(&case, make(&params).unwrap(), skips, covered);
            let tag = format!("{backend_label}, {label}, without the {name} skip");
            let (excluded, must_differ): (&[&str], &[&str]) = match name {
                "model-terms" => (model_terms_fields(label), model_terms_fields(label)),
                "second-scatter" => (&PACKING_VELOCITIES, &[]),
                _ => (&[], &[]),
            };
            check_equal(&tag, &all, &full, excluded, must_differ);
            if name == "second-scatter" {
                assert!(
                    all.iter().any(|s| s.packing_iterations == 0),
                    "{tag}: no step had a packing solve without iterations (nothing skipped)"
                );
                // The switch does its work: with the skip every step moves exactly when its
                // solve iterated; without it every step moves.
                for (k, (a, f)) in all.iter().zip(&full).enumerate() {
                    if let (Some(a_moved), Some(f_moved)) = (a.moved, f.moved) {
                        assert_eq!(a_moved, a.packing_iterations > 0, "{tag}: step {}", k + 1);
                        assert!(f_moved, "{tag}: step {} skipped the move", k + 1);
                    }
                }
                // Why the move changes no bit: where the solve took no iteration, the full
                // run's correction velocity u_c is exactly zero at every face.
                for (k, s) in full.iter().enumerate() {
                    let f = &s.fields;
                    if s.packing_iterations == 0 {
                        let moved = f.packing_velocity_x.iter().chain(&f.packing_velocity_y);
                        let largest = moved.fold(0.0f32, |m, u| m.max(u.abs()));
                        assert_eq!(
                            largest,
                            0.0,
                            "{tag}: step {}: u_c without iterations",
                            k + 1
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn each_skip_changes_nothing_the_model_uses_on_the_cpu() {
    check_every_skip(
        "cpu",
        |p| Some(CpuBackend::new(*p)),
        |_| None,
        &["stress-rows", "model-terms", "second-scatter"],
    );
}

#[test]
fn each_skip_changes_nothing_the_model_uses_on_the_gpu() {
    check_every_skip(
        "gpu",
        |p| {
            let ctx = require_gpu_or_skip("each_skip_changes_nothing_the_model_uses_on_the_gpu")?;
            Some(GpuBackend::new(ctx, p).expect("GPU backend builds"))
        },
        gpu_rows_covered,
        &Skips::NAMES,
    );
}
