// closures.wgsl — WGSL twins of src/closures.rs (pure f32 physics). Composed after common.wgsl
// into the passes that need them (stress, gather_advect). Same formulas, same operation order;
// tests/parity/ checks the kernels that use them against the CPU passes.
//
// WGSL's pow(x, y) is exp2(y · log2(x)): undefined for x < 0 and not guaranteed at x = 0, where
// Rust's powf gives 0 for y > 0. `pow_nonneg` keeps the Rust value at x ≤ 0.

const PI: f32 = 3.14159265358979;

// STIFFNESS_MIN_GAP, the smallest distance to the packing limit (relative to εmax) at which the
// stiffness is evaluated, comes from src/closures.rs in the generated prelude.

fn pow_nonneg(x: f32, y: f32) -> f32 {
    if (x <= 0.0) {
        return 0.0;
    }
    return pow(x, y);
}

// Gidaspow drag as β/εp (kg/m³/s); `slip` = |ug − vp| (m/s).
fn drag_over_solids_fraction(eps_p_in: f32, slip: f32, gas_density: f32, gas_viscosity: f32,
                             diameter: f32) -> f32 {
    let eps_p = clamp(eps_p_in, 0.0, 0.95);
    let eps_g = 1.0 - eps_p;
    if (eps_g < 0.8) {
        return 150.0 * eps_p * gas_viscosity / (eps_g * diameter * diameter)
            + 1.75 * gas_density * slip / diameter;
    }
    let re = gas_density * diameter * slip / gas_viscosity;
    let eg_re = eps_g * re;
    var cd_slip: f32;
    if (eg_re < 1000.0) {
        cd_slip = 24.0 * gas_viscosity / (eps_g * gas_density * diameter)
            * (1.0 + 0.15 * pow_nonneg(eg_re, 0.687));
    } else {
        cd_slip = 0.44 * slip;
    }
    return 0.75 * cd_slip * eps_g * gas_density * pow(eps_g, -2.65) / diameter;
}

// g0 = [1 − (εp/εmax)^(1/3)]^(−1), capped at g0_max.
// 1 − c as (1 − r)/(1 + c + c²): see src/physics/closures.rs radial_distribution.
fn radial_distribution(eps_p: f32, packing_limit: f32, g0_max: f32) -> f32 {
    let gap = max(packing_limit - max(eps_p, 0.0), 0.0) / packing_limit;
    let c = pow_nonneg(1.0 - gap, 1.0 / 3.0);
    let denom = gap / (1.0 + c + c * c);
    if (denom * g0_max <= 1.0) {
        return g0_max;
    }
    return 1.0 / denom;
}

// KTGF solid pressure (Pa).
fn solid_pressure(eps_p: f32, rho_p: f32, theta: f32, e: f32, g0: f32) -> f32 {
    return eps_p * rho_p * theta * (1.0 + 2.0 * (1.0 + e) * eps_p * g0);
}

// Bulk viscosity λp (Pa s).
fn bulk_viscosity(eps_p: f32, rho_p: f32, d_p: f32, theta: f32, e: f32, g0: f32) -> f32 {
    return 4.0 / 3.0 * eps_p * rho_p * d_p * g0 * (1.0 + e) * sqrt(max(theta, 0.0) / PI);
}

// Shear viscosity μp (Pa s), Gidaspow kinetic + collisional.
fn shear_viscosity(eps_p: f32, rho_p: f32, d_p: f32, theta: f32, e: f32, g0: f32) -> f32 {
    return shear_viscosity_kinetic(eps_p, rho_p, d_p, theta, e, g0)
        + shear_viscosity_collisional(eps_p, rho_p, d_p, theta, e, g0);
}

fn shear_viscosity_kinetic(eps_p_in: f32, rho_p: f32, d_p: f32, theta: f32, e: f32, g0: f32) -> f32 {
    let eps_p = max(eps_p_in, 1e-6);
    let a = 1.0 + 0.8 * eps_p * g0 * (1.0 + e);
    return 10.0 * rho_p * d_p * sqrt(max(theta, 0.0) * PI) / (96.0 * eps_p * g0 * (1.0 + e)) * a * a;
}

fn shear_viscosity_collisional(eps_p_in: f32, rho_p: f32, d_p: f32, theta: f32, e: f32,
                               g0: f32) -> f32 {
    let eps_p = max(eps_p_in, 1e-6);
    return 0.8 * eps_p * rho_p * d_p * g0 * (1.0 + e) * sqrt(max(theta, 0.0) / PI);
}

// min(1, εp / ε_fp): bounds the kinetic viscosity's mean free path by the cell (src/closures.rs).
fn free_path_factor(eps_p: f32, free_path_solids_fraction: f32) -> f32 {
    if (eps_p >= free_path_solids_fraction) {
        return 1.0;
    }
    return max(eps_p, 0.0) / free_path_solids_fraction;
}

fn shear_viscosity_free_path_limited(eps_p: f32, rho_p: f32, d_p: f32, theta: f32, e: f32,
                                     g0: f32, free_path_solids_fraction: f32) -> f32 {
    return shear_viscosity_kinetic(eps_p, rho_p, d_p, theta, e, g0)
        * free_path_factor(eps_p, free_path_solids_fraction)
        + shear_viscosity_collisional(eps_p, rho_p, d_p, theta, e, g0);
}

// Collisional dissipation γΘ (W/m³).
fn collisional_dissipation(eps_p: f32, rho_p: f32, d_p: f32, theta: f32, e: f32, g0: f32) -> f32 {
    return 12.0 * (1.0 - e * e) * g0 * rho_p * eps_p * eps_p * pow_nonneg(max(theta, 0.0), 1.5)
        / (d_p * sqrt(PI));
}

// Cell-centred solids velocity gradient (1/s).
struct VelocityGradient {
    dudx: f32,
    dudy: f32,
    dvdx: f32,
    dvdy: f32,
}

fn divergence(g: VelocityGradient) -> f32 {
    return g.dudx + g.dvdy;
}

fn strain_rate_squared(g: VelocityGradient) -> f32 {
    let s = 0.5 * (g.dudy + g.dvdx);
    return g.dudx * g.dudx + g.dvdy * g.dvdy + 2.0 * s * s;
}

// Θ as energy per unit mass that the compression of one cell can supply (src/closures.rs).
fn compression_heating_bound(grad: VelocityGradient, dx: f32, dy: f32) -> f32 {
    let du = dx * grad.dudx;
    let dv = dy * grad.dvdy;
    return (du * du + dv * dv) / 3.0;
}

// The largest Θ whose collisional pressure one explicit step dt can apply without
// overshooting (src/physics/closures.rs, `collisional_impulse_bound`).
fn collisional_impulse_bound(grad: VelocityGradient, dx: f32, dy: f32, dt: f32, eps_p: f32,
                             e: f32, g0: f32) -> f32 {
    if (dt <= 0.0) {
        return 3.4028235e38;  // f32::MAX: no bound (WGSL may assume floats finite)
    }
    let h = min(dx, dy);
    let strain_rate = sqrt(strain_rate_squared(grad));
    return 0.5 * (1.0 + e) * h * h * strain_rate / (dt * (1.0 + 2.0 * (1.0 + e) * max(eps_p, 0.0) * g0));
}

// Non-negative root Θ = x² of K4 x² + b x − a = 0; theta_max where it has none.
fn granular_balance_root(a: f32, b: f32, k4: f32, theta_max: f32) -> f32 {
    var x: f32;
    if (k4 > 0.0) {
        let disc = sqrt(b * b + 4.0 * k4 * a);
        if (b >= 0.0) {
            if (disc + b > 0.0) {
                x = 2.0 * a / (b + disc);
            } else {
                x = 0.0;
            }
        } else {
            x = (disc - b) / (2.0 * k4);
        }
    } else if (b > 0.0) {
        x = a / b;
    } else {
        return theta_max;
    }
    return x * x;
}

// Algebraic Θ with the compression work bounded by `compression_bound` (src/closures.rs,
// `bounded_granular_temperature`): min(Θ_full, Θ without compression work + bound).
fn bounded_granular_temperature(eps_p: f32, grad: VelocityGradient, beta: f32, rho_p: f32,
                                d_p: f32, e: f32, g0: f32, theta_min: f32, theta_max: f32,
                                compression_bound: f32) -> f32 {
    if (eps_p <= 0.0) {
        return theta_min;
    }
    let k1 = eps_p * rho_p * (1.0 + 2.0 * (1.0 + e) * eps_p * g0);
    let k_mu = shear_viscosity(eps_p, rho_p, d_p, 1.0, e, g0);
    let k_lambda = bulk_viscosity(eps_p, rho_p, d_p, 1.0, e, g0);
    let k4 = collisional_dissipation(eps_p, rho_p, d_p, 1.0, e, g0);
    let div = divergence(grad);
    let a = max(eps_p * (k_mu * (2.0 * strain_rate_squared(grad) - 2.0 / 3.0 * div * div)
        + k_lambda * div * div), 0.0);
    let drag = 3.0 * max(beta, 0.0);
    var theta = granular_balance_root(a, k1 * div + drag, k4, theta_max);
    if (div < 0.0) {
        let without = granular_balance_root(a, drag, k4, theta_max);
        theta = min(theta, without + compression_bound);
    }
    return clamp(theta, theta_min, theta_max);
}

// MP-PIC isotropic stress τ (Pa).
fn mppic_stress(eps_p: f32, ps: f32, exponent: f32, packing_limit: f32, eps_small: f32) -> f32 {
    let e = max(eps_p, 0.0);
    return ps * pow_nonneg(e, exponent) / max(packing_limit - e, eps_small * (1.0 - e));
}

// src/physics/closures.rs frictional_pressure: Johnson–Jackson p_f above the onset, the gap to
// εmax bounded below; zero for a zero coefficient (friction off).
fn frictional_pressure(eps_p: f32, coefficient: f32, exponent: f32, gap_exponent: f32,
                       onset: f32, packing_limit: f32) -> f32 {
    if (coefficient <= 0.0 || eps_p <= onset) {
        return 0.0;
    }
    let gap = max(packing_limit - eps_p, STIFFNESS_MIN_GAP * packing_limit);
    return coefficient * pow_nonneg(eps_p - onset, exponent) / pow_nonneg(gap, gap_exponent);
}

// src/physics/closures.rs frictional_stiffness: dp_f/dεp, without the gap's term at its bound.
fn frictional_stiffness(eps_p: f32, coefficient: f32, exponent: f32, gap_exponent: f32,
                        onset: f32, packing_limit: f32) -> f32 {
    let pf = frictional_pressure(eps_p, coefficient, exponent, gap_exponent, onset,
                                 packing_limit);
    if (pf == 0.0) {
        return 0.0;
    }
    let gap = packing_limit - eps_p;
    var gap_term = 0.0;
    if (gap > STIFFNESS_MIN_GAP * packing_limit) {
        gap_term = gap_exponent / gap;
    }
    return pf * (exponent / (eps_p - onset) + gap_term);
}

// The shared packing limiter: MP-PIC τ above the onset, shifted to switch on continuously.
fn packing_limiter_stress(eps_p: f32, onset: f32, ps: f32, exponent: f32, packing_limit: f32,
                          eps_small: f32) -> f32 {
    if (eps_p <= onset) {
        return 0.0;
    }
    return mppic_stress(eps_p, ps, exponent, packing_limit, eps_small)
        - mppic_stress(onset, ps, exponent, packing_limit, eps_small);
}

// src/closures.rs implicit_packing_stress: the packing stress up to the ε_s branch point,
// continued past it with its slope there, past εmax with overpacked_stiffness.
fn implicit_packing_branch() -> f32 {
    return (params.packing_limit - params.mppic_epsilon) / (1.0 - params.mppic_epsilon);
}

fn mppic_stiffness_unfloored(e: f32) -> f32 {
    let gap = max(params.packing_limit - e, STIFFNESS_MIN_GAP * params.packing_limit);
    return params.mppic_pressure * pow_nonneg(e, params.mppic_exponent) / gap
        * (params.mppic_exponent / e + 1.0 / gap);
}

// src/closures.rs overpacked_stiffness: past εmax the slope at the branch or ρp (h/Δt)²,
// whichever is larger (the correction's stress wave crosses a cell per step).
fn overpacked_stiffness() -> f32 {
    let slope = mppic_stiffness_unfloored(implicit_packing_branch());
    if (storage_params.dt <= 0.0) {
        return slope;
    }
    let h = min(params.dx, params.dy);
    return max(slope, params.particle_density * (h / params.dt) * (h / params.dt));
}

fn implicit_packing_tau(e: f32) -> f32 {
    let branch = implicit_packing_branch();
    if (e <= branch) {
        return mppic_stress(e, params.mppic_pressure, params.mppic_exponent, params.packing_limit,
                            params.mppic_epsilon);
    }
    let slope = mppic_stiffness_unfloored(branch);
    let at_branch = mppic_stress(branch, params.mppic_pressure, params.mppic_exponent,
                                 params.packing_limit, params.mppic_epsilon);
    if (e <= params.packing_limit) {
        return at_branch + slope * (e - branch);
    }
    return at_branch + slope * (params.packing_limit - branch)
        + overpacked_stiffness() * (e - params.packing_limit);
}

fn implicit_packing_stress(eps_p: f32) -> f32 {
    if (storage_params.stress_model == STRESS_MPPIC) {
        return implicit_packing_tau(eps_p);
    }
    if (eps_p <= params.limiter_onset) {
        return 0.0;
    }
    return implicit_packing_tau(eps_p) - implicit_packing_tau(params.limiter_onset);
}

fn packing_stress_stiffness(eps_p: f32) -> f32 {
    if (storage_params.stress_model != STRESS_MPPIC && eps_p <= params.limiter_onset) {
        return 0.0;
    }
    if (eps_p > params.packing_limit) {
        return overpacked_stiffness();
    }
    return mppic_stiffness_unfloored(clamp(eps_p, 1e-6, implicit_packing_branch()));
}

// dτ/dεp of the MP-PIC stress (Pa), for the stress-wave time-step limit.
fn mppic_stiffness(eps_p: f32, ps: f32, exponent: f32, packing_limit: f32, eps_small: f32) -> f32 {
    let e = max(eps_p, 1e-6);
    let floor_gap = eps_small * (1.0 - e);
    let gap = packing_limit - e;
    if (gap > floor_gap) {
        let g = max(gap, STIFFNESS_MIN_GAP * packing_limit);
        return ps * pow_nonneg(e, exponent) / g * (exponent / e + 1.0 / g);
    }
    let d = max(floor_gap, STIFFNESS_MIN_GAP * packing_limit);
    return ps * pow_nonneg(e, exponent) / d * (exponent / e + 1.0 / (1.0 - e));
}
