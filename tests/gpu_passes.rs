//! Every GPU pass against its CPU twin on the same input (issue 3), plus the device CG on a
//! manufactured solution. The input is a realistic mid-run state: the reduced bubbling bed
//! (30 × 42 cells, 20 000 parcels) after 150 CPU steps with a short inflow ramp, so the bed is
//! moving, the limiter is active, Θ and the viscosities are non-zero and gas flows everywhere.
//!
//! Tolerances: both backends evaluate the same f32 formulas in the same order, but WGSL allows
//! pow/exp2/log2 a few ulp, sqrt and division 2.5 ulp (Vulkan precision rules), and the shader
//! compiler may fuse multiply-adds. One such step perturbs a value by ~1e-7 relative; the longest
//! chains here (Θ from a quadratic root through μp, λp, then a difference of neighbouring cells
//! divided by dx) stack ~10–100 of them, so cell fields are compared to 1e-5 of the field's
//! largest magnitude, and face accelerations (differences of near-equal stresses, which turn
//! the absolute error of the stress into an error of its gradient) to 1e-4 of theirs. The
//! compact viscous stencil's corner σxy (an average of four εpμp times two differences) and the
//! wall slip (one more closure evaluation) add a few steps to those chains, not a new kind.
//!
//! Skips (with a printed line) when no adapter exists, unless FLUIDBED_REQUIRE_GPU=1.

use fluidbed::backend::Backend;
use fluidbed::case::{Case, Preconditioner};
use fluidbed::cpu::CpuBackend;
use fluidbed::gpu::{require_gpu_or_skip, GpuBackend};
use fluidbed::init::seed_parcels;
use fluidbed::params::{
    inflow_ramps, Params, CONVECTION_UPWIND, CONVECTION_VAN_LEER, STRESS_KTGF_PRESSURE,
    STRESS_KTGF_STRESS, STRESS_MPPIC,
};
use fluidbed::solver::{case_grid, Solver};
use fluidbed::state::{Fields, Parcels, StepStats};

mod common;

use common::compare::{assert_close, assert_stat, flat};
use common::download;

fn reduced_bed() -> Case {
    common::reduced_bubbling_bed(&["gas.inflow_ramp_time=0.01"])
}

/// The state (and the Params of its last step) after `steps` CPU steps.
fn mid_run_state(steps: usize) -> (Case, Params, Parcels, Fields) {
    let case = reduced_bed();
    let be = CpuBackend::new(Params::from_case(&case, &case_grid(&case)));
    let mut s = Solver::new(&case, be, &seed_parcels(&case)).unwrap();
    for _ in 0..steps {
        s.step().unwrap();
    }
    let mut parcels = Parcels::default();
    let mut fields = Fields::new(&case_grid(&case));
    s.download(&mut parcels, &mut fields).unwrap();
    (case, s.params, parcels, fields)
}

/// Both backends loaded with the same state and parameters.
fn both(
    name: &str,
    params: &Params,
    parcels: &Parcels,
    fields: &Fields,
) -> Option<(CpuBackend, GpuBackend)> {
    let ctx = require_gpu_or_skip(name)?;
    let mut gpu = GpuBackend::new(ctx, params).expect("GPU backend builds");
    let mut cpu = CpuBackend::new(*params);
    for b in [&mut cpu as &mut dyn Backend, &mut gpu as &mut dyn Backend] {
        b.upload(parcels, fields).unwrap();
        b.set_params(params).unwrap();
    }
    Some((cpu, gpu))
}

/// The gas predictor run on both backends from one state: the CPU's fields, then the GPU's
/// (None where no adapter exists: `both` printed why).
fn gas_predicted_on_both(
    name: &str,
    params: &Params,
    parcels: &Parcels,
    fields: &Fields,
) -> Option<(Fields, Fields)> {
    let (mut cpu, mut gpu) = both(name, params, parcels, fields)?;
    cpu.gas_predictor();
    gpu.gas_predictor();
    Some((download(&mut cpu).1, download(&mut gpu).1))
}

/// The bounded granular temperature (`closures::bounded_granular_temperature` and its WGSL
/// twin) where its bound binds: the mid-run state at e = 0.999, where the unbounded balance runs
/// to Θ's cap in compressing dense cells. The CPU field must differ from the unbounded closure
/// in some cells (else this test would not reach the bound) and the GPU must match it.
#[test]
fn bounded_granular_temperature_matches_cpu_where_it_binds() {
    let (_, params, parcels, fields) = mid_run_state(150);
    let mut p = params;
    p.restitution = 0.999;
    p.stress_model = STRESS_KTGF_STRESS;
    let Some((mut cpu, mut gpu)) = both("bounded_theta", &p, &parcels, &fields) else {
        return;
    };
    cpu.stress();
    gpu.stress();
    let (_, fc) = download(&mut cpu);
    let (_, fg) = download(&mut gpu);
    let g = p.grid();
    let bound_binds = (0..g.n_cells())
        .filter(|&c| {
            let (i, j) = g.cell_ij(c);
            let eps = fields.solids_fraction[c];
            let grad = fluidbed::cpu::stress::solids_velocity_gradient(&p, &g, &fields, i, j);
            let g0 = fluidbed::closures::radial_distribution(eps, p.packing_limit, p.g0_max);
            let free = fluidbed::closures::algebraic_granular_temperature(
                eps,
                grad,
                fields.drag_coefficient[c],
                p.particle_density,
                p.particle_diameter,
                p.restitution,
                g0,
                p.theta_min,
                p.theta_max,
            );
            fc.granular_temperature[c] < free
        })
        .count();
    println!("the bound binds in {bound_binds} cells");
    assert!(bound_binds > 0, "no cell reaches the compression bound");
    // Same tolerance as the plain stress parity: the same f32 formulas, a few ulp apart.
    assert_close(
        "granular_temperature",
        &fc.granular_temperature,
        &fg.granular_temperature,
        1e-5,
    );
}

#[test]
fn stress_matches_cpu_for_all_three_models() {
    let (case, params, parcels, fields) = mid_run_state(150);
    for (model, implicit) in [STRESS_MPPIC, STRESS_KTGF_PRESSURE, STRESS_KTGF_STRESS]
        .into_iter()
        .flat_map(|m| [(m, 1), (m, 0)])
    {
        let mut p = params;
        p.stress_model = model;
        p.packing_implicit = implicit;
        let Some((mut cpu, mut gpu)) = both("stress", &p, &parcels, &fields) else {
            return;
        };
        cpu.stress();
        gpu.stress();
        let (sc, sg): (StepStats, StepStats) =
            (cpu.stress_stats().unwrap(), gpu.stress_stats().unwrap());
        let (_, fc) = download(&mut cpu);
        let (_, fg) = download(&mut gpu);
        println!("model {model}, implicit packing {implicit}");
        assert_close(
            "granular_temperature",
            &fc.granular_temperature,
            &fg.granular_temperature,
            1e-5,
        );
        assert_close(
            "isotropic_solid_stress",
            &fc.isotropic_solid_stress,
            &fg.isotropic_solid_stress,
            1e-5,
        );
        assert_close(
            "solids_shear_viscosity",
            &fc.solids_shear_viscosity,
            &fg.solids_shear_viscosity,
            1e-5,
        );
        assert_close(
            "solids_bulk_viscosity",
            &fc.solids_bulk_viscosity,
            &fg.solids_bulk_viscosity,
            1e-5,
        );
        assert_close(
            "stress_accel_x",
            &fc.stress_accel_x,
            &fg.stress_accel_x,
            1e-4,
        );
        assert_close(
            "stress_accel_y",
            &fc.stress_accel_y,
            &fg.stress_accel_y,
            1e-4,
        );
        assert_stat(
            "max_stress_wave_speed",
            sc.max_stress_wave_speed,
            sg.max_stress_wave_speed,
            1e-5,
        );
        assert_stat(
            "max_solids_viscosity",
            sc.max_solids_viscosity,
            sg.max_solids_viscosity,
            1e-5,
        );
        assert_stat(
            "max_packing_rate",
            sc.max_packing_rate,
            sg.max_packing_rate,
            1e-5,
        );
        if model == STRESS_KTGF_STRESS {
            assert!(
                sc.max_solids_viscosity > 0.0,
                "the test state must exercise the viscous stress"
            );
            // The compact stencil's side-wall corners (Johnson–Jackson with the wall slip in the
            // wall cells' strain) are compared too: some wall y-face must carry a viscous force.
            let g = case_grid(&case);
            let sheared_wall = (1..g.ny).any(|j| {
                [0, g.last_column()].into_iter().any(|i| {
                    let c = g.cell(i, j);
                    fc.solids_shear_viscosity[c] > 0.0
                        && fc.solids_velocity[c][1] != 0.0
                        && fc.granular_temperature[c] > p.theta_min
                })
            });
            assert!(sheared_wall, "the test state must exercise the wall shear");
        }
    }
}

#[test]
fn gas_predictor_and_pressure_assemble_match_cpu() {
    let (_, params, parcels, fields) = mid_run_state(150);
    let Some((mut cpu, mut gpu)) = both("gas_predictor", &params, &parcels, &fields) else {
        return;
    };
    cpu.gas_predictor();
    gpu.gas_predictor();
    let (_, fc) = download(&mut cpu);
    let (_, fg) = download(&mut gpu);
    assert_close(
        "gas_predicted_x",
        &fc.gas_predicted_x,
        &fg.gas_predicted_x,
        1e-5,
    );
    assert_close(
        "gas_predicted_y",
        &fc.gas_predicted_y,
        &fg.gas_predicted_y,
        1e-5,
    );
    assert_close(
        "pressure_coef_x",
        &fc.pressure_coef_x,
        &fg.pressure_coef_x,
        1e-5,
    );
    assert_close(
        "pressure_coef_y",
        &fc.pressure_coef_y,
        &fg.pressure_coef_y,
        1e-5,
    );
    // Assemble from the same predictor output on both (the CPU's), so only the assembly differs.
    let fields_cpu_pressure = fc.pressure.clone();
    cpu.upload(&parcels, &fc).unwrap();
    gpu.upload(&parcels, &fc).unwrap();
    cpu.pressure_assemble();
    gpu.pressure_assemble();
    let (_, fc) = download(&mut cpu);
    let (_, fg) = download(&mut gpu);
    // b is a divergence: a difference of face fluxes of size |u*|/dx that nearly cancel, so its
    // error is relative to the flux scale, not to max|b|; 1e-4 of max|b| covers it here.
    assert_close("pressure_rhs", &fc.pressure_rhs, &fg.pressure_rhs, 1e-4);
    assert_close("pressure_diag", &fc.pressure_diag, &fg.pressure_diag, 1e-5);
    // The CG's start, p extrapolated in time: pressure_previous keeps the uploaded p exactly,
    // and the extrapolation's increment p_start − p agrees to 1e-3 of its largest value (one
    // f32 ulp of a ~1 kPa pressure, a fused multiply-add or not, is ~1e-4 Pa against an
    // increment of up to 7 Pa a step here, mid-run; the test prints both).
    assert_eq!(
        fg.pressure_previous, fields_cpu_pressure,
        "pressure_previous"
    );
    assert_eq!(
        fc.pressure_previous, fields_cpu_pressure,
        "pressure_previous"
    );
    let increment = |f: &Fields| -> Vec<f32> {
        f.pressure
            .iter()
            .zip(&f.pressure_previous)
            .map(|(a, b)| a - b)
            .collect()
    };
    let (ic, ig) = (increment(&fc), increment(&fg));
    assert!(
        ic.iter().any(|d| d.abs() > 0.0),
        "mid-run the pressure changes from step to step, so the start must move"
    );
    assert_close("pressure start − p", &ic, &ig, 1e-3);
}

#[test]
fn correct_matches_cpu() {
    let (_, params, parcels, fields) = mid_run_state(150);
    let Some((mut cpu, mut gpu)) = both("correct", &params, &parcels, &fields) else {
        return;
    };
    cpu.correct();
    gpu.correct();
    let (sc, sg) = (cpu.step_stats().unwrap(), gpu.step_stats().unwrap());
    let (_, fc) = download(&mut cpu);
    let (_, fg) = download(&mut gpu);
    assert_close(
        "gas_velocity_x",
        &fc.gas_velocity_x,
        &fg.gas_velocity_x,
        1e-5,
    );
    assert_close(
        "gas_velocity_y",
        &fc.gas_velocity_y,
        &fg.gas_velocity_y,
        1e-5,
    );
    assert_stat("max_gas_speed", sc.max_gas_speed, sg.max_gas_speed, 1e-5);
}

#[test]
fn gather_advect_matches_cpu() {
    let (_, mut params, mut parcels, fields) = mid_run_state(150);
    // Exercise the rare statistics too: a speed cap low enough to bite on some parcels, and a
    // few parcels just below the outlet moving up, which leave in this gather.
    params.max_parcel_speed = 0.05;
    let h = params.dy * params.ny as f32;
    for k in 0..7 {
        parcels.pos[k][1] = h - 1e-6;
        parcels.vel[k] = [0.0, 0.04];
    }
    let Some((mut cpu, mut gpu)) = both("gather_advect", &params, &parcels, &fields) else {
        return;
    };
    cpu.gather_advect();
    gpu.gather_advect();
    let (sc, sg) = (cpu.step_stats().unwrap(), gpu.step_stats().unwrap());
    let (pc, _) = download(&mut cpu);
    let (pg, fg) = download(&mut gpu);
    // The GPU gather also adds the moved parcels to the next step's scatter sums: they must be
    // a scatter of the parcels it left, bit for bit (integer sums, same counts per parcel).
    let mut sums = vec![0i32; fg.accumulators.len()];
    fluidbed::cpu::scatter::scatter(&params, &pg, &mut sums);
    assert!(
        sums == fg.accumulators,
        "the gather's sums differ from a scatter of its parcels in {} of {} counts",
        sums.iter()
            .zip(&fg.accumulators)
            .filter(|(a, b)| a != b)
            .count(),
        sums.len()
    );
    assert_eq!(
        pc.alive, pg.alive,
        "the same parcels must leave through the outlet"
    );
    assert_eq!(sc.parcels_removed, sg.parcels_removed);
    assert_eq!(sc.parcels_speed_capped, sg.parcels_speed_capped);
    assert!(
        sc.parcels_removed > 0 && sc.parcels_speed_capped > 0,
        "the test should remove and cap parcels: removed {}, capped {}",
        sc.parcels_removed,
        sc.parcels_speed_capped
    );
    assert_eq!(sg.non_finite, 0);
    assert_close("parcel_vel", &flat(&pc.vel), &flat(&pg.vel), 1e-5);
    assert_close("parcel_drag", &pc.drag, &pg.drag, 1e-5);
    // Positions move by Δt·v (≤ 2e-4 s · a few m/s): their error is Δt times the velocity
    // error, far below one ulp of a position of ~0.1 m; compare the displacements.
    let disp = |p: &Parcels| -> Vec<f32> {
        p.pos
            .iter()
            .zip(&parcels.pos)
            .flat_map(|(a, b)| [a[0] - b[0], a[1] - b[1]])
            .collect()
    };
    assert_close("parcel displacement", &disp(&pc), &disp(&pg), 1e-4);
    assert_stat(
        "max_parcel_speed",
        sc.max_parcel_speed,
        sg.max_parcel_speed,
        1e-5,
    );
}

/// y = A x on the CPU in f64 (the exact operator of the f32 coefficients).
fn apply_f64(params: &Params, f: &Fields, x: &[f64]) -> Vec<f64> {
    let g = params.grid();
    let (ix2, iy2) = (
        1.0 / (g.dx as f64 * g.dx as f64),
        1.0 / (g.dy as f64 * g.dy as f64),
    );
    let mut y = vec![0.0; g.n_cells()];
    for j in 0..g.ny {
        for i in 0..g.nx {
            let c = g.cell(i, j);
            let mut s = f.pressure_diag[c] as f64 * x[c];
            if i > 0 {
                s -= f.pressure_coef_x[g.xface(i, j)] as f64 * ix2 * x[g.cell(i - 1, j)];
            }
            if i + 1 < g.nx {
                s -= f.pressure_coef_x[g.xface(i + 1, j)] as f64 * ix2 * x[g.cell(i + 1, j)];
            }
            if j > 0 {
                s -= f.pressure_coef_y[g.yface(i, j)] as f64 * iy2 * x[g.cell(i, j - 1)];
            }
            if j + 1 < g.ny {
                s -= f.pressure_coef_y[g.yface(i, j + 1)] as f64 * iy2 * x[g.cell(i, j + 1)];
            }
            y[c] = s;
        }
    }
    y
}

fn norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

/// Manufactured solution: the pressure matrix of the mid-run state (variable coefficients, a
/// Dirichlet outlet row, walls), p* = a field with a few cells per half-wave plus a linear
/// part, b = A p* in f64. (A very smooth p* has ‖A p*‖ ≪ ‖D p*‖ and its f32 residual floor, printed
/// below, would sit above the tolerance.)
/// From p = 0 the device CG must reach ‖b − A p‖ ≤ tol ‖b‖ (checked here in f64, independently
/// of what the device reports) and p must approach p*, with either preconditioner; multigrid
/// must need far fewer iterations than Jacobi (the reason it exists).
#[test]
fn device_cg_solves_a_manufactured_system() {
    let (_, params, parcels, mut fields) = mid_run_state(150);
    let g = params.grid();
    let mut exact = vec![0.0f64; g.n_cells()];
    for j in 0..g.ny {
        for i in 0..g.nx {
            let (x, y) = g.cell_centre(i, j);
            let (x, y) = (x as f64 / g.width() as f64, y as f64 / g.height() as f64);
            let pi = std::f64::consts::PI;
            exact[g.cell(i, j)] =
                1000.0 * (7.0 * pi * x).sin() * (5.0 * pi * y).cos() + 200.0 * (1.0 - y);
        }
    }
    let b = apply_f64(&params, &fields, &exact);
    fields.pressure_rhs = b.iter().map(|&v| v as f32).collect();
    fields.pressure.iter_mut().for_each(|p| *p = 0.0);
    let Some((mut cpu, mut gpu)) = both("device_cg", &params, &parcels, &fields) else {
        return;
    };
    // An f32 pressure cannot carry a residual below the rounding of p itself: |δp| ≤ ε/2 |p*|
    // per cell gives ‖A δp‖ up to ~ε ‖D p*‖ (D the diagonal), relative to ‖b‖:
    let dp: Vec<f64> = exact
        .iter()
        .zip(&fields.pressure_diag)
        .map(|(p, d)| p * *d as f64)
        .collect();
    let floor = f32::EPSILON as f64 * norm(&dp) / norm(&b);
    println!("f32 residual floor of this system: {floor:.3e}");
    let tol = 1e-6f32;
    let mut iterations = Vec::new();
    for (pc, k) in [
        (Preconditioner::Jacobi, 1u32),
        (Preconditioner::Jacobi, 8),
        (Preconditioner::Jacobi, 64),
        (Preconditioner::Multigrid, 1),
        (Preconditioner::Multigrid, 4),
        (Preconditioner::Multigrid, 64),
    ] {
        gpu.upload(&parcels, &fields).unwrap();
        let rep = gpu.pressure_solve(tol, 2000, k, pc).unwrap();
        iterations.push((pc, rep.iterations));
        let (_, fg) = download(&mut gpu);
        let p: Vec<f64> = fg.pressure.iter().map(|&v| v as f64).collect();
        let ap = apply_f64(&params, &fields, &p);
        let b32: Vec<f64> = fields.pressure_rhs.iter().map(|&v| v as f64).collect();
        let r: Vec<f64> = b32.iter().zip(&ap).map(|(b, a)| b - a).collect();
        let rel = norm(&r) / norm(&b32);
        let err: Vec<f64> = p.iter().zip(&exact).map(|(a, b)| a - b).collect();
        let rel_err = norm(&err) / norm(&exact);
        println!(
            "{pc:?}, check interval {k}: {} iterations, reported {:.3e}, true residual {rel:.3e}, error {rel_err:.3e}",
            rep.iterations, rep.relative_residual
        );
        assert!(rep.converged, "device CG did not converge: {rep:?}");
        // The recursively updated residual the device tests drifts from the true one by about
        // the f32 floor above; the true residual must be within tol plus twice that floor.
        let bound = tol as f64 + 2.0 * floor;
        assert!(
            rel <= bound,
            "true residual {rel:e} above tol + 2 × floor = {bound:e}"
        );
        // The error is at most κ times the residual; with a smooth p* it is far smaller.
        assert!(rel_err < 1e-3, "solution error {rel_err:e}");
        if k == 1 {
            let cpu_rep = {
                cpu.upload(&parcels, &fields).unwrap();
                cpu.pressure_solve(tol, 2000, k, pc).unwrap()
            };
            println!("cpu: {} iterations", cpu_rep.iterations);
            // Same algorithm, f32 vs f64 dot products: iteration counts agree to a few percent.
            let (a, c) = (rep.iterations as f64, cpu_rep.iterations as f64);
            assert!(
                (a - c).abs() <= 0.1 * c + 2.0,
                "gpu {a} vs cpu {c} iterations"
            );
        }
    }
    let count = |p: Preconditioner| iterations.iter().find(|(q, _)| *q == p).unwrap().1;
    let (jacobi, multigrid) = (
        count(Preconditioner::Jacobi),
        count(Preconditioner::Multigrid),
    );
    // Measured 127 vs 10 on lavapipe; a V-cycle costs about three Jacobi iterations, so below a
    // fifth of the count it pays for itself with room.
    assert!(
        5 * multigrid <= jacobi,
        "multigrid {multigrid} iterations vs Jacobi {jacobi}"
    );
}

#[test]
fn pressure_solve_matches_cpu_on_the_step_system() {
    let (_, params, parcels, fields) = mid_run_state(150);
    let Some((mut cpu, mut gpu)) = both("pressure_solve", &params, &parcels, &fields) else {
        return;
    };
    // Re-solve the last step's system from a perturbed start.
    let mut start = fields.clone();
    start
        .pressure
        .iter_mut()
        .enumerate()
        .for_each(|(k, p)| *p *= 1.0 + 0.01 * ((k % 7) as f32 - 3.0));
    for pc in [Preconditioner::Jacobi, Preconditioner::Multigrid] {
        cpu.upload(&parcels, &start).unwrap();
        gpu.upload(&parcels, &start).unwrap();
        let rc = cpu.pressure_solve(1e-6, 1000, 8, pc).unwrap();
        let rg = gpu.pressure_solve(1e-6, 1000, 8, pc).unwrap();
        println!("{pc:?}\ncpu {rc:?}\ngpu {rg:?}");
        assert!(rc.converged && rg.converged);
        // Same algorithm, f32 vs f64 dot products (and f32 rounding inside the V-cycle).
        let (a, c) = (rg.iterations as f64, rc.iterations as f64);
        assert!(
            (a - c).abs() <= 0.1 * c + 2.0,
            "{pc:?}: gpu {a} vs cpu {c} iterations"
        );
        let (_, fc) = download(&mut cpu);
        let (_, fg) = download(&mut gpu);
        // Both satisfy ‖r‖ ≤ 1e-6 ‖b‖; the pressure (≈ 4 kPa hydrostatic) then agrees to ~κ·1e-6
        // of its scale in the smooth part; 1e-4 of max |p| bounds it with room.
        assert_close("pressure", &fc.pressure, &fg.pressure, 1e-4);
    }
}

/// The packing correction (assemble, the CG on the packing system, the face velocity, the
/// parcel move) on both backends from the same mid-run state, for each model's packing stress,
/// as it is and with its densest cells packed past εmax (`closures::overpacked_stiffness`).
#[test]
fn packing_correction_matches_cpu() {
    let (_, params, parcels, plain) = mid_run_state(150);
    let mut packed = plain.clone();
    let mut densest: Vec<usize> = (0..packed.solids_fraction.len()).collect();
    densest.sort_by(|&a, &b| plain.solids_fraction[b].total_cmp(&plain.solids_fraction[a]));
    for (k, &c) in densest.iter().take(12).enumerate() {
        packed.solids_fraction[c] = params.packing_limit + 0.005 * (k + 1) as f32;
    }
    // Each column's top bed cell packed past εmax under an emptied cell: the free surface of a
    // packed layer, where the face carries no flux (`packed_layer_free_surface`).
    let mut surface = plain.clone();
    let (nx, ny) = (params.nx as usize, params.ny as usize);
    for i in 0..nx {
        if let Some(j) = (1..ny - 1)
            .rev()
            .find(|&j| plain.solids_fraction[i + j * nx] > 0.3)
        {
            surface.solids_fraction[i + j * nx] = params.packing_limit + 0.04;
            surface.solids_fraction[i + (j + 1) * nx] = 0.0;
        }
    }
    for (model, fields) in [
        (STRESS_MPPIC, &plain),
        (STRESS_KTGF_STRESS, &plain),
        (STRESS_MPPIC, &packed),
        (STRESS_KTGF_STRESS, &packed),
        (STRESS_MPPIC, &surface),
        (STRESS_KTGF_STRESS, &surface),
    ] {
        let fields_in = fields;
        let fields = fields.clone();
        let mut p = params;
        p.stress_model = model;
        let Some((mut cpu, mut gpu)) = both("packing_correction", &p, &parcels, &fields) else {
            return;
        };
        let pc = Preconditioner::Multigrid;
        let rc = cpu.packing_correction(1e-6, 1000, 4, pc).unwrap();
        let rg = gpu.packing_correction(1e-6, 1000, 4, pc).unwrap();
        println!("model {model}\ncpu {rc:?}\ngpu {rg:?}");
        assert!(rc.converged && rg.converged && rc.iterations > 0);
        cpu.packing_move();
        gpu.packing_move();
        let (sc, sg) = (cpu.step_stats().unwrap(), gpu.step_stats().unwrap());
        assert_eq!(sc.parcels_removed, sg.parcels_removed);
        let (pcpu, fc) = download(&mut cpu);
        let (pgpu, fg) = download(&mut gpu);
        // The system is assembled by the same f32 formulas (a few ulp apart at most).
        assert_close(
            "packing_stiffness",
            &fc.packing_stiffness,
            &fg.packing_stiffness,
            1e-5,
        );
        assert_close(
            "packing_coef_x",
            &fc.packing_coef_x,
            &fg.packing_coef_x,
            1e-5,
        );
        assert_close(
            "packing_coef_y",
            &fc.packing_coef_y,
            &fg.packing_coef_y,
            1e-5,
        );
        assert_close("packing_diag", &fc.packing_diag, &fg.packing_diag, 1e-5);
        if std::ptr::eq(fields_in, &surface) {
            // The surface faces are closed on both backends (zero, not a few ulp).
            let closed = |f: &Fields| {
                (nx..nx * ny)
                    .filter(|&k| {
                        let (a, b) = (fields.solids_fraction[k - nx], fields.solids_fraction[k]);
                        a > params.packing_limit && b == 0.0 && f.packing_coef_y[k] == 0.0
                    })
                    .count()
            };
            assert!(
                closed(&fc) >= nx / 2,
                "{} of {nx} surfaces closed",
                closed(&fc)
            );
            assert_eq!(closed(&fc), closed(&fg));
        }
        // Both solutions satisfy ‖r‖ ≤ 1e-6 ‖b‖ (b = εp ≲ 0.62): εp* agrees to ~κ·1e-6 of it.
        assert_close(
            "packing_fraction",
            &fc.packing_fraction,
            &fg.packing_fraction,
            1e-5,
        );
        // u_c is a difference of neighbouring εp* over h: the solutions' ~1e-7 absolute
        // disagreement becomes ~1e-7/Δεp* of the velocity where εp* is nearly flat.
        assert_close(
            "packing_velocity_x",
            &fc.packing_velocity_x,
            &fg.packing_velocity_x,
            1e-3,
        );
        assert_close(
            "packing_velocity_y",
            &fc.packing_velocity_y,
            &fg.packing_velocity_y,
            1e-3,
        );
        // The distributor faces carry the first interior faces' support, never a pull into it
        // (on both backends: bit for bit, a copy of the face above or zero).
        let nx = p.nx as usize;
        for f in [&fc, &fg] {
            for i in 0..nx {
                let above = f.packing_velocity_y[nx + i];
                assert_eq!(
                    f.packing_velocity_y[i],
                    above.max(0.0),
                    "distributor face {i}"
                );
            }
        }
        // εp is restored to εp_prev before the moved parcels are scattered again, so that
        // scatter keeps εp_prev at the last step's final εp (bit for bit: copies).
        assert_eq!(fc.solids_fraction_prev, fields.solids_fraction_prev);
        assert_eq!(fg.solids_fraction_prev, fields.solids_fraction_prev);
        // The scatter of the moved parcels: the positions below agree to 1e-6 of the domain,
        // which moves a parcel's fixed-point CIC weight (2^-15 of a cell) by at most one count.
        assert_close(
            "solids_fraction after the move",
            &fc.solids_fraction,
            &fg.solids_fraction,
            1e-4,
        );
        assert_ne!(
            fc.solids_fraction, fields.solids_fraction,
            "the move re-scatters"
        );
        // The parcels moved by u_c Δt ≲ 1e-5 m: positions to 1e-6 of the domain (f32 rounding of
        // x + Δt u with the velocity's 1e-3 above), velocities to 1e-3 of the largest.
        assert_close("parcel_pos", &flat(&pcpu.pos), &flat(&pgpu.pos), 1e-6);
        assert_close("parcel_vel", &flat(&pcpu.vel), &flat(&pgpu.vel), 1e-3);
        let moved = pcpu
            .pos
            .iter()
            .zip(&parcels.pos)
            .filter(|(a, b)| a != b)
            .count();
        println!("{moved} parcels moved");
        assert!(moved > 0, "the correction must move parcels");
    }
}

/// A repeated correction that keeps only part of its u_c as velocity
/// (`numerics.packing_repeat_velocity`, `Params::packing_velocity_weight`): the parcels go
/// where a full correction takes them, their velocity changes by the weight times as much,
/// and both backends agree.
#[test]
fn packing_move_keeps_the_weighted_share_of_u_c_on_both_backends() {
    let (_, params, parcels, mut fields) = mid_run_state(150);
    let mut densest: Vec<usize> = (0..fields.solids_fraction.len()).collect();
    densest.sort_by(|&a, &b| fields.solids_fraction[b].total_cmp(&fields.solids_fraction[a]));
    for &c in densest.iter().take(12) {
        fields.solids_fraction[c] = params.packing_limit + 0.03;
    }
    let moved = |b: &mut dyn Backend, weight: f32| {
        let mut p = params;
        p.packing_velocity_weight = weight;
        b.upload(&parcels, &fields).unwrap();
        b.set_params(&p).unwrap();
        let r = b
            .packing_correction(1e-6, 1000, 4, Preconditioner::Multigrid)
            .unwrap();
        assert!(r.converged && r.iterations > 0);
        b.packing_move();
        download(b).0
    };
    let mut cpu = CpuBackend::new(params);
    let full = moved(&mut cpu, 1.0);
    let half = moved(&mut cpu, 0.5);
    // Positions do not depend on the weight: the same f32 operations, bit for bit.
    assert_eq!(full.pos, half.pos);
    // v0 + 0.5 u against v0 + u: f32 rounding of the two sums, ~1e-7 of the speed.
    let mut changed = 0;
    for k in 0..parcels.len() {
        for d in 0..2 {
            let (v0, vf, vh) = (parcels.vel[k][d], full.vel[k][d], half.vel[k][d]);
            assert!(
                ((vh - v0) - 0.5 * (vf - v0)).abs() <= 1e-6 * (1.0 + v0.abs()),
                "parcel {k}: {v0} -> {vf} (full), {vh} (half)"
            );
            changed += (vf != v0) as usize;
        }
    }
    assert!(changed > 0, "the correction must change velocities");
    let Some(ctx) =
        require_gpu_or_skip("packing_move_keeps_the_weighted_share_of_u_c_on_both_backends")
    else {
        return;
    };
    let mut gpu = GpuBackend::new(ctx, &params).expect("GPU backend builds");
    let half_gpu = moved(&mut gpu, 0.5);
    // As in packing_correction_matches_cpu: positions to 1e-6, velocities to 1e-3.
    assert_close("parcel_pos", &flat(&half.pos), &flat(&half_gpu.pos), 1e-6);
    assert_close("parcel_vel", &flat(&half.vel), &flat(&half_gpu.vel), 1e-3);
}

/// The device counting sort orders the parcels by the cell of their CIC base node (dead ones
/// last), keeps every parcel exactly, and changes no scatter sum; the CPU sort gives the same
/// key sequence.
#[test]
fn sort_parcels_orders_by_cell_and_changes_no_result() {
    use fluidbed::cpu::sort::parcel_sort_key;
    let (_, params, mut parcels, fields) = mid_run_state(150);
    fluidbed::bench::shuffle(&mut parcels, 7);
    // A few dead parcels, which must end up last.
    for k in (0..parcels.len()).step_by(997) {
        parcels.alive[k] = 0;
    }
    let Some((mut cpu, mut gpu)) = both("sort_parcels", &params, &parcels, &fields) else {
        return;
    };
    cpu.scatter();
    let (_, before) = download(&mut cpu);
    cpu.upload(&parcels, &fields).unwrap();
    cpu.sort_parcels();
    gpu.sort_parcels();
    let (pc, _) = download(&mut cpu);
    let (pg, _) = download(&mut gpu);
    let keys = |p: &Parcels| -> Vec<usize> {
        (0..p.len())
            .map(|k| parcel_sort_key(&params, p.pos[k], p.alive[k]))
            .collect()
    };
    let (kc, kg) = (keys(&pc), keys(&pg));
    assert!(
        kg.windows(2).all(|w| w[0] <= w[1]),
        "GPU order is not sorted by key"
    );
    assert_eq!(kc, kg, "CPU and GPU sorts give different key sequences");
    // Same parcels, bit for bit: compare as sorted lists of their bit patterns.
    let bits = |p: &Parcels| -> Vec<[u32; 6]> {
        let mut v: Vec<[u32; 6]> = (0..p.len())
            .map(|k| {
                [
                    p.pos[k][0].to_bits(),
                    p.pos[k][1].to_bits(),
                    p.vel[k][0].to_bits(),
                    p.vel[k][1].to_bits(),
                    p.drag[k].to_bits(),
                    p.alive[k],
                ]
            })
            .collect();
        v.sort_unstable();
        v
    };
    assert_eq!(
        bits(&parcels),
        bits(&pg),
        "the GPU sort lost or changed a parcel"
    );
    gpu.scatter();
    let (_, after) = download(&mut gpu);
    assert_eq!(
        before.accumulators, after.accumulators,
        "sums after the GPU sort differ from the unsorted CPU sums"
    );
}

/// Every buffer `buffer_sizes` sizes can be bound by its WGSL name (the two lists in
/// src/gpu/buffers.rs stay in step).
#[test]
fn every_state_buffer_is_bindable_by_name() {
    let case = reduced_bed();
    let params = Params::from_case(&case, &case_grid(&case));
    let Some(ctx) = require_gpu_or_skip("every_state_buffer_is_bindable_by_name") else {
        return;
    };
    let b = fluidbed::gpu::GpuBuffers::new(&ctx, &params).expect("buffers");
    for (name, _) in fluidbed::gpu::buffers::buffer_sizes(&params) {
        assert!(
            b.by_name(name).is_some(),
            "no buffer bound to the name {name}"
        );
    }
    assert!(b.by_name("params").is_some());
    assert!(b.by_name("no_such_buffer").is_none());
    // Textures: the sampled name and the storage (`_out`) name reach the same texture, of the
    // size texture_sizes gives.
    for (name, w, h, format) in fluidbed::gpu::buffers::texture_sizes(&params) {
        let t = b
            .texture_by_name(name)
            .unwrap_or_else(|| panic!("no texture {name}"));
        let out = b
            .texture_by_name(&format!("{name}_out"))
            .unwrap_or_else(|| panic!("no texture {name}_out"));
        assert_eq!(t, out, "{name} and {name}_out are different textures");
        assert_eq!(
            (t.width(), t.height(), t.format()),
            (w, h, format),
            "{name}"
        );
        assert!(
            b.by_name(name).is_none(),
            "{name} is both a buffer and a texture"
        );
    }
    assert!(b.texture_by_name("no_such_texture_out").is_none());
}

/// The inflow closure (`inflow_at`, Rust and WGSL) with a jet narrower than a cell and offset
/// across a face boundary, so the covered-fraction branch runs on both backends.
#[test]
fn gas_predictor_matches_cpu_with_a_jet() {
    let (_, mut params, parcels, fields) = mid_run_state(150);
    params.jet_velocity = 10.0;
    params.jet_left = 4.7 * params.dx;
    params.jet_right = 5.4 * params.dx;
    let Some((fc, fg)) = gas_predicted_on_both("gas_predictor_jet", &params, &parcels, &fields)
    else {
        return;
    };
    // The jet faces carry a larger prescribed flux than the background inflow.
    let g = params.grid();
    assert!(fc.gas_predicted_y[g.yface(5, 0)] > fc.gas_predicted_y[g.yface(0, 0)]);
    assert_close(
        "gas_predicted_y (jet)",
        &fc.gas_predicted_y,
        &fg.gas_predicted_y,
        1e-5,
    );
}

/// The jet's opening (`gas.jet_start_time`, `gas.jet_ramp_time`) through the solver's ramp
/// shares into the inflow closure on both backends: before the opening the jet's faces carry
/// the background, half-way through its ramp the background plus half the jet's excess, then
/// the jet. The prescribed bottom flux εg v must be that inflow to f32 rounding (1e-5 relative:
/// one division by εg and a few products), and the GPU must match the CPU to the same 1e-5.
#[test]
fn jet_opens_at_its_start_time_on_both_backends() {
    let jet = common::reduced_bubbling_bed(&[
        "gas.inflow_ramp_time=0.01",
        "gas.jet_velocity=10",
        "gas.jet_width=0.03",
        "gas.jet_start_time=0.3",
        "gas.jet_ramp_time=0.05",
    ]);
    // The solver sets the shares from the keys: one step at t ≈ 0 leaves the jet shut.
    let jet_params = Params::from_case(&jet, &case_grid(&jet));
    let mut solver = Solver::new(&jet, CpuBackend::new(jet_params), &seed_parcels(&jet)).unwrap();
    solver.step().unwrap();
    assert_eq!(solver.params.jet_ramp, 0.0);
    assert!(solver.params.background_ramp > 0.0 && solver.params.background_ramp < 1.0);

    let (_, mut params, parcels, fields) = mid_run_state(150);
    (params.jet_velocity, params.jet_left, params.jet_right) = (
        jet_params.jet_velocity,
        jet_params.jet_left,
        jet_params.jet_right,
    );
    let g = params.grid();
    let background = jet.gas.inlet_velocity;
    for (t, jet_share) in [(0.2, 0.0), (0.325, 0.5), (0.4, 1.0)] {
        (params.background_ramp, params.jet_ramp) = inflow_ramps(
            t,
            jet.gas.inflow_ramp_time,
            jet.gas.jet_start_time,
            jet.gas.jet_ramp_time(),
        );
        let Some((fc, fg)) = gas_predicted_on_both("jet_opening", &params, &parcels, &fields)
        else {
            return;
        };
        for i in 0..g.nx {
            let (x0, x1) = (i as f64 * g.dx as f64, (i + 1) as f64 * g.dx as f64);
            let covered = (x1.min(params.jet_right as f64) - x0.max(params.jet_left as f64))
                .max(0.0)
                / (x1 - x0);
            let want = background + jet_share * (jet.gas.jet_velocity - background) * covered;
            let eg = (1.0 - fields.solids_fraction[g.cell(i, 0)] as f64).max(0.05);
            let got = fc.gas_predicted_y[g.yface(i, 0)] as f64 * eg;
            assert!(
                (got - want).abs() <= 1e-5 * want,
                "t = {t} s, bottom face {i}: inflow {got} m/s, want {want}"
            );
        }
        assert_close(
            "gas_predicted_y (jet opening)",
            &fc.gas_predicted_y,
            &fg.gas_predicted_y,
            1e-5,
        );
    }
}

/// The van Leer convection (`numerics.convection = "van-leer"`) on the mid-run state. It adds
/// to the upwind path only abs, products and one division per half-node (2.5 ulp in WGSL),
/// whose error enters u* as the convective term a Δt_eff (q₊½ − q₋½)/h: a few ulp of the face
/// values times the Courant number (≤ 0.5), so u* keeps the upwind test's 1e-5 of its largest
/// magnitude. The two schemes must differ by over ten times that on this state (measured: 80×
/// in v*, 185× in u*), or the test could not tell a GPU that ignored the code.
#[test]
fn gas_predictor_matches_cpu_with_van_leer() {
    let (_, mut params, parcels, fields) = mid_run_state(150);
    // The shipped bed selects van Leer: the comparison is against upwind by name.
    params.gas_convection = CONVECTION_UPWIND;
    let mut upwind = CpuBackend::new(params);
    upwind.upload(&parcels, &fields).unwrap();
    upwind.set_params(&params).unwrap();
    upwind.gas_predictor();
    let (_, fu) = download(&mut upwind);
    params.gas_convection = CONVECTION_VAN_LEER;
    let Some((fc, fg)) =
        gas_predicted_on_both("gas_predictor_van_leer", &params, &parcels, &fields)
    else {
        return;
    };
    for (what, vl, up) in [
        ("gas_predicted_x", &fc.gas_predicted_x, &fu.gas_predicted_x),
        ("gas_predicted_y", &fc.gas_predicted_y, &fu.gas_predicted_y),
    ] {
        let scale = vl.iter().fold(0.0f32, |m, v| m.max(v.abs()));
        let change = vl
            .iter()
            .zip(up)
            .fold(0.0f32, |m, (a, b)| m.max((a - b).abs()));
        println!("{what}: van Leer − upwind up to {change:.3e} (field max {scale:.3e})");
        assert!(
            change > 10.0 * 1e-5 * scale,
            "{what}: van Leer changed u* by only {change:e}"
        );
    }
    assert_close(
        "gas_predicted_x (van Leer)",
        &fc.gas_predicted_x,
        &fg.gas_predicted_x,
        1e-5,
    );
    assert_close(
        "gas_predicted_y (van Leer)",
        &fc.gas_predicted_y,
        &fg.gas_predicted_y,
        1e-5,
    );
    assert_close(
        "pressure_coef_x (van Leer)",
        &fc.pressure_coef_x,
        &fg.pressure_coef_x,
        1e-5,
    );
}

/// The multigrid preconditioner on hierarchies of one level (the grid is its own coarsest
/// level, solved by Gauss–Seidel alone), two levels and five (odd edges on every level), and on
/// a 9 × 13 grid whose 117 cells leave a partly filled last block of four (the CG works on
/// blocks of four cells and must ignore the padding): a random system with a manufactured
/// solution solves on both backends in the same number of iterations to the same pressure, with
/// either preconditioner.
#[test]
fn multigrid_solves_on_one_two_and_five_level_grids() {
    for (nx, ny) in [(4usize, 8usize), (10, 12), (9, 13), (64, 70)] {
        let (sx, sy) = (format!("domain.nx={nx}"), format!("domain.ny={ny}"));
        let case = common::reduced_bubbling_bed(&[&sx, &sy, "bed.parcels=500"]);
        let params = Params::from_case(&case, &case_grid(&case));
        let g = params.grid();
        let levels = fluidbed::multigrid::levels(nx as u32, ny as u32);
        let mut f = Fields::new(&g);
        let mut rng = common::rng::Rng::new(nx as u64);
        let mut coef = || 1e-5 * 10f32.powf(2.0 * rng.next_f64() as f32 - 1.0);
        for j in 0..g.ny {
            for i in 1..g.nx {
                f.pressure_coef_x[g.xface(i, j)] = coef();
            }
        }
        for j in 1..=g.ny {
            for i in 0..g.nx {
                f.pressure_coef_y[g.yface(i, j)] = coef();
            }
        }
        let mut exact = vec![0.0f64; g.n_cells()];
        for j in 0..g.ny {
            for i in 0..g.nx {
                let c = g.cell(i, j);
                let kx = f.pressure_coef_x[g.xface(i, j)] + f.pressure_coef_x[g.xface(i + 1, j)];
                let top = if j + 1 == g.ny { 2.0 } else { 1.0 };
                let ky =
                    f.pressure_coef_y[g.yface(i, j)] + top * f.pressure_coef_y[g.yface(i, j + 1)];
                f.pressure_diag[c] = kx / (g.dx * g.dx) + ky / (g.dy * g.dy);
                exact[c] = 1000.0 * (i as f64 * 0.7).sin() * (j as f64 * 0.3).cos() + 50.0;
            }
        }
        f.pressure_rhs = apply_f64(&params, &f, &exact)
            .iter()
            .map(|&v| v as f32)
            .collect();
        let parcels = seed_parcels(&case);
        let Some((mut cpu, mut gpu)) = both("multigrid_levels", &params, &parcels, &f) else {
            return;
        };
        for pc in [Preconditioner::Multigrid, Preconditioner::Jacobi] {
            cpu.upload(&parcels, &f).unwrap();
            gpu.upload(&parcels, &f).unwrap();
            let rc = cpu.pressure_solve(1e-6, 500, 4, pc).unwrap();
            let rg = gpu.pressure_solve(1e-6, 500, 4, pc).unwrap();
            println!(
                "{nx} x {ny} ({} levels), {pc:?}: cpu {rc:?}, gpu {rg:?}",
                levels.len()
            );
            assert!(rc.converged && rg.converged, "{nx} x {ny}");
            // Same algorithm; f32 vs f64 dot products may move the stop by an iteration or two.
            assert!(
                (rg.iterations as f64 - rc.iterations as f64).abs()
                    <= 0.1 * rc.iterations as f64 + 2.0,
                "{nx} x {ny}: gpu {} vs cpu {} iterations",
                rg.iterations,
                rc.iterations
            );
            let (_, fc) = download(&mut cpu);
            let (_, fg) = download(&mut gpu);
            // Both reach ‖r‖ ≤ 1e-6 ‖b‖; the error is at most κ times that, far below 1e-3 of the
            // ~1 kPa solution on these small grids.
            assert_close("pressure", &fc.pressure, &fg.pressure, 1e-3);
            let err = fg
                .pressure
                .iter()
                .zip(&exact)
                .map(|(a, b)| (*a as f64 - b).abs())
                .fold(0.0f64, f64::max);
            assert!(err < 1.0, "{nx} x {ny}: max |p − p*| = {err} Pa");
        }
    }
}

/// `fluidbed bench kernel` runs every entry it names on a real state (binding or setup errors
/// would surface here, not in a benchmark session), reports one finite, positive time per round
/// (time_kernel fails if the CG's stop flag was set before or after the timing, i.e. if the CG
/// dispatches returned at once), and refuses a name it does not know and a CG set up from a
/// zero right-hand side (no warm-up step).
#[test]
fn kernel_bench_runs_every_kernel() {
    use fluidbed::gpu::kernel_bench::{time_kernel, KERNELS};
    let case = reduced_bed();
    let params = Params::from_case(&case, &case_grid(&case));
    for entry in KERNELS {
        let Some(ctx) = require_gpu_or_skip("kernel_bench_runs_every_kernel") else {
            return;
        };
        if !ctx.has_timestamps() {
            println!(
                "kernel_bench_runs_every_kernel: skipped, the adapter has no timestamp queries"
            );
            return;
        }
        let gpu = GpuBackend::new(ctx, &params).expect("GPU backend builds");
        let times = time_kernel(&case, gpu, entry, 2, 2, 2).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(times.len(), 2, "{entry}");
        assert!(
            times.iter().all(|t| t.is_finite() && *t > 0.0),
            "{entry}: {times:?}"
        );
    }
    let Some(ctx) = require_gpu_or_skip("kernel_bench_runs_every_kernel") else {
        return;
    };
    let gpu = GpuBackend::new(ctx, &params).expect("GPU backend builds");
    let e = time_kernel(&case, gpu, "no_such_kernel", 0, 1, 1)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no_such_kernel") && e.contains("cg_apply"),
        "{e}"
    );
    let Some(ctx) = require_gpu_or_skip("kernel_bench_runs_every_kernel") else {
        return;
    };
    let gpu = GpuBackend::new(ctx, &params).expect("GPU backend builds");
    let e = time_kernel(&case, gpu, "cg_apply", 0, 1, 1)
        .unwrap_err()
        .to_string();
    assert!(e.contains("stopped at its start"), "{e}");
}

/// Statistics sampling (`statistics_sample`, `statistics_pressure_drop`) on the GPU against the
/// CPU twin: three samples of the mid-run state with a fixed and a mean-of-extremes threshold.
/// The per-cell sums are f32 additions of identical inputs (the indicator's product is exact),
/// so they must agree bit for bit; the pressure-drop mean and variance go through a division and
/// products the shader compiler may fuse, so they are compared to 1e-5 (a few ulp of each of
/// three Welford updates).
#[test]
fn statistics_sampling_matches_cpu() {
    let (case, params, parcels, fields) = mid_run_state(150);
    let Some((mut cpu, mut gpu)) = both("statistics", &params, &parcels, &fields) else {
        return;
    };
    let mut cpu_stats = StepStats::default();
    for b in [&mut cpu as &mut dyn Backend, &mut gpu as &mut dyn Backend] {
        b.scatter();
        let s = b.step_stats().unwrap();
        // Both backends reduce the same εp field: the extremes and so the threshold agree.
        if b.name().starts_with("cpu") {
            cpu_stats = s;
        } else {
            assert_eq!(s.max_solids_fraction, cpu_stats.max_solids_fraction);
            assert_eq!(s.max_gas_fraction, cpu_stats.max_gas_fraction);
        }
        let mean_of_extremes = fluidbed::run::bubble_threshold(&case, &s);
        assert!(
            mean_of_extremes > 0.1 && mean_of_extremes < 0.6,
            "{mean_of_extremes}"
        );
        for threshold in [0.3, mean_of_extremes, 0.45] {
            b.sample_statistics(threshold).unwrap();
        }
    }
    let (sc, sg) = (cpu.statistics().unwrap(), gpu.statistics().unwrap());
    let (_, fc) = download(&mut cpu);
    let (_, fg) = download(&mut gpu);
    for (name, c, g) in [
        (
            "solids_fraction_sum",
            &fc.solids_fraction_sum,
            &fg.solids_fraction_sum,
        ),
        ("bubble_count", &fc.bubble_count, &fg.bubble_count),
        ("emulsion_count", &fc.emulsion_count, &fg.emulsion_count),
        (
            "emulsion_solids_velocity_y_sum",
            &fc.emulsion_solids_velocity_y_sum,
            &fg.emulsion_solids_velocity_y_sum,
        ),
        ("pressure_sum", &fc.pressure_sum, &fg.pressure_sum),
    ] {
        assert_eq!(c, g, "{name} differs between the backends");
    }
    // The sampled state has bubbles and emulsion: the indicator did something.
    assert!(fc.bubble_count.iter().any(|&b| b > 0.0) && fc.emulsion_count.iter().any(|&e| e > 0.0));
    assert_eq!(sc.samples, 3);
    assert_eq!(sg.samples, 3);
    assert_eq!(sc.threshold_sum, sg.threshold_sum);
    assert_stat(
        "pressure_drop_mean",
        sc.pressure_drop_mean,
        sg.pressure_drop_mean,
        1e-5,
    );
    assert_stat(
        "pressure_drop_m2",
        sc.pressure_drop_m2,
        sg.pressure_drop_m2,
        1e-5,
    );
}

/// Gas that leaves a side-wall column sideways carries that column's own v: no gas comes
/// through the wall, so lateral convection reads zero gradient there, not the no-slip ghost
/// (which decelerated such a column by u·2v/h and held a stalled streak by the wall of a
/// blown-out bed: docs/decisions/0011). A gas-only state with uniform v and both wall columns
/// shedding gas inwards has no convective change anywhere: v* = v at every interior face, on
/// both backends. With the ghost, the wall columns' v* fell by Δt·u·v/h (here 0.5 % of v),
/// far outside the tolerance of a few ulp of v (the predictor's f32 sums of terms of size v).
#[test]
fn gas_leaving_a_side_wall_column_keeps_its_velocity_on_both_backends() {
    let (_, mut params, parcels, mut fields) = mid_run_state(20);
    params.gas_viscosity = 0.0;
    params.gravity_y = 0.0;
    let g = params.grid();
    let (v0, u0) = (8.0f32, 0.2f32);
    fields.solids_fraction.iter_mut().for_each(|e| *e = 0.0);
    fields.drag_coefficient.iter_mut().for_each(|b| *b = 0.0);
    fields
        .drag_velocity
        .iter_mut()
        .for_each(|w| *w = [0.0, 0.0]);
    fields.gas_velocity_y.iter_mut().for_each(|v| *v = v0);
    fields.gas_velocity_x.iter_mut().for_each(|u| *u = 0.0);
    for j in 0..g.ny {
        fields.gas_velocity_x[g.xface(1, j)] = u0;
        fields.gas_velocity_x[g.xface(g.nx - 1, j)] = -u0;
    }
    let Some((fc, fg)) =
        gas_predicted_on_both("gas_leaving_a_side_wall", &params, &parcels, &fields)
    else {
        return;
    };
    let drop = params.dt * u0 * v0 / g.dx;
    println!("the ghost's deceleration would be {drop:.3e} m/s of {v0}");
    assert!(
        drop > 1e-3 * v0,
        "the state cannot tell the two wall treatments apart"
    );
    for (backend, f) in [("cpu", &fc), ("gpu", &fg)] {
        for j in 1..g.ny {
            for i in 0..g.nx {
                let v = f.gas_predicted_y[g.yface(i, j)];
                assert!(
                    (v - v0).abs() <= 4.0 * f32::EPSILON * v0,
                    "{backend}: v* at y-face ({i}, {j}) = {v}, not {v0}"
                );
            }
        }
    }
}
