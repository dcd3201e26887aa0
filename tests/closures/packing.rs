//! MP-PIC stress, packing limiter and their stiffness.

use super::*;

const PS: f32 = 10.0;
const B_EXP: f32 = 3.0;
const EPS_S: f32 = 1e-7;

/// Johnson–Jackson friction as MFiX ships it: Fr 0.05 Pa, n 2, p 5, onset 0.5.
const FR: f32 = 0.05;
const FR_N: f32 = 2.0;
const FR_P: f32 = 5.0;
const FR_ONSET: f32 = 0.5;

pub(super) fn frictional_pressure_values<C: ClosureEval>(c: &C) {
    let pf = |e: f32| c.frictional_pressure(e, FR, FR_N, FR_P, FR_ONSET, EPS_MAX);
    // p_f = Fr (εp − εmin)^n / (εmax − εp)^p, from the f32 inputs (python3, f64):
    // εp = 0.55: 0.05·0.05000001²/0.05000002⁵ = 399.9997198583017 (decimal: 400)
    assert_rel(pf(0.55), 399.9997198583017, TOL, "p_f(0.55)");
    // εp = 0.58: 0.05·0.08²/0.02⁵ = 99998.94649447539 (decimal: 1e5). The gap is exact in f32
    // (Sterbenz) and pow adds a few ulp, raised to the 5th: 1e-5 covers it.
    assert_rel(pf(0.58), 99998.94649447539, TOL, "p_f(0.58)");
    // εp = 0.59: 0.05·0.09²/0.01⁵ = 4049896.3140857522
    assert_rel(pf(0.59), 4049896.3140857522, TOL, "p_f(0.59)");
    // At εmax the gap is bounded by 1e-4 εmax = 6.000000e-5: 0.05·0.1²/(6e-5)⁵ =
    // 6.430043848809354e17. log2 of the gap is −14, so the device's exp2∘log2 pow turns its
    // few 1e-7 absolute into ~5 times 14·1e-7 relative: 1e-4.
    assert_rel(pf(0.6), 6.430043848809354e17, 1e-4, "p_f(εmax)");
    // Below the onset, at it, and with the coefficient zero (friction off): none.
    assert_eq!(pf(0.4), 0.0);
    assert_eq!(pf(0.5), 0.0);
    assert_eq!(
        c.frictional_pressure(0.58, 0.0, FR_N, FR_P, FR_ONSET, EPS_MAX),
        0.0
    );
}

pub(super) fn frictional_stiffness_values<C: ClosureEval>(c: &C) {
    let k = |e: f32| c.frictional_stiffness(e, FR, FR_N, FR_P, FR_ONSET, EPS_MAX);
    // dp_f/dεp = p_f (n/(εp − εmin) + p/gap): εp = 0.55: 400·(2/0.05 + 5/0.05) =
    // 55999.94742873435 from the f32 inputs (decimal: 56000)
    assert_rel(k(0.55), 55999.94742873435, TOL, "dp_f/dε(0.55)");
    // εp = 0.58: 99998.95·(2/0.08 + 5/0.02) = 27499660.14420435
    assert_rel(k(0.58), 27499660.14420435, TOL, "dp_f/dε(0.58)");
    // At εmax the gap is at its bound and no longer shrinks: p_f · n/(εp − εmin) =
    // 6.430043848809354e17·2/0.1000000238 = 1.2860084631535604e19 (the tolerance of p_f(εmax)).
    assert_rel(k(0.6), 1.2860084631535604e19, 1e-4, "dp_f/dε(εmax)");
    // A central difference of p_f at 0.56, h = 1e-4: its truncation h²/6 · p_f'''/p_f' ≈
    // h²/6 · (p+1)(p+2)/gap² = 4.4e-5 relative (gap 0.04), the f32 cancellation 2·6e-8·p_f/(2h·k)
    // = 4e-6: 5e-4.
    let (e, h) = (0.56f32, 1e-4f32);
    let fd = (c.frictional_pressure(e + h, FR, FR_N, FR_P, FR_ONSET, EPS_MAX) as f64
        - c.frictional_pressure(e - h, FR, FR_N, FR_P, FR_ONSET, EPS_MAX) as f64)
        / ((e + h) as f64 - (e - h) as f64);
    assert_rel(k(e), fd, 5e-4, "dp_f/dε against its finite difference");
    assert_eq!(k(0.45), 0.0);
}

pub(super) fn mppic_stress_values<C: ClosureEval>(c: &C) {
    // τ = Ps εp^b / max(εmax − εp, ε_s (1 − εp)), Ps 10, b 3, εmax 0.6, ε_s 1e-7
    // εp = 0.1: 10*0.001/0.5 = 0.02
    assert_rel(
        c.mppic_stress(0.1, PS, B_EXP, EPS_MAX, EPS_S),
        0.02,
        TOL,
        "τ(0.1)",
    );
    // εp = 0.3: 10*0.027/0.3 = 0.9
    assert_rel(
        c.mppic_stress(0.3, PS, B_EXP, EPS_MAX, EPS_S),
        0.9,
        TOL,
        "τ(0.3)",
    );
    // εp = 0.45: 10*0.091125/0.15 = 6.075
    assert_rel(
        c.mppic_stress(0.45, PS, B_EXP, EPS_MAX, EPS_S),
        6.075,
        TOL,
        "τ(0.45)",
    );
    // εp = 0.55: 10*0.166375/0.05 = 33.275
    assert_rel(
        c.mppic_stress(0.55, PS, B_EXP, EPS_MAX, EPS_S),
        33.275,
        TOL,
        "τ(0.55)",
    );
    // εp = 0.59 from the f32 inputs (gap 0.6f32 − 0.59f32 = 0.01000005):
    // 10*0.5899999738³/0.0100000501 = 205.3779443278728 (decimal inputs: 205.379)
    assert_rel(
        c.mppic_stress(0.59, PS, B_EXP, EPS_MAX, EPS_S),
        205.3779443278728,
        TOL,
        "τ(0.59)",
    );
    // zero solids, zero stress
    assert_eq!(c.mppic_stress(0.0, PS, B_EXP, EPS_MAX, EPS_S), 0.0);
}

/// The ε_s (1 − εp) floor of the denominator takes over at and beyond εmax.
pub(super) fn mppic_stress_floor_branch<C: ClosureEval>(c: &C) {
    // εp = 0.6 = εmax: max(0, 1e-7*0.4) = 4e-8, τ = 10*0.216/4e-8 = 5.4e7
    assert_rel(
        c.mppic_stress(0.6, PS, B_EXP, EPS_MAX, EPS_S),
        5.4e7,
        TOL,
        "τ(0.6) on the floor",
    );
    // εp = 0.65 > εmax: max(−0.05, 1e-7*0.35) = 3.5e-8, τ = 10*0.274625/3.5e-8 = 78464285.71428572
    assert_rel(
        c.mppic_stress(0.65, PS, B_EXP, EPS_MAX, EPS_S),
        78464285.71428572,
        TOL,
        "τ(0.65) on the floor",
    );
    // A large ε_s = 0.05 moves the switch below εmax, to εp = (0.6 − 0.05)/0.95 = 0.578947.
    // εp = 0.59: max(0.01, 0.05*0.41 = 0.0205) = 0.0205, τ = 10*0.205379/0.0205 = 100.18487804878046
    // (f32 inputs: 100.18485678755926; the gap branch would give 205.379)
    assert_rel(
        c.mppic_stress(0.59, PS, B_EXP, EPS_MAX, 0.05),
        100.18485678755926,
        TOL,
        "τ(0.59), ε_s = 0.05",
    );
    // εp = 0.55 is still on the gap branch: max(0.05, 0.0225) = 0.05, τ = 33.275
    assert_rel(
        c.mppic_stress(0.55, PS, B_EXP, EPS_MAX, 0.05),
        33.275,
        TOL,
        "τ(0.55), ε_s = 0.05",
    );
    // εp = 0.7: 10*0.343/(0.05*0.3) = 228.66666666666657
    assert_rel(
        c.mppic_stress(0.7, PS, B_EXP, EPS_MAX, 0.05),
        228.66666666666657,
        TOL,
        "τ(0.7), ε_s = 0.05",
    );
}

pub(super) fn packing_limiter_zero_below_onset_and_continuous<C: ClosureEval>(c: &C) {
    let onset = 0.95 * 0.6f32; // default onset 0.95 εmax = 0.57
    let lim = |ep: f32| c.packing_limiter_stress(ep, onset, PS, B_EXP, EPS_MAX, EPS_S);
    // Zero at and below the onset.
    for ep in [0.0f32, 0.001, 0.1, 0.3, 0.45, 0.55, 0.5699, onset] {
        assert_eq!(lim(ep), 0.0, "limiter must vanish at εp={ep} ≤ onset");
    }
    // Above the onset: τ(0.58) − τ(0.57). From the f32 inputs:
    // 10*0.58³/0.02 − 10*0.57³/0.03 = 97.55579387611225 − 61.7309338989941 = 35.824859977118145
    // (decimal inputs: 97.556 − 61.731 = 35.825). A difference, but of numbers 1.6× apart: 2e-5.
    assert_rel(lim(0.58), 35.824859977118145, 2e-5, "limiter at 0.58");
    // Continuity at onset: just above it the limiter is τ'(onset) δ, not τ(onset) = 61.73 Pa.
    // τ'(0.57) = 61.731*(3/0.57 + 1/0.03) = 2382.6 Pa; δ = (0.57f32 + 1e-5) − 0.57f32 = 1.00135803e-5
    // -> 0.0238583; exact difference 0.0238663 (second order 3e-4); f32 difference of two 61.73 Pa
    // values (ulp 3.8e-6) adds ~3e-4: tolerance 2e-3.
    let above = onset + 1e-5;
    let delta = (above - onset) as f64; // exact in f32 (Sterbenz)
    let expected =
        61.7309338989941 * (3.0 / onset as f64 + 1.0 / (0.6f32 as f64 - onset as f64)) * delta;
    assert_rel(lim(above), expected, 2e-3, "limiter just above onset");
    let tau_onset = c.mppic_stress(onset, PS, B_EXP, EPS_MAX, EPS_S);
    assert!(
        lim(above) < 1e-3 * tau_onset,
        "jump at onset: {} vs τ(onset) {}",
        lim(above),
        tau_onset
    );

    // Another parameter set: Ps 100, b 2, onset 0.3:
    // 100*0.45²/0.15 − 100*0.3²/0.3 = 135 − 30 = 105 (f32 inputs: 104.99995946885102)
    let lim2 = c.packing_limiter_stress(0.45, 0.3, 100.0, 2.0, EPS_MAX, EPS_S);
    assert_rel(
        lim2,
        104.99995946885102,
        TOL,
        "limiter Ps 100, b 2, onset 0.3",
    );
    assert_eq!(
        c.packing_limiter_stress(0.29, 0.3, 100.0, 2.0, EPS_MAX, EPS_S),
        0.0
    );
}

pub(super) fn mppic_stiffness_hand_values<C: ClosureEval>(c: &C) {
    // Gap branch: dτ/dεp = τ (b/εp + 1/(εmax − εp))
    // εp = 0.1: 0.02*(30 + 2) = 0.64
    assert_rel(
        c.mppic_stiffness(0.1, PS, B_EXP, EPS_MAX, EPS_S),
        0.64,
        TOL,
        "dτ/dε(0.1)",
    );
    // εp = 0.45: 6.075*(3/0.45 + 1/0.15) = 6.075*13.3333 = 81.0
    assert_rel(
        c.mppic_stiffness(0.45, PS, B_EXP, EPS_MAX, EPS_S),
        81.0,
        TOL,
        "dτ/dε(0.45)",
    );
    // εp = 0.55: 33.275*(3/0.55 + 20) = 847.0 (f32 inputs: 846.9996905)
    assert_rel(
        c.mppic_stiffness(0.55, PS, B_EXP, EPS_MAX, EPS_S),
        846.9996905327866,
        TOL,
        "dτ/dε(0.55)",
    );
    // Floor branch (ε_s = 0.05): dτ/dεp = τ (b/εp + 1/(1 − εp))
    // εp = 0.7: 228.6667*(3/0.7 + 1/0.3) = 228.6667*7.6190476 = 1742.2222222222215
    assert_rel(
        c.mppic_stiffness(0.7, PS, B_EXP, EPS_MAX, 0.05),
        1742.2222222222215,
        TOL,
        "dτ/dε(0.7), ε_s 0.05",
    );
    // εp = 0.59: 100.184857*(3/0.59 + 1/0.41) = 753.7678422900393 (f32 inputs)
    assert_rel(
        c.mppic_stiffness(0.59, PS, B_EXP, EPS_MAX, 0.05),
        753.7678422900393,
        TOL,
        "dτ/dε(0.59), ε_s 0.05",
    );
    // Documented denominator floor STIFFNESS_MIN_GAP*εmax = 6e-5 (code's doc comment, not SPEC):
    // εp = 0.65, ε_s 1e-7: floor 3.5e-8 < 6e-5 -> 10*0.274625/6e-5*(3/0.65 + 1/0.35)
    //   = 45770.8333*7.4725275 = 342023.80952380947
    assert_rel(
        c.mppic_stiffness(0.65, PS, B_EXP, EPS_MAX, EPS_S),
        342023.80952380947,
        TOL,
        "dτ/dε(0.65) min gap",
    );
}

/// The stiffness equals a central finite difference of `mppic_stress`, on both branches.
pub(super) fn mppic_stiffness_matches_finite_difference<C: ClosureEval>(c: &C) {
    // (εp, ε_s, natural length scale of τ on its branch, distance to the branch switch)
    // Gap branch: τ ∝ εp^b/(εmax − εp), scale min(εp, εmax − εp). Floor branch: τ ∝ εp^b/(1 − εp),
    // scale min(εp, 1 − εp). The switch is at εp = (εmax − ε_s)/(1 − ε_s): ≈ εmax for ε_s = 1e-7,
    // 0.55/0.95 = 0.578947 for ε_s = 0.05.
    let kink_07 = (0.6f64 - 1e-7) / (1.0 - 1e-7);
    let kink_05 = 0.55f64 / 0.95;
    let cases: [(f32, f32, f64, f64); 11] = [
        (0.1, EPS_S, 0.1, kink_07 - 0.1),
        (0.3, EPS_S, 0.3, kink_07 - 0.3),
        (0.45, EPS_S, 0.15, kink_07 - 0.45),
        (0.55, EPS_S, 0.05, kink_07 - 0.55),
        (0.59, EPS_S, 0.01, kink_07 - 0.59),
        (0.3, 0.05, 0.3, kink_05 - 0.3),
        (0.55, 0.05, 0.05, kink_05 - 0.55),
        // floor branch (ε_s = 0.05)
        (0.59, 0.05, 0.41, 0.59 - kink_05),
        (0.62, 0.05, 0.38, 0.62 - kink_05),
        (0.7, 0.05, 0.3, 0.7 - kink_05),
        (0.8, 0.05, 0.2, 0.8 - kink_05),
    ];
    for (ep, es, scale, to_switch) in cases {
        // h = 1e-3 of the natural scale (and well inside the branch): truncation error
        // ~ (h/scale)² ~ 1e-6; the f32 rounding of τ (~2e-7 relative) divided by 2h τ'/τ ≥ 2e-3 is
        // ≤ 1e-4. The FD is a difference of near-equal numbers: tolerance 1e-3 (a wrong derivative
        // formula, e.g. the gap-branch form on the floor branch, is off by > 10 %).
        let h = (1e-3 * scale).min(0.5 * to_switch) as f32;
        let (lo, hi) = (ep - h, ep + h);
        let dh = (hi - lo) as f64; // exact f32 spacing actually used
        let fd = (c.mppic_stress(hi, PS, B_EXP, EPS_MAX, es) as f64
            - c.mppic_stress(lo, PS, B_EXP, EPS_MAX, es) as f64)
            / dh;
        assert_rel(
            c.mppic_stiffness(ep, PS, B_EXP, EPS_MAX, es),
            fd,
            1e-3,
            &format!("dτ/dε vs FD at εp={ep}, ε_s={es}"),
        );
    }
}

/// The implicit packing stress past εmax (`overpacked_stiffness`), on the reduced bubbling bed
/// (`mppic`, Ps = 100 Pa, β = 3, ε_s = 0.01, εmax = 0.6, ρp = 2500, 30 × 42 cells of
/// h = 0.5/30 m). python3, f64: ε_b = 0.59/0.99 = 0.595959596, τ(ε_b) = Ps ε_b³/(εmax − ε_b)
/// = 5238.72564 Pa, slope τ(ε_b)(β/ε_b + 1/(εmax − ε_b)) = 1.32295581e6 Pa; ρp (h/Δt)² =
/// 1.73611111e7 Pa at Δt = 2e-4 s and 6.94444444e5 Pa at Δt = 1e-3 s (below the slope, which
/// then holds). The slope comes from the 0.004 gap εmax − ε_b of two f32 values (relative
/// rounding ~6e-8 × 0.6/0.004 ≈ 1e-5), hence 1e-4.
pub(super) fn overpacked_stiffness_is_a_cell_per_step<C: ClosureEval>(c: &C) {
    let case = fluidbed::io::case::load_case(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/hernandez_bubbling.toml"),
        &[
            "domain.nx=30".into(),
            "domain.ny=42".into(),
            "model.stress=mppic".into(),
            // The hand-computed values below are at Ps = 100 Pa (the beds ship 10: 0024).
            "model.mppic_pressure=100".into(),
        ],
    )
    .unwrap();
    let mut p = fluidbed::params::Params::from_case(&case, &fluidbed::solver::case_grid(&case));
    p.dt = 2e-4;
    assert_rel(c.overpacked_stiffness(&p), 1.73611111e7, 1e-4, "ρp (h/Δt)²");
    assert_rel(
        c.packing_stress_stiffness(&p, 0.61),
        1.73611111e7,
        1e-4,
        "τ′(0.61)",
    );
    // Below εmax nothing changes: the branch slope.
    assert_rel(
        c.packing_stress_stiffness(&p, 0.598),
        1.32295581e6,
        1e-4,
        "τ′(0.598)",
    );
    // τ(0.61) = τ(ε_b) + slope (εmax − ε_b) + 1.736e7 × 0.01 = 184195.113 Pa.
    assert_rel(
        c.implicit_packing_stress(&p, 0.61),
        184195.113,
        1e-4,
        "τ(0.61)",
    );
    p.dt = 1e-3;
    assert_rel(
        c.overpacked_stiffness(&p),
        1.32295581e6,
        1e-4,
        "the slope at Δt = 1e-3 s",
    );
}
