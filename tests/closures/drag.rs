//! §2.3 Gidaspow drag, returned as β/εp.

use super::*;

fn drag<C: ClosureEval>(c: &C, eps_p: f32, slip: f32) -> f32 {
    c.drag_over_solids_fraction(eps_p, slip, RHO_G, MU_G, D_P)
}

/// Ergun branch (εg < 0.8): β/εp = 150 εp μg/(εg dp²) + 1.75 ρg |slip|/dp.
pub(super) fn drag_ergun_branch_dense<C: ClosureEval>(c: &C) {
    // 1.75*1.225/7e-4 = 3062.5 (per m/s of slip)
    // εp = 0.3:  150*0.3*1.7894e-5/(0.7*(7e-4)^2)  = 2347.609329446064
    // εp = 0.45: 150*0.45*1.7894e-5/(0.55*(7e-4)^2) = 4481.799628942486
    // εp = 0.55: 150*0.55*1.7894e-5/(0.45*(7e-4)^2) = 6695.034013605443
    let cases: [(f32, f32, f64); 9] = [
        // 2347.609329446064 + 0
        (0.3, 0.0, 2347.609329446064),
        // 2347.609329446064 + 3062.5*0.5 = 3878.859329446064
        (0.3, 0.5, 3878.859329446064),
        // 2347.609329446064 + 3062.5*3 = 11535.109329446064
        (0.3, 3.0, 11535.109329446064),
        // 4481.799628942486 + 0
        (0.45, 0.0, 4481.799628942486),
        // 4481.799628942486 + 1531.25 = 6013.049628942486
        (0.45, 0.5, 6013.049628942486),
        // 4481.799628942486 + 9187.5 = 13669.299628942486
        (0.45, 3.0, 13669.299628942486),
        // 6695.034013605443 + 0
        (0.55, 0.0, 6695.034013605443),
        // 6695.034013605443 + 1531.25 = 8226.284013605443
        (0.55, 0.5, 8226.284013605443),
        // 6695.034013605443 + 9187.5 = 15882.534013605443
        (0.55, 3.0, 15882.534013605443),
    ];
    for (ep, slip, expected) in cases {
        assert_rel(
            drag(c, ep, slip),
            expected,
            TOL,
            &format!("Ergun β/εp at εp={ep}, slip={slip}"),
        );
    }
}

/// Wen–Yu branch (εg ≥ 0.8, εg Re < 1000). With Cd = 24/(εg Re)[1 + 0.15 (εg Re)^0.687] the
/// β/εp = (3/4) Cd εg ρg |slip| εg^(−2.65)/dp simplifies to 18 μg/dp² [1 + 0.15 (εg Re)^0.687] εg^(−2.65).
pub(super) fn drag_wen_yu_branch_dilute<C: ClosureEval>(c: &C) {
    // 18*1.7894e-5/(7e-4)^2 = 657.3306122448979
    // Re = 1.225*7e-4*slip/1.7894e-5: slip 0.5 -> 23.960545434, slip 3 -> 143.763272605
    // 0.999^-2.65 = 1.00265484375679, 0.9^-2.65 = 1.3220788266842707
    let cases: [(f32, f32, f64); 4] = [
        // εg Re = 0.999*23.960545 = 23.936585, ^0.687 = 8.859632821
        // 657.3306122*(1 + 0.15*8.859632821)*1.002654844 = 1534.9510574618278
        (0.001, 0.5, 1534.9510574618278),
        // εg Re = 0.999*143.763273 = 143.619509, ^0.687 = 30.339305309
        // 657.3306122*(1 + 0.15*30.339305309)*1.002654844 = 3658.460656496919
        (0.001, 3.0, 3658.460656496919),
        // εg Re = 0.9*23.960545 = 21.564491, ^0.687 = 8.246674193
        // 657.3306122*(1 + 0.15*8.246674193)*1.322078827 = 1944.049913867563
        (0.1, 0.5, 1944.049913867563),
        // εg Re = 0.9*143.763273 = 129.386945, ^0.687 = 28.240263583
        // 657.3306122*(1 + 0.15*28.240263583)*1.322078827 = 4550.3429034332
        (0.1, 3.0, 4550.3429034332),
    ];
    for (ep, slip, expected) in cases {
        assert_rel(
            drag(c, ep, slip),
            expected,
            TOL,
            &format!("Wen–Yu β/εp at εp={ep}, slip={slip}"),
        );
    }
}

/// Zero slip must be finite in both branches (no division by Re = 0); at εp → 0 the Wen–Yu
/// branch tends to Stokes drag per unit particle volume, 18 μg/dp².
pub(super) fn drag_zero_slip_is_finite<C: ClosureEval>(c: &C) {
    // εp = 0: 18*1.7894e-5/(7e-4)^2 * 1^-2.65 = 657.3306122448979 (Stokes)
    assert_rel(
        drag(c, 0.0, 0.0),
        657.3306122448979,
        TOL,
        "Stokes limit β/εp at εp=0",
    );
    // εp = 0.001: 657.3306122448979 * 0.999^-2.65 = 657.3306122*1.002654844 = 659.0757223169632
    assert_rel(
        drag(c, 0.001, 0.0),
        659.0757223169632,
        TOL,
        "β/εp at εp=0.001, slip=0",
    );
    // εp = 0.1: 657.3306122448979 * 0.9^-2.65 = 657.3306122*1.322078827 = 869.0428845803879
    assert_rel(
        drag(c, 0.1, 0.0),
        869.0428845803879,
        TOL,
        "β/εp at εp=0.1, slip=0",
    );
    // Ergun at zero slip: 150*0.45*1.7894e-5/(0.55*(7e-4)^2) = 4481.799628942486
    assert_rel(
        drag(c, 0.45, 0.0),
        4481.799628942486,
        TOL,
        "β/εp at εp=0.45, slip=0",
    );
}

/// Branch switch at εg = 0.8: Wen–Yu just above, Ergun just below. The two formulas differ by
/// ~20 % here, so the wrong branch on either side fails.
pub(super) fn drag_branch_switch_at_eps_g_0_8<C: ClosureEval>(c: &C) {
    // εp = 0.19 (εg = 0.81, Wen–Yu): 0.81^-2.65 = 1.7478924239668578,
    // εg Re = 0.81*23.960545 = 19.408042, ^0.687 = 7.670849126,
    // 657.3306122*(1 + 0.15*7.670849126)*1.747892424 = 2470.9486851308693
    assert_rel(
        drag(c, 0.19, 0.5),
        2470.9486851308693,
        TOL,
        "Wen–Yu at εp=0.19",
    );
    // same with slip 3: εg Re = 116.448251, ^0.687 = 26.268383612,
    // 657.3306122*(1 + 0.15*26.268383612)*1.747892424 = 5676.075295034991
    assert_rel(
        drag(c, 0.19, 3.0),
        5676.075295034991,
        TOL,
        "Wen–Yu at εp=0.19, slip 3",
    );
    // εp = 0.21 (εg = 0.79, Ergun): 150*0.21*1.7894e-5/(0.79*(7e-4)^2) + 1531.25
    //   = 1456.1121157323687 + 1531.25 = 2987.3621157323687
    assert_rel(
        drag(c, 0.21, 0.5),
        2987.3621157323687,
        TOL,
        "Ergun at εp=0.21",
    );
    // 1456.1121157323687 + 9187.5 = 10643.612115732369
    assert_rel(
        drag(c, 0.21, 3.0),
        10643.612115732369,
        TOL,
        "Ergun at εp=0.21, slip 3",
    );
}

/// Cd switch at εg Re = 1000 (εp = 0.1, εg = 0.9). Needs a slip of ~23 m/s for 700 µm in air.
pub(super) fn drag_cd_switch_at_eg_re_1000<C: ClosureEval>(c: &C) {
    // slip 22.96: Re = 1.225*7e-4*22.96/1.7894e-5 = 1100.268246, εg Re = 990.241422 < 1000,
    // (εg Re)^0.687 = 114.307342495,
    // β/εp = 657.3306122*(1 + 0.15*114.307342495)*1.322078827 = 15769.740282145698
    // (the 0.44 branch would give 0.75*0.44*22.96*1.225*0.9^-1.65/7e-4 = 15776.97479508368,
    //  4.6e-4 away, so the wrong branch fails at 1e-5)
    assert_rel(
        drag(c, 0.1, 22.96),
        15769.740282145698,
        TOL,
        "Cd formula branch, εg Re = 990",
    );
    // slip 23.43: Re = 1122.791159, εg Re = 1010.512043 ≥ 1000: Cd = 0.44,
    // β/εp = 0.75*0.44*23.43*0.9*1.225*0.9^-2.65/7e-4 = 0.75*0.44*23.43*1.225*0.9^-1.65/7e-4
    //      = 16099.935516063179
    // (the Re-dependent formula would give 15978.625698270213, 0.75 % away)
    assert_rel(
        drag(c, 0.1, 23.43),
        16099.935516063179,
        TOL,
        "Cd = 0.44 branch, εg Re = 1010",
    );
}

/// SPEC §2.3: a single parcel in still gas reaches the Schiller–Naumann terminal velocity, i.e.
/// (β/εp)|_{εp→0} · vt = (ρp − ρg) g. Bisection on the drag function itself.
pub(super) fn drag_single_particle_terminal_velocity<C: ClosureEval>(c: &C) {
    fn terminal<C: ClosureEval>(c: &C, rho_p: f32, d_p: f32) -> f32 {
        let weight = (rho_p - RHO_G) * GRAVITY;
        let (mut lo, mut hi) = (0.01f32, 20.0f32);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if c.drag_over_solids_fraction(0.0, mid, RHO_G, MU_G, d_p) * mid < weight {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    }
    // python3 bisection of 18 μ/d² (1 + 0.15 Re^0.687) vt = (ρp − ρg) 9.81:
    // 700 µm, 2500 kg/m³: vt = 4.9957233 m/s (Re = 239.4), SPEC: 5.00 m/s
    // 500 µm, 2660 kg/m³: vt = 3.8352965 m/s (Re = 131.3), SPEC: 3.84 m/s
    // Bisection on f32 drag: 1e-5 relative is well within what f32 resolves here.
    let vt = terminal(c, 2500.0, 7e-4);
    assert_rel(vt, 4.9957233131519, TOL, "terminal velocity 700 µm");
    assert!((vt - 5.00).abs() < 0.005, "SPEC: 5.00 m/s, got {vt}");
    let vt = terminal(c, 2660.0, 5e-4);
    assert_rel(vt, 3.8352964855012814, TOL, "terminal velocity 500 µm");
    assert!((vt - 3.84).abs() < 0.005, "SPEC: 3.84 m/s, got {vt}");
}
