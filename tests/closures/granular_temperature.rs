//! Granular temperature (algebraic balance, SPEC §2.4).

use super::*;

// Independent f64 implementations of SPEC §2.4 eq. 8, 10, 11 and γΘ, used only to check the
// energy balance residual of the Θ returned by `algebraic_granular_temperature`.
fn ref_pp(ep: f64, th: f64, e: f64, g0: f64) -> f64 {
    let rp = RHO_P as f64;
    ep * rp * th + 2.0 * rp * (1.0 + e) * ep * ep * g0 * th
}
fn ref_lambda(ep: f64, th: f64, e: f64, g0: f64) -> f64 {
    let (rp, dp) = (RHO_P as f64, D_P as f64);
    4.0 / 3.0 * ep * rp * dp * g0 * (1.0 + e) * (th / std::f64::consts::PI).sqrt()
}
fn ref_mu(ep: f64, th: f64, e: f64, g0: f64) -> f64 {
    let (rp, dp, pi) = (RHO_P as f64, D_P as f64, std::f64::consts::PI);
    let a = 1.0 + 0.8 * ep * g0 * (1.0 + e);
    10.0 * rp * dp * (th * pi).sqrt() / (96.0 * ep * g0 * (1.0 + e)) * a * a
        + 0.8 * ep * rp * dp * g0 * (1.0 + e) * (th / pi).sqrt()
}
fn ref_gamma(ep: f64, th: f64, e: f64, g0: f64) -> f64 {
    let (rp, dp, pi) = (RHO_P as f64, D_P as f64, std::f64::consts::PI);
    12.0 * (1.0 - e * e) * g0 * rp * ep * ep * th.powf(1.5) / (dp * pi.sqrt())
}

/// (a) Pure shear (only ∂u/∂y or ∂v/∂x nonzero): ∇·v = 0, 2 D:D = γ̇², so the balance
/// εp μp γ̇² = γΘ + 3βΘ with μp = Kμ √Θ, γΘ = K4 Θ^(3/2) gives, for x = √Θ,
/// K4 x² + 3β x − εp Kμ γ̇² = 0.
pub(super) fn granular_temperature_pure_shear_hand_root<C: ClosureEval>(c: &C) {
    // Case 1: εp 0.45, e 0.9, g0 10.9361684, β = 0, ∂u/∂y = 100 1/s.
    // Kμ = μp(Θ=1) = 10*2500*7e-4*√π/(96*0.45*10.9361684*1.9)*8.480339186² (= 2.48504)
    //      + 0.8*0.45*2500*7e-4*10.9361684*1.9/√π (= 7.38559) = 9.87063662416404
    // K4 = 12*0.19*10.9361684*2500*0.2025/(7e-4*√π) = 10174008.495341953
    // A = 0.45*9.87063662*100² = 44417.86480873819
    // β = 0: Θ = x² = A/K4 = 44417.8648/10174008.4953 = 0.004365817546650799
    let g = VelocityGradient {
        dudx: 0.0,
        dudy: 100.0,
        dvdx: 0.0,
        dvdy: 0.0,
    };
    let th = c.algebraic_granular_temperature(0.45, g, 0.0, RHO_P, D_P, 0.9, G0_045, 0.0, 100.0);
    assert_rel(th, 0.004365817546650799, TOL, "pure shear, β = 0");

    // Case 2: εp 0.45, e 0.99, g0 10.9361684, β = 2706 (≈ 0.45 * Ergun β/εp at slip 0.5),
    // ∂u/∂y = 100 1/s.
    // Kμ = 10*2500*7e-4*√π/(96*0.45*10.9361684*1.99)*(1 + 0.8*0.45*10.9361684*1.99)²
    //      + 0.8*0.45*2500*7e-4*10.9361684*1.99/√π = 10.3105056451536
    // K4 = 12*0.0199*10.9361684*2500*0.2025/(7e-4*√π) = 1065593.521354238
    // A = 0.45*10.3105056*1e4 = 46397.275403191205, B = 3*2706 = 8118
    // x = (−8118 + √(8118² + 4*1065593.5214*46397.2754))/(2*1065593.5214) = 0.2048910252809378
    // Θ = x² = 0.04198033224067389
    let th =
        c.algebraic_granular_temperature(0.45, g, 2706.0, RHO_P, D_P, 0.99, G0_045, 0.0, 100.0);
    assert_rel(
        th,
        0.04198033224067389,
        TOL,
        "pure shear, e = 0.99, β = 2706",
    );

    // Case 3: εp 0.3, e 0.9, g0 4.8473221, β = 1163.66 (≈ 0.3 * Ergun β/εp at slip 0.5),
    // ∂v/∂x = 50 1/s (the other off-diagonal entry: D:D = 2*(25)² = 1250, 2 D:D = 2500).
    // Kμ = 10*2500*7e-4*√π/(96*0.3*4.8473221*1.9)*3.210378878² + 0.8*0.3*2500*7e-4*4.8473221*1.9/√π
    //    = 3.3876285568941507
    // K4 = 12*0.19*4.8473221*2500*0.09/(7e-4*√π) = 2004224.0439148403
    // A = 0.3*3.38762856*2500 = 2540.721417670613, B = 3*1163.66 = 3490.98
    // x = (−3490.98 + √(3490.98² + 4*2004224.0439*2540.7214))/(2*2004224.0439) = 0.034744285097291876
    // Θ = x² = 0.0012071653469218984
    let g = VelocityGradient {
        dudx: 0.0,
        dudy: 0.0,
        dvdx: 50.0,
        dvdy: 0.0,
    };
    let th = c.algebraic_granular_temperature(0.3, g, 1163.66, RHO_P, D_P, 0.9, G0_03, 0.0, 100.0);
    assert_rel(
        th,
        0.0012071653469218984,
        TOL,
        "pure shear ∂v/∂x, β = 1163.66",
    );
}

/// (b) No velocity gradient: nothing produces fluctuation energy, Θ = theta_min.
pub(super) fn granular_temperature_zero_gradient_gives_theta_min<C: ClosureEval>(c: &C) {
    let zero = VelocityGradient::default();
    let theta_min = 1e-6f32;
    for (ep, e, g0, beta) in [
        (0.001f32, 0.9f32, G0_0001, 1.535f32),
        (0.1, 0.99, G0_01, 194.4),
        (0.3, 0.9, G0_03, 1163.66),
        (0.45, 0.99, G0_045, 0.0),
        (0.55, 0.9, G0_055, 4524.5),
    ] {
        let th =
            c.algebraic_granular_temperature(ep, zero, beta, RHO_P, D_P, e, g0, theta_min, 1.0);
        assert_eq!(th, theta_min, "zero gradient at εp={ep}, e={e}, β={beta}");
    }
    // No solids at all: theta_min as well.
    let g = VelocityGradient {
        dudx: 0.0,
        dudy: 10.0,
        dvdx: 0.0,
        dvdy: 0.0,
    };
    assert_eq!(
        c.algebraic_granular_temperature(0.0, g, 0.0, RHO_P, D_P, 0.9, 1.0, theta_min, 1.0),
        theta_min
    );
}

/// (b2) Compression heating is bounded by the energy the compression supplies
/// (`bounded_granular_temperature`, SPEC §2.4). Pure compression ∂u/∂x = −5 1/s at εp 0.45,
/// β = 2706, on 5 mm cells: bound = (0.005·5)²/3 = 2.0833e-4 m²/s². The unbounded root is the
/// quadratic of (a) with B = K1 ∇·v + 3β, K1 = εp ρp (1 + 2(1+e) εp g0); Θ_nc uses B = 3β.
/// A = εp [Kμ (2·25 − ⅔·25) + Kλ·25] (python3, f64):
/// - e 0.9: Kμ 9.87063662, Kλ 12.3092942, K4 10174008.5, K1 22163.4540, A 286.539109:
///   Θ_full 1.530391208e-4, Θ_nc 2.423571514e-5; Θ_nc + bound = 2.33e-4 > Θ_full, no effect.
/// - e 0.999: K4 107041.279, K1 23259.6681, A 301.012578: Θ_full 1.02701244 (past the 1 m²/s²
///   cap), Θ_nc 7.43782496e-4, bounded 9.52115829e-4.
/// - e 1.0: K4 0, no finite root; Θ_nc = (A/3β)² = 1.37623623e-3, bounded 1.58456956e-3.
pub(super) fn granular_temperature_compression_heating_is_bounded<C: ClosureEval>(c: &C) {
    let g = VelocityGradient {
        dudx: -5.0,
        dudy: 0.0,
        dvdx: 0.0,
        dvdy: 0.0,
    };
    let bound = c.compression_heating_bound(g, 0.005, 0.005);
    assert_rel(bound, 2.0833333333333337e-4, TOL, "bound");
    let t = |e: f32, b: f32| {
        c.bounded_granular_temperature(0.45, g, 2706.0, RHO_P, D_P, e, G0_045, 0.0, 100.0, b)
    };
    // Rounding: f32 roots of a quadratic whose B nearly cancels (K1∇·v against 3β): 1e-4.
    assert_rel(
        t(0.9, bound),
        1.530391208094276e-4,
        1e-4,
        "e 0.9, bound not binding",
    );
    assert_eq!(
        t(0.9, bound),
        t(0.9, f32::INFINITY),
        "e 0.9 must be unchanged"
    );
    assert_rel(
        t(0.999, f32::INFINITY),
        1.0270124366296165,
        1e-4,
        "e 0.999 unbounded",
    );
    assert_rel(
        t(0.999, bound),
        9.521158288522524e-4,
        1e-4,
        "e 0.999 bounded",
    );
    assert_rel(t(1.0, bound), 1.5845695649295106e-3, 1e-4, "e 1.0 bounded");
    // Expansion is a sink: the bound leaves it alone.
    let expanding = VelocityGradient { dudx: 5.0, ..g };
    let b = c.compression_heating_bound(expanding, 0.005, 0.005);
    assert_eq!(
        c.bounded_granular_temperature(
            0.45, expanding, 2706.0, RHO_P, D_P, 0.999, G0_045, 0.0, 100.0, b
        ),
        c.algebraic_granular_temperature(
            0.45, expanding, 2706.0, RHO_P, D_P, 0.999, G0_045, 0.0, 100.0
        )
    );
}

/// (b3) The impulse bound (`collisional_impulse_bound`, docs/decisions/0023):
/// Θ ≤ ½(1+e) h² S / (Δt (1 + 2(1+e) εp g0)), S = √(D:D), h the smaller cell side
/// (python3, f64):
/// - a compaction front in a packed cell: ∂v/∂y = −36 1/s (0.2 m/s across a 5.6 × 5 mm cell of
///   the full bubbling bed), εp 0.6, g0 at its cap 1000, e 0.9, Δt 7e-4 s: 5.354794263e-4;
/// - pure shear ∂u/∂y = 10 1/s (S = 7.0711) on 1/60 m cells, εp 0.3, e 0.99, Δt 7e-4 s:
///   0.4113262956;
/// - no strain: 0; before the first step (Δt = 0): no bound, f32::MAX.
pub(super) fn granular_temperature_collisional_impulse_bound_values<C: ClosureEval>(c: &C) {
    let zero = VelocityGradient {
        dudx: 0.0,
        dudy: 0.0,
        dvdx: 0.0,
        dvdy: 0.0,
    };
    let front = VelocityGradient {
        dvdy: -36.0,
        ..zero
    };
    let (dx, dy) = (0.5 / 90.0, 0.005);
    assert_rel(
        c.collisional_impulse_bound(front, dx, dy, 7e-4, 0.6, 0.9, 1000.0),
        5.354794263167784e-4,
        TOL,
        "compaction front",
    );
    let shear = VelocityGradient { dudy: 10.0, ..zero };
    let h = 1.0 / 60.0;
    assert_rel(
        c.collisional_impulse_bound(shear, h, h, 7e-4, 0.3, 0.99, G0_03),
        0.41132629559332035,
        TOL,
        "shear",
    );
    assert_eq!(
        c.collisional_impulse_bound(zero, dx, dy, 7e-4, 0.6, 0.9, 1000.0),
        0.0
    );
    assert_eq!(
        c.collisional_impulse_bound(front, dx, dy, 0.0, 0.6, 0.9, 1000.0),
        f32::MAX
    );
}

/// (c) The returned Θ satisfies
/// 0 = −p_p ∇·v + εp μp 2 D:D + εp (λp − ⅔ μp)(∇·v)² − γΘ − 3βΘ
/// to 1e-3 of the largest term, for shear with expansion, compression, dilute and dense cells.
/// The residual is evaluated in f64 with the independent reference closures above.
pub(super) fn granular_temperature_satisfies_energy_balance<C: ClosureEval>(c: &C) {
    // (εp, e, g0, β, gradient, Θ from python3's f64 quadratic root)
    let cases: [(f64, f64, f32, f32, VelocityGradient, f64); 5] = [
        // shear + slight expansion (∇·v = 0.2): B = 4469.87 > 0
        (
            0.3,
            0.9,
            G0_03,
            1163.66,
            VelocityGradient {
                dudx: 0.3,
                dudy: 40.0,
                dvdx: -5.0,
                dvdy: -0.1,
            },
            0.0005681166330578596,
        ),
        // expansion ∇·v = 5, e = 0.99: B = 123918.06 > 0
        (
            0.45,
            0.99,
            G0_045,
            2706.0,
            VelocityGradient {
                dudx: 2.0,
                dudy: 30.0,
                dvdx: 10.0,
                dvdy: 3.0,
            },
            0.0019751304959823826,
        ),
        // dense compression ∇·v = −5 with weak drag: B = K1 ∇·v + 3β = −509353.5 < 0
        (
            0.55,
            0.9,
            G0_055,
            50.0,
            VelocityGradient {
                dudx: -3.0,
                dudy: 20.0,
                dvdx: 0.0,
                dvdy: -2.0,
            },
            0.0003922927088066331,
        ),
        // dilute, pure shear (μp dominated by its kinetic 1/εp part)
        (
            0.001,
            0.9,
            G0_0001,
            1.53495,
            VelocityGradient {
                dudx: 0.0,
                dudy: 5.0,
                dvdx: 0.0,
                dvdy: 0.0,
            },
            0.26588775268508885,
        ),
        // compression ∇·v = −1.5, e = 0.99: B = −123.69 < 0
        (
            0.1,
            0.99,
            G0_01,
            194.405,
            VelocityGradient {
                dudx: -1.0,
                dudy: 10.0,
                dvdx: 2.0,
                dvdy: -0.5,
            },
            0.002924994935621629,
        ),
    ];
    for (ep, e, g0, beta, g, theta_ref) in cases {
        let th32 = c.algebraic_granular_temperature(
            ep as f32, g, beta, RHO_P, D_P, e as f32, g0, 0.0, 100.0,
        );
        let th = th32 as f64;
        assert!(
            th > 0.0 && th < 100.0,
            "Θ must be an interior root, got {th} at εp={ep}"
        );
        let g0 = g0 as f64;
        let beta = beta as f64;
        let div = (g.dudx + g.dvdy) as f64;
        let s = 0.5 * (g.dudy + g.dvdx) as f64;
        let dd = (g.dudx as f64).powi(2) + (g.dvdy as f64).powi(2) + 2.0 * s * s;
        let mu = ref_mu(ep, th, e, g0);
        let terms = [
            -ref_pp(ep, th, e, g0) * div,
            ep * mu * 2.0 * dd,
            ep * (ref_lambda(ep, th, e, g0) - 2.0 / 3.0 * mu) * div * div,
            -ref_gamma(ep, th, e, g0),
            -3.0 * beta * th,
        ];
        let residual: f64 = terms.iter().sum();
        let scale: f64 = terms.iter().map(|t| t.abs()).sum();
        assert!(
            residual.abs() <= 1e-3 * scale,
            "energy balance at εp={ep}, e={e}: residual {residual:e}, scale {scale:e}, terms {terms:?}, Θ={th:e}"
        );
        // And the root is the one python3 finds (f32 root of a well-conditioned quadratic).
        assert_rel(th32, theta_ref, 1e-5, &format!("Θ root at εp={ep}, e={e}"));
    }
}

/// (d) Clamping to [theta_min, theta_max].
pub(super) fn granular_temperature_clamps<C: ClosureEval>(c: &C) {
    // εp 0.1, e 0.99, g0 2.22380957, β = 0, ∂u/∂y = 200 1/s:
    // Kμ = 1.6881367405726213, K4 = 12*0.0199*2.22380957*2500*0.01/(7e-4*√π) = 10700.37380753038
    // A = 0.1*1.68813674*200² = 6752.546962290486, Θ = A/K4 = 0.6310571091954175 > 0.1
    let g = VelocityGradient {
        dudx: 0.0,
        dudy: 200.0,
        dvdx: 0.0,
        dvdy: 0.0,
    };
    assert_eq!(
        c.algebraic_granular_temperature(0.1, g, 0.0, RHO_P, D_P, 0.99, G0_01, 1e-6, 0.1),
        0.1
    );
    // with a cap above it the unclamped root comes back
    let th = c.algebraic_granular_temperature(0.1, g, 0.0, RHO_P, D_P, 0.99, G0_01, 1e-6, 1.0);
    assert_rel(
        th,
        0.6310571091954175,
        TOL,
        "unclamped root below theta_max = 1",
    );

    // εp 0.45, e 0.9, β 2706, ∂u/∂y = 0.05: A = 0.45*9.87063662*0.05² = 0.0111044662, B = 8118,
    // x ≈ A/B = 1.3655e-6, Θ = 1.8647e-12 < theta_min = 1e-6 -> 1e-6
    let g = VelocityGradient {
        dudx: 0.0,
        dudy: 0.05,
        dvdx: 0.0,
        dvdy: 0.0,
    };
    assert_eq!(
        c.algebraic_granular_temperature(0.45, g, 2706.0, RHO_P, D_P, 0.9, G0_045, 1e-6, 0.1),
        1e-6
    );

    // e = 1 and β = 0 under shear: nothing dissipates, the balance has no finite root; the result
    // must still be finite and is the cap.
    let g = VelocityGradient {
        dudx: 0.0,
        dudy: 10.0,
        dvdx: 0.0,
        dvdy: 0.0,
    };
    assert_eq!(
        c.algebraic_granular_temperature(0.3, g, 0.0, RHO_P, D_P, 1.0, G0_03, 1e-6, 0.1),
        0.1
    );
}
