//! The compact viscous stress of `ktgf-stress` (SPEC §3.3) against analytic divergences, and the
//! Johnson–Jackson wall, on both backends (the GPU skips with a printed line without an adapter,
//! unless FLUIDBED_REQUIRE_GPU=1).
//!
//! Sinusoidal v̄p with uniform εp and Θ pinned (θmin = θmax), so εpμp and εpλp are uniform
//! constants the test reads back: a_int at interior faces must equal the continuous
//! −(εpμp) k² A sin(k s)/(εp ρp) times the discrete symbol of the stencil, with h the cell size:
//! - shear modes (A sin ky, 0), (0, A sin kx): σxy at corners from face-adjacent differences,
//!   differenced once more, is the three-point second difference, S = 4 sin²(kh/2)/(kh)²
//!   (0.950 at π/4, 0.811 at π/2, 0.405 at π; the old centre-to-centre stencil gave
//!   sin²(kh)/(kh)²: 0.811, 0.405, 0);
//! - normal modes (A sin kx, 0), (0, A sin ky), coefficient (4/3 εpμp + εpλp): v̄p is
//!   cell-centred, so ∂u/∂x at the centre is the central difference and its face difference
//!   has N = 2 sin(kh) sin(kh/2)/(kh)² (0.877 at π/4, 0.573 at π/2), as before.
//!
//! Tolerance 1e-5 of the largest expected |a_int|: the velocities are rounded to f32 (6e-8 A)
//! and a second difference of four of them carries ≤ 2.4e-7 A against a signal ≥ 0.59 A (kh ≥
//! π/4), and the GPU adds a few ulp per division and sqrt (tests/parity/): ~1e-6, with a
//! margin of ten. The two backends are also compared with each other to that bound.

use fluidbed::backend::Backend;
use fluidbed::init::seed_parcels;
use fluidbed::io::case::Case;
use fluidbed::params::{Params, STRESS_KTGF_PRESSURE, STRESS_KTGF_STRESS};
use fluidbed::physics::closures::{
    algebraic_granular_temperature, radial_distribution, VelocityGradient,
};
use fluidbed::solver::case_grid;
use fluidbed::state::Fields;
use std::f64::consts::PI;

mod common;

use common::backends::{make_backend, BackendKind};
use common::compare::assert_close;
use common::download;

const KINDS: [BackendKind; 2] = [BackendKind::Cpu, BackendKind::Gpu];

/// The reduced jet bed (38 × 67 cells of 15 mm) with `ktgf-stress` and implicit packing (no
/// limiter stress below εmax).
fn jet_bed() -> (Case, Params) {
    let case = common::shipped_case(
        "kuipers_single_bubble.toml",
        &["domain.nx=38", "domain.ny=67", "bed.parcels=45000"],
    );
    let mut p = Params::from_case(&case, &case_grid(&case));
    p.stress_model = STRESS_KTGF_STRESS;
    p.packing_implicit = 1;
    (case, p)
}

/// One stress pass of backend `kind` on `fields` (None: no GPU adapter, already printed).
fn stress_on(
    kind: BackendKind,
    case: &Case,
    p: &Params,
    fields: &Fields,
    name: &str,
) -> Option<Fields> {
    let mut be = make_backend(kind, p, name)?;
    be.upload(&seed_parcels(case), fields).unwrap();
    be.set_params(p).unwrap();
    be.stress();
    Some(download(be.as_mut()).1)
}

/// Uniform εp, no drag, v̄p(x, y) at the cell centres.
fn fields_with(p: &Params, eps: f32, v: impl Fn(f64, f64) -> [f64; 2]) -> Fields {
    let g = p.grid();
    let mut f = Fields::new(&g);
    for c in 0..g.n_cells() {
        let (i, j) = g.cell_ij(c);
        let (x, y) = (
            (i as f64 + 0.5) * g.dx as f64,
            (j as f64 + 0.5) * g.dy as f64,
        );
        let w = v(x, y);
        f.solids_fraction[c] = eps;
        f.solids_fraction_prev[c] = eps;
        f.solids_velocity[c] = [w[0] as f32, w[1] as f32];
    }
    f
}

fn shear_symbol(kh: f64) -> f64 {
    4.0 * (kh / 2.0).sin().powi(2) / (kh * kh)
}

fn normal_symbol(kh: f64) -> f64 {
    2.0 * kh.sin() * (kh / 2.0).sin() / (kh * kh)
}

/// A sinusoidal mode: which velocity component, along which axis.
#[derive(Clone, Copy, Debug)]
enum Mode {
    /// (A sin ky, 0): shear, felt at x-faces.
    UAlongY,
    /// (0, A sin kx): shear, felt at y-faces.
    VAlongX,
    /// (A sin kx, 0): normal stress, x-faces.
    UAlongX,
    /// (0, A sin ky): normal stress, y-faces.
    VAlongY,
}

/// For `mode` at k h = `kh`: the computed and the expected (continuous × symbol) a_int at the
/// interior faces the wall, distributor and outlet do not reach, and the continuous values.
fn check_mode(kind: BackendKind, mode: Mode, kh: f64) -> Option<(Vec<f32>, f64)> {
    let (case, mut p) = jet_bed();
    let theta = 1e-2;
    (p.theta_min, p.theta_max) = (theta, theta);
    let g = p.grid();
    let (dx, dy) = (g.dx as f64, g.dy as f64);
    let amplitude = 0.2;
    let h = match mode {
        Mode::UAlongY | Mode::VAlongY => dy,
        Mode::VAlongX | Mode::UAlongX => dx,
    };
    let k = kh / h;
    let eps = 0.4f32;
    let f = fields_with(&p, eps, |x, y| match mode {
        Mode::UAlongY => [amplitude * (k * y).sin(), 0.0],
        Mode::VAlongX => [0.0, amplitude * (k * x).sin()],
        Mode::UAlongX => [amplitude * (k * x).sin(), 0.0],
        Mode::VAlongY => [0.0, amplitude * (k * y).sin()],
    });
    let name = format!("viscous_stress {mode:?} kh={kh:.3}");
    let out = stress_on(kind, &case, &p, &f, &name)?;
    let emu = out.solids_shear_viscosity[0] as f64;
    let elam = out.solids_bulk_viscosity[0] as f64;
    assert!(emu > 0.0 && elam > 0.0);
    for c in 0..g.n_cells() {
        assert_eq!(out.solids_shear_viscosity[c] as f64, emu, "εpμp is uniform");
        assert_eq!(out.granular_temperature[c], theta, "Θ is pinned");
    }
    let solids_mass = eps as f64 * p.particle_density as f64;
    let (coef, symbol) = match mode {
        Mode::UAlongY | Mode::VAlongX => (emu, shear_symbol(kh)),
        Mode::UAlongX | Mode::VAlongY => (4.0 / 3.0 * emu + elam, normal_symbol(kh)),
    };
    // (computed, expected, continuous) per compared face.
    let mut rows = Vec::new();
    match mode {
        Mode::UAlongY | Mode::UAlongX => {
            // x-faces: i = 1 and nx − 1 touch a wall cell (its ∂u/∂x sees the wall), rows 0 and
            // ny − 1 a traction-free corner.
            for j in 1..g.ny - 1 {
                for i in 2..g.nx - 1 {
                    let s = match mode {
                        Mode::UAlongY => (j as f64 + 0.5) * dy,
                        _ => i as f64 * dx,
                    };
                    let cont = -coef * k * k * amplitude * (k * s).sin() / solids_mass;
                    rows.push((out.stress_accel_x[g.xface(i, j)], cont * symbol, cont));
                }
            }
        }
        Mode::VAlongX | Mode::VAlongY => {
            // y-faces: columns 0 and nx − 1 read a Johnson–Jackson corner; rows 1 and ny − 1 a
            // cell with one-sided ∂v/∂y.
            for j in 2..g.ny - 1 {
                for i in 1..g.nx - 1 {
                    let s = match mode {
                        Mode::VAlongX => (i as f64 + 0.5) * dx,
                        _ => j as f64 * dy,
                    };
                    let cont = -coef * k * k * amplitude * (k * s).sin() / solids_mass;
                    rows.push((out.stress_accel_y[g.yface(i, j)], cont * symbol, cont));
                }
            }
        }
    }
    let scale = rows.iter().map(|r| r.1.abs()).fold(0.0, f64::max);
    assert!(scale > 0.0);
    let worst = rows
        .iter()
        .map(|r| (r.0 as f64 - r.1).abs())
        .fold(0.0, f64::max);
    // Least-squares response against the continuous divergence.
    let response = rows.iter().map(|r| r.0 as f64 * r.2).sum::<f64>()
        / rows.iter().map(|r| r.2 * r.2).sum::<f64>();
    println!(
        "{kind:?} {mode:?} kh = {kh:.4}: symbol {symbol:.4}, response {response:.4}, \
         worst |error| {:.2e} of the largest expected {scale:.3e} m/s²",
        worst / scale
    );
    assert!(
        worst <= 1e-5 * scale,
        "{kind:?} {mode:?} kh = {kh}: a face is {worst:e} m/s² off the analytic {scale:e}"
    );
    assert!(
        (response - symbol).abs() < 1e-4,
        "response {response} vs symbol {symbol}"
    );
    let all: Vec<f32> = match mode {
        Mode::UAlongY | Mode::UAlongX => out.stress_accel_x,
        _ => out.stress_accel_y,
    };
    Some((all, response))
}

/// Both backends for one mode: each against the analytic values, then against each other.
fn check_both(mode: Mode, kh: f64) -> f64 {
    let (cpu, response) = check_mode(BackendKind::Cpu, mode, kh).unwrap();
    if let Some((gpu, _)) = check_mode(BackendKind::Gpu, mode, kh) {
        assert_close(&format!("{mode:?} a_int"), &cpu, &gpu, 1e-5);
    }
    response
}

#[test]
fn shear_modes_match_the_three_point_symbol() {
    for mode in [Mode::UAlongY, Mode::VAlongX] {
        for kh in [PI / 4.0, PI / 2.0, PI] {
            let response = check_both(mode, kh);
            // The old stencil gave sin²(kh)/(kh)²: 0.405 at π/2 and nothing at π.
            if kh == PI / 2.0 {
                assert!(response >= 0.7, "a four-cell shear mode gets {response}");
            }
            if kh == PI {
                assert!(response >= 0.35, "a two-cell shear mode gets {response}");
            }
        }
    }
}

#[test]
fn normal_modes_match_the_cell_centred_symbol() {
    for mode in [Mode::UAlongX, Mode::VAlongY] {
        for kh in [PI / 4.0, PI / 2.0] {
            check_both(mode, kh);
        }
    }
}

/// Hand-computed Johnson–Jackson quantities for εp, Θ (f64, SPEC §2.4 and src/step/stress/cpu.rs):
/// the coefficient C (Pa s/m) and the slip fraction v_w/v_c = h/(h + C₁), h = 2 εpμp(Θ=1)/Δx.
fn johnson_jackson_by_hand(p: &Params, eps: f64, theta: f64) -> (f64, f64) {
    let (rho, d, e, emax) = (
        p.particle_density as f64,
        p.particle_diameter as f64,
        p.restitution as f64,
        p.packing_limit as f64,
    );
    let g0 = 1.0 / (1.0 - (eps / emax).cbrt());
    let c1 = PI / 6.0 * 3f64.sqrt() * p.specularity as f64 * eps * rho * g0 / emax;
    let a = 1.0 + 0.8 * eps * g0 * (1.0 + e);
    let mu1 = 10.0 * rho * d * PI.sqrt() / (96.0 * eps * g0 * (1.0 + e)) * a * a
        + 0.8 * eps * rho * d * g0 * (1.0 + e) / PI.sqrt();
    let h = 2.0 * eps * mu1 / p.dx as f64;
    (c1 * theta.sqrt(), h / (h + c1))
}

/// Uniform downflow (0, −V) along both side walls: the wall cells' strain is the slip against
/// the wall over the cell, Θ there is the algebraic balance of that strain (above θmin, where
/// one-sided interior differences left it), the interior stays at θmin, and the wall y-faces
/// feel exactly the Johnson–Jackson shear C(Θ) v_w over the cell.
#[test]
fn uniform_downflow_along_a_wall_is_sheared_by_the_wall() {
    let (case, p) = jet_bed();
    assert!(
        p.free_path_solids_fraction < 0.1,
        "the free-path bound is off at εp = 0.55"
    );
    let g = p.grid();
    let (eps, speed) = (0.55f32, 0.1f64);
    let f = fields_with(&p, eps, |_, _| [0.0, -speed]);
    for kind in KINDS {
        let Some(out) = stress_on(kind, &case, &p, &f, "uniform_downflow_along_a_wall") else {
            continue;
        };
        let (_, slip) = johnson_jackson_by_hand(&p, eps as f64, 1.0);
        // West wall: (v_east face − v_wall)/Δx = (−V + slip V)/Δx; the east wall mirrors it.
        let dvdx = -speed * (1.0 - slip) / g.dx as f64;
        let expected_theta = algebraic_granular_temperature(
            eps,
            VelocityGradient {
                dvdx: dvdx as f32,
                ..Default::default()
            },
            0.0,
            p.particle_density,
            p.particle_diameter,
            p.restitution,
            radial_distribution(eps, p.packing_limit, p.g0_max),
            p.theta_min,
            p.theta_max,
        );
        for j in 0..g.ny {
            for i in [0, g.last_column()] {
                let theta = out.granular_temperature[g.cell(i, j)];
                assert!(
                    ((theta - expected_theta) / expected_theta).abs() < 1e-4,
                    "{kind:?} wall cell ({i}, {j}): Θ {theta} vs {expected_theta}"
                );
            }
            for i in 1..g.last_column() {
                assert_eq!(out.granular_temperature[g.cell(i, j)], p.theta_min);
            }
        }
        assert!(expected_theta > 100.0 * p.theta_min);
        let (coefficient, _) = johnson_jackson_by_hand(&p, eps as f64, expected_theta as f64);
        let wall_shear = coefficient * slip * speed;
        println!(
            "{kind:?}: wall strain {dvdx:.3} 1/s, Θ {expected_theta:.3e} m²/s² (θmin {:.0e}), \
             slip v_w/v_c {slip:.4}, C {coefficient:.1} Pa s/m, wall shear {wall_shear:.2} Pa",
            p.theta_min
        );
        for j in 1..g.ny {
            for i in [0, g.last_column()] {
                // Upward (against the flow): τ_w / (Δx εp ρp).
                let a = out.stress_accel_y[g.yface(i, j)] as f64;
                let tau = a * g.dx as f64 * eps as f64 * p.particle_density as f64;
                assert!(
                    ((tau - wall_shear) / wall_shear).abs() < 1e-4,
                    "{kind:?} wall y-face ({i}, {j}): {tau} Pa vs {wall_shear} Pa"
                );
            }
            for i in 1..g.last_column() - 1 {
                assert_eq!(out.stress_accel_y[g.yface(i, j)], 0.0, "no shear inside");
            }
        }
    }
}

/// `ktgf-pressure` exerts no wall shear: its wall cells keep the one-sided interior difference,
/// so the uniform downflow leaves Θ at θmin everywhere.
#[test]
fn ktgf_pressure_wall_cells_are_not_sheared() {
    let (case, mut p) = jet_bed();
    p.stress_model = STRESS_KTGF_PRESSURE;
    let f = fields_with(&p, 0.55, |_, _| [0.0, -0.1]);
    for kind in KINDS {
        let Some(out) = stress_on(kind, &case, &p, &f, "ktgf_pressure_wall_cells") else {
            continue;
        };
        assert!(out.granular_temperature.iter().all(|&t| t == p.theta_min));
    }
}
