// Expected values are written with the digits the hand calculation (f64 Python) gave.
#![allow(clippy::excessive_precision)]
//! Integration tests of the pure physics closures in `src/physics/closures.rs` (SPEC §2.3–2.4) and of
//! their WGSL twins in `shaders/closures.wgsl`: every table is one generic function over
//! [`ClosureEval`], instantiated once per backend (`cpu::<table>` on `fluidbed::physics::closures`,
//! `gpu::<table>` on the shipped WGSL through the harness in `tests/common/wgsl_harness.rs`).
//! The GPU tables skip with a printed line where no adapter exists, unless
//! FLUIDBED_REQUIRE_GPU=1.
//!
//! This file holds the trait, both backends, the macro and the shared inputs; the tables live one
//! file per closure family (`drag.rs`, `ktgf.rs`, `granular_temperature.rs`, `packing.rs`).
//!
//! Every expected value was computed independently of the Rust code (by hand / python3 in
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

use fluidbed::params::{Params, GRAVITY};
use fluidbed::physics::closures::{self as cpu_closures, VelocityGradient};
use std::sync::Mutex;

#[path = "../common/mod.rs"]
mod common;

use common::wgsl_harness::{closure_harness, ClosureHarness};

mod drag;
mod granular_temperature;
mod ktgf;
mod packing;

use drag::*;
use granular_temperature::*;
use ktgf::*;
use packing::*;

/// The CPU's friction constants from the WGSL twin's flat arguments.
fn friction(
    coefficient: f32,
    exponent: f32,
    gap_exponent: f32,
    onset: f32,
) -> cpu_closures::Friction {
    cpu_closures::Friction {
        coefficient,
        exponent,
        gap_exponent,
        onset,
    }
}

/// The closures the tables call, with the signatures of `fluidbed::physics::closures` (units there).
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
    #[allow(clippy::too_many_arguments)]
    fn collisional_impulse_bound(
        &self,
        g: VelocityGradient,
        dx: f32,
        dy: f32,
        dt: f32,
        eps_p: f32,
        e: f32,
        g0: f32,
    ) -> f32;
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
    fn frictional_pressure(&self, eps_p: f32, fr: f32, n: f32, p: f32, onset: f32, lim: f32)
        -> f32;
    fn frictional_stiffness(
        &self,
        eps_p: f32,
        fr: f32,
        n: f32,
        p: f32,
        onset: f32,
        lim: f32,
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

/// The CPU closures, `fluidbed::physics::closures`.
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
    fn collisional_impulse_bound(
        &self,
        g: VelocityGradient,
        dx: f32,
        dy: f32,
        dt: f32,
        ep: f32,
        e: f32,
        g0: f32,
    ) -> f32 {
        cpu_closures::collisional_impulse_bound(g, dx, dy, dt, ep, e, g0)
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
    fn frictional_pressure(&self, ep: f32, fr: f32, n: f32, p: f32, on: f32, lim: f32) -> f32 {
        cpu_closures::frictional_pressure(ep, friction(fr, n, p, on), lim)
    }
    fn frictional_stiffness(&self, ep: f32, fr: f32, n: f32, p: f32, on: f32, lim: f32) -> f32 {
        cpu_closures::frictional_stiffness(ep, friction(fr, n, p, on), lim)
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
    fn collisional_impulse_bound(
        &self,
        g: VelocityGradient,
        dx: f32,
        dy: f32,
        dt: f32,
        ep: f32,
        e: f32,
        g0: f32,
    ) -> f32 {
        let [a, b, c, d] = slots(g);
        self.plain(
            "collisional_impulse_bound",
            &[a, b, c, d, dx, dy, dt, ep, e, g0],
        )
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
    fn frictional_pressure(&self, ep: f32, fr: f32, n: f32, p: f32, on: f32, lim: f32) -> f32 {
        self.plain("frictional_pressure", &[ep, fr, n, p, on, lim])
    }
    fn frictional_stiffness(&self, ep: f32, fr: f32, n: f32, p: f32, on: f32, lim: f32) -> f32 {
        self.plain("frictional_stiffness", &[ep, fr, n, p, on, lim])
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
    granular_temperature_collisional_impulse_bound_values,
    granular_temperature_satisfies_energy_balance,
    granular_temperature_clamps,
    mppic_stress_values,
    mppic_stress_floor_branch,
    frictional_pressure_values,
    frictional_stiffness_values,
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
