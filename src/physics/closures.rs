//! Physics closures: small pure functions in `f32` (the precision of both backends).
//! The WGSL twins in `shaders/common.wgsl` are tested against these.
//!
//! Notation follows SPEC §2: εp solids fraction, εg = 1 − εp, Θ granular temperature (m²/s²).

use std::f32::consts::PI;

/// Gidaspow drag (Ergun below εg = 0.8, Wen–Yu above), returned as β/εp (kg/m³/s) so it stays
/// finite as εp → 0. `slip` = |ug − vp| (m/s).
#[inline]
pub fn drag_over_solids_fraction(
    eps_p: f32,
    slip: f32,
    gas_density: f32,
    gas_viscosity: f32,
    diameter: f32,
) -> f32 {
    let eps_p = eps_p.clamp(0.0, 0.95);
    let eps_g = 1.0 - eps_p;
    if eps_g < 0.8 {
        150.0 * eps_p * gas_viscosity / (eps_g * diameter * diameter)
            + 1.75 * gas_density * slip / diameter
    } else {
        let re = gas_density * diameter * slip / gas_viscosity;
        let eg_re = eps_g * re;
        // Cd·|slip| written without dividing by Re, so zero slip is finite (Stokes limit).
        let cd_slip = if eg_re < 1000.0 {
            24.0 * gas_viscosity / (eps_g * gas_density * diameter)
                * (1.0 + 0.15 * eg_re.powf(0.687))
        } else {
            0.44 * slip
        };
        0.75 * cd_slip * eps_g * gas_density * eps_g.powf(-2.65) / diameter
    }
}

/// Radial distribution function g0 = [1 − (εp/εmax)^(1/3)]^(−1), capped at `g0_max`.
///
/// 1 − c with c = r^(1/3), r = εp/εmax, is taken as (1 − r)/(1 + c + c²), with 1 − r from the
/// exact difference εmax − εp: near εmax the plain 1 − c loses pow's few ulp over its own size,
/// so within δ of εmax g0 carried a relative error ~ulp/δ (4e-5 at the cells a packed bed holds
/// within 1e-3 of εmax), and the two backends' pow differ there.
#[inline]
pub fn radial_distribution(eps_p: f32, packing_limit: f32, g0_max: f32) -> f32 {
    let gap = (packing_limit - eps_p.max(0.0)).max(0.0) / packing_limit;
    let c = (1.0 - gap).powf(1.0 / 3.0);
    let denom = gap / (1.0 + c + c * c);
    if denom * g0_max <= 1.0 {
        g0_max
    } else {
        1.0 / denom
    }
}

/// KTGF solid pressure p_p = εp ρp Θ + 2 ρp (1+e) εp² g0 Θ (Pa), eq. 8.
#[inline]
pub fn solid_pressure(eps_p: f32, rho_p: f32, theta: f32, e: f32, g0: f32) -> f32 {
    eps_p * rho_p * theta * (1.0 + 2.0 * (1.0 + e) * eps_p * g0)
}

/// Bulk viscosity λp = (4/3) εp ρp dp g0 (1+e) (Θ/π)^(1/2) (Pa s), eq. 10.
#[inline]
pub fn bulk_viscosity(eps_p: f32, rho_p: f32, d_p: f32, theta: f32, e: f32, g0: f32) -> f32 {
    4.0 / 3.0 * eps_p * rho_p * d_p * g0 * (1.0 + e) * (theta.max(0.0) / PI).sqrt()
}

/// Shear viscosity μp (Pa s), eq. 11 (Gidaspow's kinetic + collisional form).
/// The kinetic part carries 1/εp; callers use εp μp, which stays finite.
#[inline]
pub fn shear_viscosity(eps_p: f32, rho_p: f32, d_p: f32, theta: f32, e: f32, g0: f32) -> f32 {
    shear_viscosity_kinetic(eps_p, rho_p, d_p, theta, e, g0)
        + shear_viscosity_collisional(eps_p, rho_p, d_p, theta, e, g0)
}

/// The kinetic part of [`shear_viscosity`] (Pa s).
#[inline]
pub fn shear_viscosity_kinetic(
    eps_p: f32,
    rho_p: f32,
    d_p: f32,
    theta: f32,
    e: f32,
    g0: f32,
) -> f32 {
    let eps_p = eps_p.max(1e-6);
    let a = 1.0 + 0.8 * eps_p * g0 * (1.0 + e);
    10.0 * rho_p * d_p * (theta.max(0.0) * PI).sqrt() / (96.0 * eps_p * g0 * (1.0 + e)) * a * a
}

/// The collisional part of [`shear_viscosity`] (Pa s).
#[inline]
pub fn shear_viscosity_collisional(
    eps_p: f32,
    rho_p: f32,
    d_p: f32,
    theta: f32,
    e: f32,
    g0: f32,
) -> f32 {
    let eps_p = eps_p.max(1e-6);
    0.8 * eps_p * rho_p * d_p * g0 * (1.0 + e) * (theta.max(0.0) / PI).sqrt()
}

/// Factor on the kinetic viscosity that bounds its mean free path dp/(6√2 εp) by the cell:
/// min(1, εp / ε_fp) with ε_fp = dp/(6√2 h) (`Params::free_path_solids_fraction`; 0 = no
/// bound). The kinetic part grows as 1/εp, so past the bound it stays at its value at ε_fp.
#[inline]
pub fn free_path_factor(eps_p: f32, free_path_solids_fraction: f32) -> f32 {
    if eps_p >= free_path_solids_fraction {
        1.0
    } else {
        eps_p.max(0.0) / free_path_solids_fraction
    }
}

/// Shear viscosity with the kinetic part's mean free path bounded ([`free_path_factor`]).
#[inline]
#[allow(clippy::too_many_arguments)]
pub fn shear_viscosity_free_path_limited(
    eps_p: f32,
    rho_p: f32,
    d_p: f32,
    theta: f32,
    e: f32,
    g0: f32,
    free_path_solids_fraction: f32,
) -> f32 {
    shear_viscosity_kinetic(eps_p, rho_p, d_p, theta, e, g0)
        * free_path_factor(eps_p, free_path_solids_fraction)
        + shear_viscosity_collisional(eps_p, rho_p, d_p, theta, e, g0)
}

/// Collisional dissipation γΘ = 12 (1 − e²) g0 ρp εp² Θ^(3/2) / (dp √π) (W/m³).
#[inline]
pub fn collisional_dissipation(
    eps_p: f32,
    rho_p: f32,
    d_p: f32,
    theta: f32,
    e: f32,
    g0: f32,
) -> f32 {
    12.0 * (1.0 - e * e) * g0 * rho_p * eps_p * eps_p * theta.max(0.0).powf(1.5) / (d_p * PI.sqrt())
}

/// Cell-centred solids velocity gradient (1/s): ∂u/∂x, ∂u/∂y, ∂v/∂x, ∂v/∂y.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VelocityGradient {
    pub dudx: f32,
    pub dudy: f32,
    pub dvdx: f32,
    pub dvdy: f32,
}

impl VelocityGradient {
    pub fn divergence(&self) -> f32 {
        self.dudx + self.dvdy
    }
    /// D:D with D the symmetric part of ∇v.
    pub fn strain_rate_squared(&self) -> f32 {
        let s = 0.5 * (self.dudy + self.dvdx);
        self.dudx * self.dudx + self.dvdy * self.dvdy + 2.0 * s * s
    }
}

/// Algebraic granular temperature: the root Θ ≥ 0 of the local balance (paper eq. 12 without
/// convection and diffusion)
///
/// 0 = (−p_p I + τp) : ∇v̄p − γΘ − 3 β Θ.
///
/// Every term is a power of √Θ times a coefficient (p_p = K1 Θ, μp = Kμ √Θ, λp = Kλ √Θ,
/// γΘ = K4 Θ^(3/2)), so with x = √Θ the balance divided by x is the quadratic
/// K4 x² + (K1 ∇·v + 3β) x − A = 0, A = εp [Kμ (2 D:D − ⅔ (∇·v)²) + Kλ (∇·v)²] ≥ 0,
/// whose non-negative root is taken in a cancellation-free form. Result clamped to
/// [theta_min, theta_max]. `beta` is the cell drag coefficient (kg/m³/s). The paper's closure
/// as written; the stress pass uses [`bounded_granular_temperature`].
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn algebraic_granular_temperature(
    eps_p: f32,
    grad: VelocityGradient,
    beta: f32,
    rho_p: f32,
    d_p: f32,
    e: f32,
    g0: f32,
    theta_min: f32,
    theta_max: f32,
) -> f32 {
    bounded_granular_temperature(
        eps_p,
        grad,
        beta,
        rho_p,
        d_p,
        e,
        g0,
        theta_min,
        theta_max,
        f32::INFINITY,
    )
}

/// The granular energy per unit mass, as Θ (m²/s²), that the compression of one cell can
/// supply: the kinetic energy ½|δv|² of the normal relative motion across it,
/// δv = (dx ∂u/∂x, dy ∂v/∂y), shared among three fluctuation components ((3/2) Θ = ½|δv|²).
#[inline]
pub fn compression_heating_bound(grad: VelocityGradient, dx: f32, dy: f32) -> f32 {
    let (du, dv) = (dx * grad.dudx, dy * grad.dvdy);
    (du * du + dv * dv) / 3.0
}

/// The largest granular temperature (m²/s²) whose collisional pressure one explicit step Δt (s)
/// can apply without overshooting: Θ comes from the strain rate S = √(D:D) (1/s), and p_p ∝ Θ
/// pushes the cell's solids apart, so the impulse p_p Δt must stay below ½(1+e) εp ρp h² S,
/// what reverses a relative approach h S between two halves of a cell (the reduced mass) with
/// restitution e. With p_p = εp ρp Θ (1 + 2(1+e) εp g0), h the smaller cell side:
/// Θ ≤ ½(1+e) h² S / (Δt (1 + 2(1+e) εp g0)).
/// Near εmax, g0 makes p_p answer a compaction front with ~10⁴ Pa; applied explicitly to the
/// parcels that impulse overshoots, the rebound strains the next cell harder, and the bed blows
/// apart within a few steps at any Δt the stress-wave limit allows (docs/decisions/0023).
/// `f32::MAX` (no bound) for Δt ≤ 0, before the first step: finite, as WGSL may assume floats are.
#[inline]
pub fn collisional_impulse_bound(
    grad: VelocityGradient,
    dx: f32,
    dy: f32,
    dt: f32,
    eps_p: f32,
    e: f32,
    g0: f32,
) -> f32 {
    if dt <= 0.0 {
        return f32::MAX;
    }
    let h = dx.min(dy);
    let strain_rate = grad.strain_rate_squared().sqrt();
    0.5 * (1.0 + e) * h * h * strain_rate / (dt * (1.0 + 2.0 * (1.0 + e) * eps_p.max(0.0) * g0))
}

/// [`algebraic_granular_temperature`] with the compression work −p_p ∇·v̄p bounded by the
/// energy the compression can supply (`compression_bound`, m²/s², from
/// [`compression_heating_bound`]): Θ = min(Θ_full, Θ_nc + bound), Θ_nc the root without the
/// compression work. That work is linear in Θ, so as e → 1 (γΘ → 0) the balance has no finite
/// root: an algebraic Θ stores no energy, and without a bound the compression "heats" the cell
/// to the cap, whose p_p then blows the bed apart (SPEC §2.4). Expansion (∇·v̄p ≥ 0) is a sink
/// and is kept whole; `f32::INFINITY` disables the bound.
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn bounded_granular_temperature(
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
) -> f32 {
    if eps_p <= 0.0 {
        return theta_min;
    }
    let k1 = eps_p * rho_p * (1.0 + 2.0 * (1.0 + e) * eps_p * g0);
    // Coefficients of √Θ in μp and λp: the closures evaluated at Θ = 1.
    let k_mu = shear_viscosity(eps_p, rho_p, d_p, 1.0, e, g0);
    let k_lambda = bulk_viscosity(eps_p, rho_p, d_p, 1.0, e, g0);
    let k4 = collisional_dissipation(eps_p, rho_p, d_p, 1.0, e, g0);
    let div = grad.divergence();
    let a = (eps_p
        * (k_mu * (2.0 * grad.strain_rate_squared() - 2.0 / 3.0 * div * div)
            + k_lambda * div * div))
        .max(0.0);
    let drag = 3.0 * beta.max(0.0);
    let full = granular_balance_root(a, k1 * div + drag, k4, theta_max);
    let theta = if div < 0.0 && compression_bound < f32::INFINITY {
        let without = granular_balance_root(a, drag, k4, theta_max);
        full.min(without + compression_bound)
    } else {
        full
    };
    theta.clamp(theta_min, theta_max)
}

/// The non-negative root Θ = x² of K4 x² + b x − a = 0 (a ≥ 0), cancellation-free;
/// `theta_max` where the balance has none (K4 = 0 and b ≤ 0).
#[inline]
fn granular_balance_root(a: f32, b: f32, k4: f32, theta_max: f32) -> f32 {
    let x = if k4 > 0.0 {
        let disc = (b * b + 4.0 * k4 * a).sqrt();
        if b >= 0.0 {
            if disc + b > 0.0 {
                2.0 * a / (b + disc)
            } else {
                0.0
            }
        } else {
            (disc - b) / (2.0 * k4)
        }
    } else if b > 0.0 {
        a / b
    } else {
        // e = 1 with nothing to dissipate: the balance has no finite root.
        return theta_max;
    };
    x * x
}

/// MP-PIC isotropic stress τ = Ps εp^b / max(εmax − εp, ε_s (1 − εp)) (Pa), paper eq. 1.
#[inline]
pub fn mppic_stress(eps_p: f32, ps: f32, exponent: f32, packing_limit: f32, eps_small: f32) -> f32 {
    let e = eps_p.max(0.0);
    ps * e.powf(exponent) / (packing_limit - e).max(eps_small * (1.0 - e))
}

/// Johnson–Jackson frictional pressure p_f = Fr (εp − εmin)^n / (εmax − εp)^p (Pa) for εp above
/// the onset εmin, zero below it and for Fr = 0 (friction off). The gap to εmax is bounded
/// below by [`STIFFNESS_MIN_GAP`] εmax, so a cell at or past εmax gets a large, finite value. The
/// same in both KTGF models; the paper has none (`model.friction`).
#[inline]
pub fn frictional_pressure(eps_p: f32, f: Friction, packing_limit: f32) -> f32 {
    if f.coefficient <= 0.0 || eps_p <= f.onset {
        return 0.0;
    }
    let gap = (packing_limit - eps_p).max(STIFFNESS_MIN_GAP * packing_limit);
    f.coefficient * (eps_p - f.onset).powf(f.exponent) / gap.powf(f.gap_exponent)
}

/// The frictional pressure's constants ([`frictional_pressure`]): Fr (Pa; 0: off), n, p, εmin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Friction {
    pub coefficient: f32,
    pub exponent: f32,
    pub gap_exponent: f32,
    pub onset: f32,
}

impl Friction {
    /// The step's constants (`Params::friction_*`).
    pub fn of(p: &crate::params::Params) -> Friction {
        Friction {
            coefficient: p.friction_coefficient,
            exponent: p.friction_exponent,
            gap_exponent: p.friction_gap_exponent,
            onset: p.friction_onset,
        }
    }
}

/// dp_f/dεp of [`frictional_pressure`] (Pa), for the stress-wave time-step limit: p_f (n / (εp −
/// εmin) + p / gap), without the gap's term where the gap is at its bound (it no longer shrinks).
#[inline]
pub fn frictional_stiffness(eps_p: f32, f: Friction, packing_limit: f32) -> f32 {
    let pf = frictional_pressure(eps_p, f, packing_limit);
    if pf == 0.0 {
        return 0.0;
    }
    let floor = STIFFNESS_MIN_GAP * packing_limit;
    let gap = packing_limit - eps_p;
    let gap_term = if gap > floor {
        f.gap_exponent / gap
    } else {
        0.0
    };
    pf * (f.exponent / (eps_p - f.onset) + gap_term)
}

/// The packing limiter shared by all models: the MP-PIC stress above the onset fraction, shifted
/// by its value at the onset so it switches on continuously (no force jump at the onset).
#[inline]
pub fn packing_limiter_stress(
    eps_p: f32,
    onset: f32,
    ps: f32,
    exponent: f32,
    packing_limit: f32,
    eps_small: f32,
) -> f32 {
    if eps_p <= onset {
        0.0
    } else {
        mppic_stress(eps_p, ps, exponent, packing_limit, eps_small)
            - mppic_stress(onset, ps, exponent, packing_limit, eps_small)
    }
}

/// The packing stress the implicit correction carries (Pa): the model's packing stress (the
/// MP-PIC τ for `mppic`, the shared limiter for the KTGF models) up to
/// the ε_s branch point ε_b = (εmax − ε_s)/(1 − ε_s), continued past it with its slope there
/// ([`packing_stress_stiffness`]) — C¹, and as stiff past ε_b as just below it, where the floored
/// τ would soften ~50× (ε_s = 0.01) and let a strong jet pack cells past εmax + 0.1 — and past
/// εmax with at least [`overpacked_stiffness`].
#[inline]
pub fn implicit_packing_stress(p: &crate::params::Params, eps_p: f32) -> f32 {
    let branch = implicit_packing_branch(p);
    let tau = |e: f32| {
        let m = |e| {
            mppic_stress(
                e,
                p.mppic_pressure,
                p.mppic_exponent,
                p.packing_limit,
                p.mppic_epsilon,
            )
        };
        let slope = mppic_stiffness_unfloored(p, branch);
        if e <= branch {
            m(e)
        } else if e <= p.packing_limit {
            m(branch) + slope * (e - branch)
        } else {
            m(branch)
                + slope * (p.packing_limit - branch)
                + overpacked_stiffness(p) * (e - p.packing_limit)
        }
    };
    if p.stress_model == crate::params::STRESS_MPPIC {
        tau(eps_p)
    } else if eps_p <= p.limiter_onset {
        0.0
    } else {
        tau(eps_p) - tau(p.limiter_onset)
    }
}

/// The ε_s floor's branch point ε_b = (εmax − ε_s)/(1 − ε_s) of the MP-PIC denominator.
#[inline]
pub fn implicit_packing_branch(p: &crate::params::Params) -> f32 {
    (p.packing_limit - p.mppic_epsilon) / (1.0 - p.mppic_epsilon)
}

/// ∂τ/∂εp of the MP-PIC τ without its ε_s floor (Pa), the gap to εmax bounded below by
/// [`STIFFNESS_MIN_GAP`] εmax.
#[inline]
pub fn mppic_stiffness_unfloored(p: &crate::params::Params, e: f32) -> f32 {
    let gap = (p.packing_limit - e).max(STIFFNESS_MIN_GAP * p.packing_limit);
    p.mppic_pressure * e.powf(p.mppic_exponent) / gap * (p.mppic_exponent / e + 1.0 / gap)
}

/// The stiffness the implicit packing correction uses (Pa): ∂τ/∂εp of
/// the MP-PIC τ below its ε_s branch point ε_b = (εmax − ε_s)/(1 − ε_s), its value at ε_b
/// from there to εmax, and [`overpacked_stiffness`] past εmax; zero below the limiter's onset
/// for the KTGF models. On the floor branch the
/// stress's own derivative falls ~50× (ε_s = 0.01), which would make an over-filled cell among
/// the softest, so the correction could not empty it; held at its largest value it stays the
/// stiffest. Not steeper below εmax: ε_s is what keeps the stiffness at the scale of one
/// parcel's share of a cell's εp (a few 10⁻³ at ~40 parcels per cell) finite, and a correction
/// that stiff would turn parcel noise into velocity kicks; past εmax the flow, not noise, packed
/// the cell.
#[inline]
pub fn packing_stress_stiffness(p: &crate::params::Params, eps_p: f32) -> f32 {
    if p.stress_model != crate::params::STRESS_MPPIC && eps_p <= p.limiter_onset {
        return 0.0;
    }
    if eps_p > p.packing_limit {
        return overpacked_stiffness(p);
    }
    mppic_stiffness_unfloored(p, eps_p.clamp(1e-6, implicit_packing_branch(p)))
}

/// ∂τ/∂εp of the implicit packing stress past εmax (Pa): the slope at the branch point or
/// ρp (h/Δt)² (h the smaller cell side, Δt `p.dt`, the step the correction uses), whichever is
/// larger. At ρp (h/Δt)² the correction's stress wave crosses a cell per step, its diffusion
/// number Δt²τ′/(ρp h²) is 1, and a cell packed past εmax is emptied to about εmax in one solve.
/// The branch slope alone is far softer where the flow is fast (1.3 MPa, a 23 m/s wave, 0.28
/// cells a step on the reduced bubbling bed at Δt = 2·10⁻⁴ s): a stream meeting packed solids
/// at Δv packs them by about εp Δv/c, 0.06–0.1 past εmax for the 2–4 m/s of a bed blown out at
/// 6–8 m/s. Only cells past εmax see it, so a bed that stays below εmax is unchanged.
#[inline]
pub fn overpacked_stiffness(p: &crate::params::Params) -> f32 {
    let slope = mppic_stiffness_unfloored(p, implicit_packing_branch(p));
    if p.dt <= 0.0 {
        return slope;
    }
    let h = p.dx.min(p.dy);
    slope.max(p.particle_density * (h / p.dt) * (h / p.dt))
}

/// Smallest distance to the packing limit, relative to εmax, at which the stiffness is evaluated:
/// keeps the time-step limit finite for a cell that overshoots εmax for a moment.
pub const STIFFNESS_MIN_GAP: f32 = 1e-4;

/// dτ/dεp of the MP-PIC stress (Pa), for the stress-wave time-step limit. Consistent with
/// [`mppic_stress`]: on the ε_s floor branch the denominator no longer shrinks, so only the εp^b
/// factor stiffens.
#[inline]
pub fn mppic_stiffness(
    eps_p: f32,
    ps: f32,
    exponent: f32,
    packing_limit: f32,
    eps_small: f32,
) -> f32 {
    let e = eps_p.max(1e-6);
    let floor = eps_small * (1.0 - e);
    let gap = packing_limit - e;
    if gap > floor {
        let gap = gap.max(STIFFNESS_MIN_GAP * packing_limit);
        ps * e.powf(exponent) / gap * (exponent / e + 1.0 / gap)
    } else {
        let d = floor.max(STIFFNESS_MIN_GAP * packing_limit);
        ps * e.powf(exponent) / d * (exponent / e + 1.0 / (1.0 - e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn quadratic_root_satisfies_balance() {
        let grad = VelocityGradient {
            dudx: 0.3,
            dudy: 2.0,
            dvdx: -0.5,
            dvdy: -0.1,
        };
        let (ep, rho, d, e) = (0.4f32, 2500.0f32, 7e-4f32, 0.9f32);
        let g0 = radial_distribution(ep, 0.6, 1000.0);
        let beta = 2000.0;
        let t = algebraic_granular_temperature(ep, grad, beta, rho, d, e, g0, 0.0, 100.0);
        let pp = solid_pressure(ep, rho, t, e, g0);
        let mu = shear_viscosity(ep, rho, d, t, e, g0);
        let la = bulk_viscosity(ep, rho, d, t, e, g0);
        let div = grad.divergence();
        let prod = -pp * div
            + ep * mu * 2.0 * grad.strain_rate_squared()
            + ep * (la - 2.0 / 3.0 * mu) * div * div;
        let res = prod - collisional_dissipation(ep, rho, d, t, e, g0) - 3.0 * beta * t;
        assert!(
            res.abs() < 1e-3 * prod.abs(),
            "residual {res} vs production {prod}"
        );
    }
}
