//! Passes 3–4, `gas_predictor` and `pressure_assemble`: upwind, van Leer, the jet and its opening, the side-wall column.

use super::*;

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
