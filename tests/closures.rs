// Expected values are written with the digits the hand calculation (f64 Python) gave.
#![allow(clippy::excessive_precision)]
//! Integration tests of the pure physics closures in `src/closures.rs` (SPEC §2.3–2.4) and of
//! their WGSL twins in `shaders/closures.wgsl`: every table is one generic function over
//! [`ClosureEval`], instantiated once per backend (`cpu::<table>` on `fluidbed::closures`,
//! `gpu::<table>` on the shipped WGSL through the harness in `tests/common/wgsl_harness.rs`).
//! The GPU tables skip with a printed line where no adapter exists, unless
//! FLUIDBED_REQUIRE_GPU=1.
//!
//! Every expected value below was computed independently of the Rust code (by hand / python3 in
//! f64, from the formulas in SPEC §2.3–2.4); the arithmetic is written out above each assertion.
//! Inputs are realistic for the paper's beds: 700 µm, 2500 kg/m³ glass in air (ρg = 1.225 kg/m³,
//! μg = 1.7894e-5 Pa s), εmax = 0.6.
//!
//! The closures compute in f32 (about 6e-8 relative per operation), so the default relative
//! tolerance is 1e-5. Where a value is a difference of near-equal numbers (e.g. 1 − (εp/εmax)^(1/3)
//! near εmax, or a finite difference) the tolerance is wider and the reason is given next to it.
//! Where the distance to εmax matters, the expected value is computed from the f32-rounded inputs
//! (e.g. 0.59f32 = 0.5899999737739563, 0.6f32 = 0.6000000238418579), and that is said in a comment.
//! The same tolerances hold on the device: Vulkan allows division and sqrt 2.5–3 ulp and pow
//! (exp2 ∘ log2) a few ulp more, a few 1e-7 relative per operation, which the amplification
//! stated next to each wider tolerance keeps inside it.

use fluidbed::closures::{self as cpu_closures, VelocityGradient};
use fluidbed::params::{Params, GRAVITY};
use std::sync::Mutex;

mod common;

use common::wgsl_harness::{closure_harness, ClosureHarness};

/// The closures the tables call, with the signatures of `fluidbed::closures` (units there).
/// Implemented by the CPU functions ([`Cpu`]) and by their WGSL twins on the device ([`Gpu`]).
#[allow(clippy::too_many_arguments)]
trait ClosureEval {
    fn drag_over_solids_fraction(
        &self,
        eps_p: f32,
        slip: f32,
        gas_density: f32,
        gas_viscosity: f32,
        diameter: f32,
    ) -> f32;
    fn radial_distribution(&self, eps_p: f32, packing_limit: f32, g0_max: f32) -> f32;
    fn solid_pressure(&self, eps_p: f32, rho_p: f32, theta: f32, e: f32, g0: f32) -> f32;
    fn bulk_viscosity(&self, eps_p: f32, rho_p: f32, d_p: f32, theta: f32, e: f32, g0: f32) -> f32;
    fn shear_viscosity(&self, eps_p: f32, rho_p: f32, d_p: f32, theta: f32, e: f32, g0: f32)
        -> f32;
    fn collisional_dissipation(
        &self,
        eps_p: f32,
        rho_p: f32,
        d_p: f32,
        theta: f32,
        e: f32,
        g0: f32,
    ) -> f32;
    fn divergence(&self, g: VelocityGradient) -> f32;
    fn strain_rate_squared(&self, g: VelocityGradient) -> f32;
    fn compression_heating_bound(&self, g: VelocityGradient, dx: f32, dy: f32) -> f32;
    fn algebraic_granular_temperature(
        &self,
        eps_p: f32,
        grad: VelocityGradient,
        beta: f32,
        rho_p: f32,
        d_p: f32,
        e: f32,
        g0: f32,
        theta_min: f32,
        theta_max: f32,
    ) -> f32;
    fn bounded_granular_temperature(
        &self,
        eps_p: f32,
        grad: VelocityGradient,
        beta: f32,
        rho_p: f32,
        d_p: f32,
        e: f32,
        g0: f32,
        theta_min: f32,
        theta_max: f32,
        compression_bound: f32,
    ) -> f32;
    fn mppic_stress(
        &self,
        eps_p: f32,
        ps: f32,
        exponent: f32,
        packing_limit: f32,
        eps_small: f32,
    ) -> f32;
    fn packing_limiter_stress(
        &self,
        eps_p: f32,
        onset: f32,
        ps: f32,
        exponent: f32,
        packing_limit: f32,
        eps_small: f32,
    ) -> f32;
    fn mppic_stiffness(
        &self,
        eps_p: f32,
        ps: f32,
        exponent: f32,
        packing_limit: f32,
        eps_small: f32,
    ) -> f32;
    fn overpacked_stiffness(&self, p: &Params) -> f32;
    fn packing_stress_stiffness(&self, p: &Params, eps_p: f32) -> f32;
    fn implicit_packing_stress(&self, p: &Params, eps_p: f32) -> f32;
}

/// The CPU closures, `fluidbed::closures`.
struct Cpu;

impl ClosureEval for Cpu {
    fn drag_over_solids_fraction(&self, ep: f32, slip: f32, rho: f32, mu: f32, d: f32) -> f32 {
        cpu_closures::drag_over_solids_fraction(ep, slip, rho, mu, d)
    }
    fn radial_distribution(&self, ep: f32, lim: f32, g0_max: f32) -> f32 {
        cpu_closures::radial_distribution(ep, lim, g0_max)
    }
    fn solid_pressure(&self, ep: f32, rho: f32, th: f32, e: f32, g0: f32) -> f32 {
        cpu_closures::solid_pressure(ep, rho, th, e, g0)
    }
    fn bulk_viscosity(&self, ep: f32, rho: f32, d: f32, th: f32, e: f32, g0: f32) -> f32 {
        cpu_closures::bulk_viscosity(ep, rho, d, th, e, g0)
    }
    fn shear_viscosity(&self, ep: f32, rho: f32, d: f32, th: f32, e: f32, g0: f32) -> f32 {
        cpu_closures::shear_viscosity(ep, rho, d, th, e, g0)
    }
    fn collisional_dissipation(&self, ep: f32, rho: f32, d: f32, th: f32, e: f32, g0: f32) -> f32 {
        cpu_closures::collisional_dissipation(ep, rho, d, th, e, g0)
    }
    fn divergence(&self, g: VelocityGradient) -> f32 {
        g.divergence()
    }
    fn strain_rate_squared(&self, g: VelocityGradient) -> f32 {
        g.strain_rate_squared()
    }
    fn compression_heating_bound(&self, g: VelocityGradient, dx: f32, dy: f32) -> f32 {
        cpu_closures::compression_heating_bound(g, dx, dy)
    }
    fn algebraic_granular_temperature(
        &self,
        ep: f32,
        g: VelocityGradient,
        beta: f32,
        rho: f32,
        d: f32,
        e: f32,
        g0: f32,
        t_min: f32,
        t_max: f32,
    ) -> f32 {
        cpu_closures::algebraic_granular_temperature(ep, g, beta, rho, d, e, g0, t_min, t_max)
    }
    fn bounded_granular_temperature(
        &self,
        ep: f32,
        g: VelocityGradient,
        beta: f32,
        rho: f32,
        d: f32,
        e: f32,
        g0: f32,
        t_min: f32,
        t_max: f32,
        bound: f32,
    ) -> f32 {
        cpu_closures::bounded_granular_temperature(ep, g, beta, rho, d, e, g0, t_min, t_max, bound)
    }
    fn mppic_stress(&self, ep: f32, ps: f32, b: f32, lim: f32, es: f32) -> f32 {
        cpu_closures::mppic_stress(ep, ps, b, lim, es)
    }
    fn packing_limiter_stress(&self, ep: f32, on: f32, ps: f32, b: f32, lim: f32, es: f32) -> f32 {
        cpu_closures::packing_limiter_stress(ep, on, ps, b, lim, es)
    }
    fn mppic_stiffness(&self, ep: f32, ps: f32, b: f32, lim: f32, es: f32) -> f32 {
        cpu_closures::mppic_stiffness(ep, ps, b, lim, es)
    }
    fn overpacked_stiffness(&self, p: &Params) -> f32 {
        cpu_closures::overpacked_stiffness(p)
    }
    fn packing_stress_stiffness(&self, p: &Params, ep: f32) -> f32 {
        cpu_closures::packing_stress_stiffness(p, ep)
    }
    fn implicit_packing_stress(&self, p: &Params, ep: f32) -> f32 {
        cpu_closures::implicit_packing_stress(p, ep)
    }
}

/// The WGSL twins in `shaders/closures.wgsl`, one device dispatch per call.
struct Gpu(&'static Mutex<ClosureHarness>);

impl Gpu {
    /// The shared harness, or `None` (after a printed skip line) without an adapter.
    fn new(test_name: &str) -> Option<Gpu> {
        closure_harness(test_name).map(Gpu)
    }

    /// `closure` at one call, `params` as the uniform (only the implicit packing stress reads it).
    fn call(&self, closure: &str, args: &[f32], params: &Params) -> f32 {
        // A panicking table (a failed assertion) never holds the lock, so poisoning only
        // follows a harness panic, which has already failed its own test.
        let harness = self.0.lock().unwrap_or_else(|e| e.into_inner());
        harness.eval(closure, &[args], params)[0]
    }

    /// A call of a closure that does not read `params`.
    fn plain(&self, closure: &str, args: &[f32]) -> f32 {
        self.call(closure, args, &bytemuck::Zeroable::zeroed())
    }
}

/// A gradient as the harness passes it (four slots, the WGSL struct's field order).
fn slots(g: VelocityGradient) -> [f32; 4] {
    [g.dudx, g.dudy, g.dvdx, g.dvdy]
}

impl ClosureEval for Gpu {
    fn drag_over_solids_fraction(&self, ep: f32, slip: f32, rho: f32, mu: f32, d: f32) -> f32 {
        self.plain("drag_over_solids_fraction", &[ep, slip, rho, mu, d])
    }
    fn radial_distribution(&self, ep: f32, lim: f32, g0_max: f32) -> f32 {
        self.plain("radial_distribution", &[ep, lim, g0_max])
    }
    fn solid_pressure(&self, ep: f32, rho: f32, th: f32, e: f32, g0: f32) -> f32 {
        self.plain("solid_pressure", &[ep, rho, th, e, g0])
    }
    fn bulk_viscosity(&self, ep: f32, rho: f32, d: f32, th: f32, e: f32, g0: f32) -> f32 {
        self.plain("bulk_viscosity", &[ep, rho, d, th, e, g0])
    }
    fn shear_viscosity(&self, ep: f32, rho: f32, d: f32, th: f32, e: f32, g0: f32) -> f32 {
        self.plain("shear_viscosity", &[ep, rho, d, th, e, g0])
    }
    fn collisional_dissipation(&self, ep: f32, rho: f32, d: f32, th: f32, e: f32, g0: f32) -> f32 {
        self.plain("collisional_dissipation", &[ep, rho, d, th, e, g0])
    }
    fn divergence(&self, g: VelocityGradient) -> f32 {
        self.plain("divergence", &slots(g))
    }
    fn strain_rate_squared(&self, g: VelocityGradient) -> f32 {
        self.plain("strain_rate_squared", &slots(g))
    }
    fn compression_heating_bound(&self, g: VelocityGradient, dx: f32, dy: f32) -> f32 {
        let [a, b, c, d] = slots(g);
        self.plain("compression_heating_bound", &[a, b, c, d, dx, dy])
    }
    /// WGSL has no unbounded twin: the stress pass always bounds the compression work, and an
    /// unbounded Θ is the bounded one with the bound disabled.
    fn algebraic_granular_temperature(
        &self,
        ep: f32,
        g: VelocityGradient,
        beta: f32,
        rho: f32,
        d: f32,
        e: f32,
        g0: f32,
        t_min: f32,
        t_max: f32,
    ) -> f32 {
        self.bounded_granular_temperature(ep, g, beta, rho, d, e, g0, t_min, t_max, f32::INFINITY)
    }
    fn bounded_granular_temperature(
        &self,
        ep: f32,
        g: VelocityGradient,
        beta: f32,
        rho: f32,
        d: f32,
        e: f32,
        g0: f32,
        t_min: f32,
        t_max: f32,
        bound: f32,
    ) -> f32 {
        // The CPU disables the bound with +∞; a shader may assume no infinities (WGSL allows
        // it), so the harness disables it with f32::MAX, past any Θ, which min() then ignores.
        let bound = if bound == f32::INFINITY {
            f32::MAX
        } else {
            bound
        };
        let [a, b, c, dd] = slots(g);
        self.plain(
            "bounded_granular_temperature",
            &[ep, a, b, c, dd, beta, rho, d, e, g0, t_min, t_max, bound],
        )
    }
    fn mppic_stress(&self, ep: f32, ps: f32, b: f32, lim: f32, es: f32) -> f32 {
        self.plain("mppic_stress", &[ep, ps, b, lim, es])
    }
    fn packing_limiter_stress(&self, ep: f32, on: f32, ps: f32, b: f32, lim: f32, es: f32) -> f32 {
        self.plain("packing_limiter_stress", &[ep, on, ps, b, lim, es])
    }
    fn mppic_stiffness(&self, ep: f32, ps: f32, b: f32, lim: f32, es: f32) -> f32 {
        self.plain("mppic_stiffness", &[ep, ps, b, lim, es])
    }
    fn overpacked_stiffness(&self, p: &Params) -> f32 {
        self.call("overpacked_stiffness", &[], p)
    }
    fn packing_stress_stiffness(&self, p: &Params, ep: f32) -> f32 {
        self.call("packing_stress_stiffness", &[ep], p)
    }
    fn implicit_packing_stress(&self, p: &Params, ep: f32) -> f32 {
        self.call("implicit_packing_stress", &[ep], p)
    }
}

/// Each table as a `#[test]` on both backends: `cpu::<table>` and `gpu::<table>`.
macro_rules! on_both_backends {
    ($($table:ident),* $(,)?) => {
        mod cpu {
            $( #[test] fn $table() { super::$table(&super::Cpu); } )*
        }
        mod gpu {
            $(
                #[test]
                fn $table() {
                    if let Some(gpu) = super::Gpu::new(concat!("gpu::", stringify!($table))) {
                        super::$table(&gpu);
                    }
                }
            )*
        }
    };
}

on_both_backends![
    drag_ergun_branch_dense,
    drag_wen_yu_branch_dilute,
    drag_zero_slip_is_finite,
    drag_branch_switch_at_eps_g_0_8,
    drag_cd_switch_at_eg_re_1000,
    drag_single_particle_terminal_velocity,
    radial_distribution_values,
    radial_distribution_cap,
    solid_pressure_values,
    bulk_viscosity_values,
    shear_viscosity_values,
    collisional_dissipation_values,
    velocity_gradient_invariants,
    granular_temperature_pure_shear_hand_root,
    granular_temperature_zero_gradient_gives_theta_min,
    granular_temperature_compression_heating_is_bounded,
    granular_temperature_satisfies_energy_balance,
    granular_temperature_clamps,
    mppic_stress_values,
    mppic_stress_floor_branch,
    packing_limiter_zero_below_onset_and_continuous,
    mppic_stiffness_hand_values,
    mppic_stiffness_matches_finite_difference,
    overpacked_stiffness_is_a_cell_per_step,
];

/// The harness shader (the shipped closures.wgsl, composed as the passes compose it, plus the
/// harness's entry points) validates with naga, no adapter needed: a closure whose WGSL
/// signature drifts from the harness's argument list fails here on every machine.
#[test]
fn closure_harness_shader_validates() {
    if let Err(e) =
        fluidbed::gpu::validate_wgsl("closure harness", &common::wgsl_harness::shader_source())
    {
        panic!("{e}");
    }
}

const RHO_P: f32 = 2500.0;
const D_P: f32 = 7e-4;
const RHO_G: f32 = 1.225;
const MU_G: f32 = 1.7894e-5;
const EPS_MAX: f32 = 0.6;

/// Default relative tolerance: f32 arithmetic, a handful of operations per closure.
const TOL: f64 = 1e-5;

// g0 = [1 − (εp/0.6)^(1/3)]^(−1) at the test fractions (python3, f64), passed as inputs to the
// KTGF closures so that those tests do not depend on `radial_distribution`.
const G0_0001: f32 = 1.13451117; // εp = 0.001
const G0_01: f32 = 2.22380957; // εp = 0.1
const G0_03: f32 = 4.8473221; // εp = 0.3
const G0_045: f32 = 10.9361684; // εp = 0.45
const G0_055: f32 = 34.9806668; // εp = 0.55

#[track_caller]
fn assert_rel(actual: f32, expected: f64, tol: f64, what: &str) {
    let a = actual as f64;
    assert!(
        expected != 0.0,
        "{what}: use an exact check for a zero expectation"
    );
    let rel = ((a - expected) / expected).abs();
    assert!(
        a.is_finite() && rel <= tol,
        "{what}: got {a:e}, expected {expected:e} (relative error {rel:e} > {tol:e})"
    );
}

fn drag<C: ClosureEval>(c: &C, eps_p: f32, slip: f32) -> f32 {
    c.drag_over_solids_fraction(eps_p, slip, RHO_G, MU_G, D_P)
}

// ---------------------------------------------------------------------------------------------
// §2.3 Gidaspow drag, returned as β/εp
// ---------------------------------------------------------------------------------------------

/// Ergun branch (εg < 0.8): β/εp = 150 εp μg/(εg dp²) + 1.75 ρg |slip|/dp.
fn drag_ergun_branch_dense<C: ClosureEval>(c: &C) {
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
fn drag_wen_yu_branch_dilute<C: ClosureEval>(c: &C) {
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
fn drag_zero_slip_is_finite<C: ClosureEval>(c: &C) {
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
fn drag_branch_switch_at_eps_g_0_8<C: ClosureEval>(c: &C) {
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
fn drag_cd_switch_at_eg_re_1000<C: ClosureEval>(c: &C) {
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
fn drag_single_particle_terminal_velocity<C: ClosureEval>(c: &C) {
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

// ---------------------------------------------------------------------------------------------
// §2.4 KTGF closures
// ---------------------------------------------------------------------------------------------

fn radial_distribution_values<C: ClosureEval>(c: &C) {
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
    // εp = 0.55: 1/(1 − (11/12)^(1/3)) = 1/(1 − 0.971413) = 34.98066684890492.
    // 1 − r^(1/3) = 0.0286 amplifies f32 rounding ~35×: tolerance 3e-5.
    assert_rel(
        c.radial_distribution(0.55, EPS_MAX, g0_max),
        34.98066684890492,
        3e-5,
        "g0(0.55)",
    );
    // εp = 0.59, below the cap: from the f32 inputs 0.59f32/0.6f32 = 0.98333324,
    // 1/(1 − 0.98333324^(1/3)) = 178.99537102045198 (decimal inputs: 178.996265).
    // 1 − r^(1/3) = 0.0056 amplifies f32 rounding ~180×: tolerance 1e-4.
    assert_rel(
        c.radial_distribution(0.59, EPS_MAX, g0_max),
        178.99537102045198,
        1e-4,
        "g0(0.59)",
    );
}

/// g0 is capped: εp ≥ εmax (and anything whose formula value exceeds g0_max) gives g0_max.
fn radial_distribution_cap<C: ClosureEval>(c: &C) {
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

fn solid_pressure_values<C: ClosureEval>(c: &C) {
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

fn bulk_viscosity_values<C: ClosureEval>(c: &C) {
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

fn shear_viscosity_values<C: ClosureEval>(c: &C) {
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

fn collisional_dissipation_values<C: ClosureEval>(c: &C) {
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

fn velocity_gradient_invariants<C: ClosureEval>(c: &C) {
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

// ---------------------------------------------------------------------------------------------
// Granular temperature (algebraic balance)
// ---------------------------------------------------------------------------------------------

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
fn granular_temperature_pure_shear_hand_root<C: ClosureEval>(c: &C) {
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
fn granular_temperature_zero_gradient_gives_theta_min<C: ClosureEval>(c: &C) {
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
fn granular_temperature_compression_heating_is_bounded<C: ClosureEval>(c: &C) {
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

/// (c) The returned Θ satisfies
/// 0 = −p_p ∇·v + εp μp 2 D:D + εp (λp − ⅔ μp)(∇·v)² − γΘ − 3βΘ
/// to 1e-3 of the largest term, for shear with expansion, compression, dilute and dense cells.
/// The residual is evaluated in f64 with the independent reference closures above.
fn granular_temperature_satisfies_energy_balance<C: ClosureEval>(c: &C) {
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
fn granular_temperature_clamps<C: ClosureEval>(c: &C) {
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

// ---------------------------------------------------------------------------------------------
// MP-PIC stress, packing limiter, stiffness
// ---------------------------------------------------------------------------------------------

const PS: f32 = 10.0;
const B_EXP: f32 = 3.0;
const EPS_S: f32 = 1e-7;

fn mppic_stress_values<C: ClosureEval>(c: &C) {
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
fn mppic_stress_floor_branch<C: ClosureEval>(c: &C) {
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

fn packing_limiter_zero_below_onset_and_continuous<C: ClosureEval>(c: &C) {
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

fn mppic_stiffness_hand_values<C: ClosureEval>(c: &C) {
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
fn mppic_stiffness_matches_finite_difference<C: ClosureEval>(c: &C) {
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
fn overpacked_stiffness_is_a_cell_per_step<C: ClosureEval>(c: &C) {
    let case = fluidbed::case::load_case(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/hernandez_bubbling.toml"),
        &[
            "domain.nx=30".into(),
            "domain.ny=42".into(),
            "model.stress=mppic".into(),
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
