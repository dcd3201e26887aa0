//! §2.4 KTGF closures: g0, solid pressure, viscosities, dissipation, gradient invariants.

use super::*;

pub(super) fn radial_distribution_values<C: ClosureEval>(c: &C) {
    let g0_max = 1000.0;
    // εp = 0.001: 1/(1 − (0.001/0.6)^(1/3)) = 1/(1 − 0.118563) = 1.1345111731933535
    assert_rel(
        c.radial_distribution(0.001, EPS_MAX, g0_max),
        1.1345111731933535,
        TOL,
        "g0(0.001)",
    );
    // εp = 0.1: 1/(1 − (1/6)^(1/3)) = 1/(1 − 0.550321) = 2.223809568345353
    assert_rel(
        c.radial_distribution(0.1, EPS_MAX, g0_max),
        2.223809568345353,
        TOL,
        "g0(0.1)",
    );
    // εp = 0.3: 1/(1 − 0.5^(1/3)) = 1/(1 − 0.793701) = 4.847322101863074
    assert_rel(
        c.radial_distribution(0.3, EPS_MAX, g0_max),
        4.847322101863074,
        TOL,
        "g0(0.3)",
    );
    // εp = 0.45: 1/(1 − 0.75^(1/3)) = 1/(1 − 0.908560) = 10.936168434558907
    assert_rel(
        c.radial_distribution(0.45, EPS_MAX, g0_max),
        10.936168434558907,
        TOL,
        "g0(0.45)",
    );
    // εp = 0.55: 1/(1 − (11/12)^(1/3)) = 1/(1 − 0.971413) = 34.98066684890492. Near εmax the
    // formula is taken as (1 + c + c²)/(1 − r) (`radial_distribution`), so f32 rounding is not
    // amplified by 1/(1 − c) and the tolerance is the others'.
    assert_rel(
        c.radial_distribution(0.55, EPS_MAX, g0_max),
        34.98066684890492,
        TOL,
        "g0(0.55)",
    );
    // εp = 0.59, below the cap: from the f32 inputs 0.59f32/0.6f32 = 0.98333324,
    // 1/(1 − 0.98333324^(1/3)) = 178.99537102045198 (decimal inputs: 178.996265).
    assert_rel(
        c.radial_distribution(0.59, EPS_MAX, g0_max),
        178.99537102045198,
        TOL,
        "g0(0.59)",
    );
    // εp = 0.598, just below the cap (a packed bed's cells sit there): from the f32 inputs
    // 898.9840590824101. 1 − r^(1/3) = 1.1e-3 took pow's few ulp up ~900× before.
    assert_rel(
        c.radial_distribution(0.598, EPS_MAX, g0_max),
        898.9840590824101,
        TOL,
        "g0(0.598)",
    );
}

/// g0 is capped: εp ≥ εmax (and anything whose formula value exceeds g0_max) gives g0_max.
pub(super) fn radial_distribution_cap<C: ClosureEval>(c: &C) {
    let g0_max = 1000.0f32;
    // εp = 0.6 = εmax: formula diverges (1/0) -> g0_max
    assert_eq!(c.radial_distribution(0.6, EPS_MAX, g0_max), g0_max);
    // εp = 0.7 > εmax: g0_max
    assert_eq!(c.radial_distribution(0.7, EPS_MAX, g0_max), g0_max);
    // εp = 0.599: formula gives 1/(1 − (0.599/0.6)^(1/3)) = 1798.9996 > 1000 -> g0_max
    assert_eq!(c.radial_distribution(0.599, EPS_MAX, g0_max), g0_max);
    // with a higher cap the same εp = 0.599 is below it: f32 inputs give 1798.915590681282;
    // 1 − r^(1/3) = 5.6e-4 amplifies f32 rounding ~1800×: tolerance 1e-3.
    assert_rel(
        c.radial_distribution(0.599, EPS_MAX, 1e4),
        1798.915590681282,
        1e-3,
        "g0(0.599), cap 1e4",
    );
    // εp = 0: g0 = 1/(1 − 0) = 1
    assert_eq!(c.radial_distribution(0.0, EPS_MAX, g0_max), 1.0);
}

pub(super) fn solid_pressure_values<C: ClosureEval>(c: &C) {
    // p_p = εp ρp Θ + 2 ρp (1+e) εp² g0 Θ
    let cases: [(f32, f32, f32, f32, f64); 5] = [
        // 0.001*2500*0.05 + 2*2500*1.9*0.001²*1.13451117*0.05 = 0.125 + 5.388928e-4 = 0.12553889280575
        (0.001, 0.05, 0.9, G0_0001, 0.12553889280575),
        // 0.1*2500*1e-3 + 2*2500*1.99*0.01*2.22380957*1e-3 = 0.25 + 0.221269052 = 0.471269052215
        (0.1, 1e-3, 0.99, G0_01, 0.471269052215),
        // 0.3*2500*0.01 + 2*2500*1.9*0.09*4.8473221*0.01 = 7.5 + 41.444603955 = 48.944603955
        (0.3, 0.01, 0.9, G0_03, 48.944603955),
        // 0.45*2500*0.1 + 2*2500*1.9*0.2025*10.9361684*0.1 = 112.5 + 2103.84539595 = 2216.34539595
        (0.45, 0.1, 0.9, G0_045, 2216.34539595),
        // 0.55*2500*1e-3 + 2*2500*1.99*0.3025*34.9806668*1e-3 = 1.375 + 105.287434485 = 106.662434485
        (0.55, 1e-3, 0.99, G0_055, 106.66243448465),
    ];
    for (ep, th, e, g0, expected) in cases {
        assert_rel(
            c.solid_pressure(ep, RHO_P, th, e, g0),
            expected,
            TOL,
            &format!("p_p at εp={ep}, Θ={th}, e={e}"),
        );
    }
}

pub(super) fn bulk_viscosity_values<C: ClosureEval>(c: &C) {
    // λp = (4/3) εp ρp dp g0 (1+e) (Θ/π)^(1/2); (Θ/π)^(1/2): Θ=0.05 -> 0.126156626101,
    // Θ=1e-3 -> 0.0178412411615, Θ=0.01 -> 0.0564189583548, Θ=0.1 -> 0.178412411615
    let cases: [(f32, f32, f32, f32, f64); 5] = [
        // 4/3*0.001*2500*7e-4*1.13451117*1.9*0.126156626 = 6.345257165662414e-4
        (0.001, 0.05, 0.9, G0_0001, 6.345257165662414e-4),
        // 4/3*0.1*2500*7e-4*2.22380957*1.99*0.0178412412 = 0.01842266777003558
        (0.1, 1e-3, 0.99, G0_01, 0.01842266777003558),
        // 4/3*0.3*2500*7e-4*4.8473221*1.9*0.0564189584 = 0.36372954871047114
        (0.3, 0.01, 0.9, G0_03, 0.36372954871047114),
        // 4/3*0.45*2500*7e-4*10.9361684*1.9*0.178412412 = 3.892540615259198
        (0.45, 0.1, 0.9, G0_045, 3.892540615259198),
        // 4/3*0.55*2500*7e-4*34.9806668*1.99*0.0178412412 = 1.593843584173858
        (0.55, 1e-3, 0.99, G0_055, 1.593843584173858),
    ];
    for (ep, th, e, g0, expected) in cases {
        assert_rel(
            c.bulk_viscosity(ep, RHO_P, D_P, th, e, g0),
            expected,
            TOL,
            &format!("λp at εp={ep}, Θ={th}, e={e}"),
        );
    }
}

pub(super) fn shear_viscosity_values<C: ClosureEval>(c: &C) {
    // μp = 10 ρp dp √(Θπ)/(96 εp g0 (1+e)) [1 + 0.8 εp g0 (1+e)]² + 0.8 εp ρp dp g0 (1+e) √(Θ/π)
    let cases: [(f32, f32, f32, f32, f64); 5] = [
        // a = 1 + 0.8*0.001*1.13451117*1.9 = 1.001724457;
        // 10*2500*7e-4*√(0.05π)/(96*0.001*1.13451117*1.9)*a² = 33.63263788426538
        // + 0.8*0.001*2500*7e-4*1.13451117*1.9*0.126156626 = 3.8071543e-4  -> 33.63301859969532
        (0.001, 0.05, 0.9, G0_0001, 33.63301859969532),
        // a = 1 + 0.8*0.1*2.22380957*1.99 = 1.354030484;
        // 10*2500*7e-4*√(1e-3π)/(96*0.1*2.22380957*1.99)*a² = 0.04232997035820129
        // + 0.8*0.1*2500*7e-4*2.22380957*1.99*0.0178412412 = 0.01105360066 -> 0.05338357102022264
        (0.1, 1e-3, 0.99, G0_01, 0.05338357102022264),
        // a = 1 + 0.8*0.3*4.8473221*1.9 = 3.210378878;
        // 10*2500*7e-4*√(0.01π)/(96*0.3*4.8473221*1.9)*a² = 0.1205251264631324
        // + 0.8*0.3*2500*7e-4*4.8473221*1.9*0.0564189584 = 0.2182377292 -> 0.3387628556894151
        (0.3, 0.01, 0.9, G0_03, 0.3387628556894151),
        // a = 1 + 0.8*0.45*10.9361684*1.9 = 8.480339186;
        // 10*2500*7e-4*√(0.1π)/(96*0.45*10.9361684*1.9)*a² = 0.7858449996678578
        // + 0.8*0.45*2500*7e-4*10.9361684*1.9*0.178412412 = 2.335524369 -> 3.1213693688233772
        (0.45, 0.1, 0.9, G0_045, 3.1213693688233772),
        // a = 1 + 0.8*0.55*34.9806668*1.99 = 31.62907185;
        // 10*2500*7e-4*√(1e-3π)/(96*0.55*34.9806668*1.99)*a² = 0.2669751246596075
        // + 0.8*0.55*2500*7e-4*34.9806668*1.99*0.0178412412 = 0.9563061505 -> 1.2232812751639224
        (0.55, 1e-3, 0.99, G0_055, 1.2232812751639224),
    ];
    for (ep, th, e, g0, expected) in cases {
        assert_rel(
            c.shear_viscosity(ep, RHO_P, D_P, th, e, g0),
            expected,
            TOL,
            &format!("μp at εp={ep}, Θ={th}, e={e}"),
        );
    }
}

pub(super) fn collisional_dissipation_values<C: ClosureEval>(c: &C) {
    // γΘ = 12 (1 − e²) g0 ρp εp² Θ^(3/2) / (dp √π); Θ^(3/2): 0.05 -> 0.0111803399,
    // 1e-3 -> 3.16227766e-5, 0.01 -> 1e-3, 0.1 -> 0.0316227766; √π = 1.7724538509
    let cases: [(f32, f32, f32, f32, f64); 5] = [
        // 12*0.19*1.13451117*2500*1e-6*0.0111803399/(7e-4*1.7724538509) = 0.058272769888736455
        (0.001, 0.05, 0.9, G0_0001, 0.058272769888736455),
        // 12*0.0199*2.22380957*2500*0.01*3.16227766e-5/(7e-4*1.7724538509) = 0.3383755304700419
        (0.1, 1e-3, 0.99, G0_01, 0.3383755304700419),
        // 12*0.19*4.8473221*2500*0.09*1e-3/(7e-4*1.7724538509) = 2004.2240439148404
        (0.3, 0.01, 0.9, G0_03, 2004.2240439148404),
        // 12*0.19*10.9361684*2500*0.2025*0.0316227766/(7e-4*1.7724538509) = 321730.3977918317
        (0.45, 0.1, 0.9, G0_045, 321730.3977918317),
        // 12*0.0199*34.9806668*2500*0.3025*3.16227766e-5/(7e-4*1.7724538509) = 161.01072942164515
        (0.55, 1e-3, 0.99, G0_055, 161.01072942164515),
    ];
    for (ep, th, e, g0, expected) in cases {
        // 1 − e² at e = 0.99 is 0.0199, computed in f32 from 0.99f32² (≈ 1.2e-6 relative
        // cancellation error, 60× amplified): still within 1e-5.
        assert_rel(
            c.collisional_dissipation(ep, RHO_P, D_P, th, e, g0),
            expected,
            TOL,
            &format!("γΘ at εp={ep}, Θ={th}, e={e}"),
        );
    }
    // Elastic collisions (e = 1) dissipate nothing.
    assert_eq!(
        c.collisional_dissipation(0.45, RHO_P, D_P, 0.1, 1.0, G0_045),
        0.0
    );
}

pub(super) fn velocity_gradient_invariants<C: ClosureEval>(c: &C) {
    let g = VelocityGradient {
        dudx: 0.3,
        dudy: 2.0,
        dvdx: -0.5,
        dvdy: -0.1,
    };
    // ∇·v = 0.3 + (−0.1) = 0.2
    assert_rel(c.divergence(g), 0.2, TOL, "divergence");
    // D = [[0.3, 0.75], [0.75, −0.1]], D:D = 0.09 + 0.01 + 2*0.75² = 1.225
    assert_rel(c.strain_rate_squared(g), 1.225, TOL, "D:D");
    // Pure rotation (dudy = −dvdx): D = 0 off-diagonal -> D:D = 0
    let rot = VelocityGradient {
        dudx: 0.0,
        dudy: 3.0,
        dvdx: -3.0,
        dvdy: 0.0,
    };
    assert_eq!(c.strain_rate_squared(rot), 0.0);
}
