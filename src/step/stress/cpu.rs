//! Pass 2, `stress` (CPU twin of `stress.wgsl`): the model's solid stress, then its
//! divergence per unit solids mass at faces (a_int, m/s²).
//!
//! Cell stage (`stress_cells`): velocity gradient of v̄p, algebraic Θ, p_p, εp μp, εp λp (KTGF) or
//! the MP-PIC τ, plus the packing limiter; face stage (`stress_faces`): a_int = ∇·τp / (εp ρp),
//! the viscous part (`ktgf-stress`) compact on the MAC grid: normal stresses at cell centres,
//! shear stress at cell corners (`corner_shear_stress`), each differenced once across the face.

use crate::grid::Grid;
use crate::params::*;
use crate::physics::closures::*;
use crate::state::Fields;

/// Fraction v_w/v_c of a side-wall cell's tangential velocity v_c that the solids keep at the wall:
/// Johnson–Jackson partial slip C v_w = εpμp (v_c − v_w)/(Δx/2), the wall shear equal to the
/// viscous flux over the half cell (the finite-volume form of a Robin condition). C and εpμp both
/// scale with √Θ, so the ratio is taken at Θ = 1 m²/s² and needs no Θ: the strain that sets Θ can
/// use it.
pub fn wall_slip_fraction(p: &Params, eps: f32) -> f32 {
    let g0 = radial_distribution(eps, p.packing_limit, p.g0_max);
    let emu = eps
        * shear_viscosity_free_path_limited(
            eps,
            p.particle_density,
            p.particle_diameter,
            1.0,
            p.restitution,
            g0,
            p.free_path_solids_fraction,
        );
    let half_cell = 2.0 * emu / p.dx;
    let wall = johnson_jackson_coefficient(p, eps, 1.0);
    if half_cell + wall > 0.0 {
        half_cell / (half_cell + wall)
    } else {
        1.0
    }
}

/// Cell-centred gradient of v̄p (1/s): central differences inside, one-sided at the distributor
/// and outlet rows. With `ktgf-stress` a side-wall cell differences its two x-faces instead, the
/// wall face holding the wall's velocity (no penetration, the Johnson–Jackson slip
/// [`wall_slip_fraction`]), so a uniform flow along a wall is strained; the other models exert
/// no wall shear and keep the one-sided interior difference there.
pub fn solids_velocity_gradient(
    p: &Params,
    g: &Grid,
    f: &Fields,
    i: usize,
    j: usize,
) -> VelocityGradient {
    let v = &f.solids_velocity;
    let (il, ir) = (i.saturating_sub(1), (i + 1).min(g.last_column()));
    let (jb, jt) = (j.saturating_sub(1), (j + 1).min(g.last_row()));
    let hx = (ir - il) as f32 * g.dx;
    let hy = (jt - jb) as f32 * g.dy;
    let (l, r) = (v[g.cell(il, j)], v[g.cell(ir, j)]);
    let (b, t) = (v[g.cell(i, jb)], v[g.cell(i, jt)]);
    let mut grad = VelocityGradient {
        dudx: (r[0] - l[0]) / hx,
        dvdx: (r[1] - l[1]) / hx,
        dudy: (t[0] - b[0]) / hy,
        dvdy: (t[1] - b[1]) / hy,
    };
    let wall_cell = i == 0 || i == g.last_column();
    if wall_cell && p.stress_model == STRESS_KTGF_STRESS {
        let c = g.cell(i, j);
        let here = v[c];
        let at_wall = [0.0, wall_slip_fraction(p, f.solids_fraction[c]) * here[1]];
        let west = if i == 0 {
            at_wall
        } else {
            let w = v[g.cell(i - 1, j)];
            [0.5 * (w[0] + here[0]), 0.5 * (w[1] + here[1])]
        };
        let east = if i == g.last_column() {
            at_wall
        } else {
            let e = v[g.cell(i + 1, j)];
            [0.5 * (here[0] + e[0]), 0.5 * (here[1] + e[1])]
        };
        grad.dudx = (east[0] - west[0]) / g.dx;
        grad.dvdx = (east[1] - west[1]) / g.dx;
    }
    grad
}

/// Rate of approach to packing of a cell (1/s), see [`crate::state::StepStats::max_packing_rate`]:
/// the εp increase over the last step relative to the distance from the packing limit. Measured
/// from εp itself (not from ∇·v̄p) so grid-scale compression, which central differences of v̄p
/// cannot see, is caught too.
pub fn packing_rate(p: &Params, eps: f32, eps_prev: f32) -> f32 {
    if eps <= p.stress_min_solids_fraction || p.dt_prev <= 0.0 {
        return 0.0;
    }
    // The MP-PIC denominator: past εmax − ε_s(1 − εp) it stops shrinking and so does the risk.
    let gap = (p.packing_limit - eps)
        .max(p.mppic_epsilon * (1.0 - eps))
        .max(STIFFNESS_MIN_GAP * p.packing_limit);
    (eps - eps_prev).max(0.0) / p.dt_prev / gap
}

/// The maxima `stress_cells` reports (they set Δt and say whether the packing correction runs).
#[derive(Clone, Copy, Debug, Default)]
pub struct StressMaxima {
    /// Stress wave speed of the explicit stress (m/s).
    pub wave_speed: f32,
    /// Solids kinematic viscosity μp/ρp (m²/s).
    pub viscosity: f32,
    /// Rate of approach to packing (1/s).
    pub packing_rate: f32,
}

/// Rows from the distributor up to the highest one holding solids: the number of rows (from
/// j = 0) with a cell of nonzero εp or β, 0 for an empty grid. Above them `stress_cells` and
/// `stress_faces` give every cell and face the same empty-cell values (Θ = θmin, all else zero),
/// so the stress pass may stop there (`stress_rows_needed`).
pub fn occupied_rows(g: &Grid, f: &Fields) -> usize {
    (0..g.ny)
        .rev()
        .find(|&j| {
            (0..g.nx).any(|i| {
                let c = g.cell(i, j);
                f.solids_fraction[c] != 0.0 || f.drag_coefficient[c] != 0.0
            })
        })
        .map_or(0, |j| j + 1)
}

/// Rows the stress pass computes for `occupied` occupied rows (the `stress_rows_bound` kernel's
/// rule). A cell with εp = 0 gets the empty values whatever its neighbours hold (Θ = θmin before
/// the velocity gradient is used), and the faces of the rows passed cover the south face of the
/// first empty row; the one row more is a margin against a stencil that reads one row further.
pub fn stress_rows_needed(g: &Grid, occupied: usize) -> usize {
    (occupied + 1).min(g.ny)
}

/// Per-cell stress quantities and their maxima, in rows 0..`rows` (the rest keep their values:
/// the caller passes every row a full pass would change, see [`occupied_rows`]). With
/// `all_terms` (`Skips::model_terms` off) every model computes what `ktgf-stress` does (Θ, p_p,
/// εpμp, εpλp) and keeps only its own terms: `mppic` stores Θ and the viscosities in fields it
/// does not read, `ktgf-pressure` the viscosities; what has no field is discarded through
/// `black_box`, so the work is done and its cost measured.
pub fn stress_cells(p: &Params, f: &mut Fields, rows: usize, all_terms: bool) -> StressMaxima {
    let g = p.grid();
    let (rho, dp, e, emax) = (
        p.particle_density,
        p.particle_diameter,
        p.restitution,
        p.packing_limit,
    );
    let mut max_c2 = 0.0f32;
    let mut max_nu = 0.0f32;
    let mut max_rate = 0.0f32;
    let implicit = p.packing_implicit != 0;
    let mppic = p.stress_model == STRESS_MPPIC;
    let viscous = p.stress_model == STRESS_KTGF_STRESS;
    for j in 0..rows.min(g.ny) {
        for i in 0..g.nx {
            let c = g.cell(i, j);
            let eps = f.solids_fraction[c];
            max_rate = max_rate.max(packing_rate(p, eps, f.solids_fraction_prev[c]));
            let mut stiffness;
            let isotropic;
            if mppic && implicit && !all_terms {
                isotropic = 0.0;
                stiffness = 0.0;
                f.granular_temperature[c] = 0.0;
                f.solids_shear_viscosity[c] = 0.0;
                f.solids_bulk_viscosity[c] = 0.0;
            } else if mppic && !all_terms {
                isotropic = mppic_stress(
                    eps,
                    p.mppic_pressure,
                    p.mppic_exponent,
                    emax,
                    p.mppic_epsilon,
                );
                stiffness = mppic_stiffness(
                    eps,
                    p.mppic_pressure,
                    p.mppic_exponent,
                    emax,
                    p.mppic_epsilon,
                );
                f.granular_temperature[c] = 0.0;
                f.solids_shear_viscosity[c] = 0.0;
                f.solids_bulk_viscosity[c] = 0.0;
            } else {
                let g0 = radial_distribution(eps, emax, p.g0_max);
                let grad = solids_velocity_gradient(p, &g, f, i, j);
                let theta = bounded_granular_temperature(
                    eps,
                    grad,
                    f.drag_coefficient[c],
                    rho,
                    dp,
                    e,
                    g0,
                    p.theta_min,
                    p.theta_max,
                    compression_heating_bound(grad, g.dx, g.dy),
                );
                // At most what one explicit step can apply without overshooting (0023).
                let theta = theta
                    .min(collisional_impulse_bound(
                        grad, g.dx, g.dy, p.dt, eps, e, g0,
                    ))
                    .max(p.theta_min);
                f.granular_temperature[c] = theta;
                let limiter = if implicit {
                    0.0
                } else {
                    packing_limiter_stress(
                        eps,
                        p.limiter_onset,
                        p.mppic_pressure,
                        p.mppic_exponent,
                        emax,
                        p.mppic_epsilon,
                    )
                };
                let mut ktgf_isotropic = solid_pressure(eps, rho, theta, e, g0) + limiter;
                // ∂p_p/∂εp at fixed Θ (the g0' term is left out: it only matters where the limiter,
                // whose stiffness is added below, already dominates).
                let mut ktgf_stiffness = rho * theta * (1.0 + 4.0 * (1.0 + e) * eps * g0);
                // The optional frictional pressure (zero coefficient: off), in both KTGF models.
                ktgf_isotropic += frictional_pressure(eps, Friction::of(p), emax);
                ktgf_stiffness += frictional_stiffness(eps, Friction::of(p), emax);
                if eps > p.limiter_onset && !implicit {
                    ktgf_stiffness += mppic_stiffness(
                        eps,
                        p.mppic_pressure,
                        p.mppic_exponent,
                        emax,
                        p.mppic_epsilon,
                    );
                }
                if (viscous || all_terms) && eps > p.stress_min_solids_fraction {
                    let mu = shear_viscosity_free_path_limited(
                        eps,
                        rho,
                        dp,
                        theta,
                        e,
                        g0,
                        p.free_path_solids_fraction,
                    );
                    f.solids_shear_viscosity[c] = eps * mu;
                    f.solids_bulk_viscosity[c] = eps * bulk_viscosity(eps, rho, dp, theta, e, g0);
                    // Only a model with viscous stress has the explicit viscosity Δt limit.
                    if viscous {
                        max_nu = max_nu.max(mu / rho);
                    }
                } else {
                    f.solids_shear_viscosity[c] = 0.0;
                    f.solids_bulk_viscosity[c] = 0.0;
                }
                if mppic {
                    // All terms computed, the model's own used: the KTGF pressure is discarded.
                    std::hint::black_box((ktgf_isotropic, ktgf_stiffness));
                    (ktgf_isotropic, ktgf_stiffness) = if implicit {
                        (0.0, 0.0)
                    } else {
                        (
                            mppic_stress(
                                eps,
                                p.mppic_pressure,
                                p.mppic_exponent,
                                emax,
                                p.mppic_epsilon,
                            ),
                            mppic_stiffness(
                                eps,
                                p.mppic_pressure,
                                p.mppic_exponent,
                                emax,
                                p.mppic_epsilon,
                            ),
                        )
                    };
                }
                isotropic = ktgf_isotropic;
                stiffness = ktgf_stiffness;
            }
            if eps <= p.stress_min_solids_fraction {
                stiffness = 0.0;
            }
            f.isotropic_solid_stress[c] = isotropic;
            max_c2 = max_c2.max(stiffness / rho);
        }
    }
    StressMaxima {
        wave_speed: max_c2.sqrt(),
        viscosity: max_nu,
        packing_rate: max_rate,
    }
}

/// Normal viscous stresses (σ'xx, σ'yy) at a cell centre (Pa): 2 εpμp ∂u/∂x + (εpλp − ⅔ εpμp) ∇·v̄p
/// and likewise in y, from the gradient that sets Θ ([`solids_velocity_gradient`]).
pub fn normal_viscous_stress(p: &Params, g: &Grid, f: &Fields, i: usize, j: usize) -> (f32, f32) {
    let c = g.cell(i, j);
    let (emu, elam) = (f.solids_shear_viscosity[c], f.solids_bulk_viscosity[c]);
    if emu == 0.0 && elam == 0.0 {
        return (0.0, 0.0);
    }
    let gr = solids_velocity_gradient(p, g, f, i, j);
    let div = gr.divergence();
    let bulk = (elam - 2.0 / 3.0 * emu) * div;
    (2.0 * emu * gr.dudx + bulk, 2.0 * emu * gr.dvdy + bulk)
}

/// Johnson–Jackson wall shear coefficient (Pa s/m): τ_w = −C v_slip,
/// C = (π/6) √3 φ εp ρp g0 √Θ / εmax.
pub fn johnson_jackson_coefficient(p: &Params, eps: f32, theta: f32) -> f32 {
    let g0 = radial_distribution(eps, p.packing_limit, p.g0_max);
    std::f32::consts::PI / 6.0
        * 3f32.sqrt()
        * p.specularity
        * eps
        * p.particle_density
        * g0
        * theta.max(0.0).sqrt()
        / p.packing_limit
}

/// Johnson–Jackson shear C v_w (Pa) on the wall face of side-wall cell c, with the slip v_w at the
/// wall ([`wall_slip_fraction`]) rather than the cell's velocity.
pub fn wall_shear_stress(p: &Params, f: &Fields, c: usize) -> f32 {
    let eps = f.solids_fraction[c];
    johnson_jackson_coefficient(p, eps, f.granular_temperature[c])
        * (wall_slip_fraction(p, eps) * f.solids_velocity[c][1])
}

/// Shear stress σxy (Pa) at cell corner (i, j), 0 ≤ i ≤ nx, 0 ≤ j ≤ ny (the south-west corner of
/// cell (i, j)): εpμp averaged over the four cells around it times ∂u/∂y + ∂v/∂x, each the
/// difference of two face-interpolated velocities across the corner, so that ∂σxy/∂y at an
/// x-face is a three-point second difference. Side walls: the Johnson–Jackson shear of the two
/// wall cells (sign: σxy = C v_w on the west wall opposes v). Distributor and outlet corners
/// carry no shear (neither holds the solids tangentially).
pub fn corner_shear_stress(p: &Params, g: &Grid, f: &Fields, i: usize, j: usize) -> f32 {
    if j == 0 || j == g.ny {
        return 0.0;
    }
    if i == 0 || i == g.nx {
        let col = if i == 0 { 0 } else { g.last_column() };
        let wall = 0.5
            * (wall_shear_stress(p, f, g.cell(col, j - 1))
                + wall_shear_stress(p, f, g.cell(col, j)));
        return if i == 0 { wall } else { -wall };
    }
    let (sw, se) = (g.cell(i - 1, j - 1), g.cell(i, j - 1));
    let (nw, ne) = (g.cell(i - 1, j), g.cell(i, j));
    let m = &f.solids_shear_viscosity;
    let emu = 0.25 * ((m[sw] + m[se]) + (m[nw] + m[ne]));
    if emu == 0.0 {
        return 0.0;
    }
    let v = &f.solids_velocity;
    let dudy = (0.5 * (v[nw][0] + v[ne][0]) - 0.5 * (v[sw][0] + v[se][0])) / g.dy;
    let dvdx = (0.5 * (v[se][1] + v[ne][1]) - 0.5 * (v[sw][1] + v[nw][1])) / g.dx;
    emu * (dudy + dvdx)
}

/// The viscous stresses the face stage differences (`ktgf-stress`): (σ'xx, σ'yy) at the centres
/// of the first cell rows ([`normal_viscous_stress`]) and σxy at the first corner rows
/// ([`corner_shear_stress`]); also read by the stress budget (`analysis::stress_budget`), so
/// that it splits a_int with the solver's own stencil.
#[derive(Clone, Debug, Default)]
pub struct ViscousStresses {
    normal: Vec<(f32, f32)>,
    corner: Vec<f32>,
}

/// [`ViscousStresses`] of cell rows 0..`cell_rows` and corner rows 0..`corner_rows`.
pub fn viscous_stresses(
    p: &Params,
    g: &Grid,
    f: &Fields,
    cell_rows: usize,
    corner_rows: usize,
) -> ViscousStresses {
    ViscousStresses {
        normal: (0..cell_rows * g.nx)
            .map(|c| {
                let (i, j) = g.cell_ij(c);
                normal_viscous_stress(p, g, f, i, j)
            })
            .collect(),
        corner: (0..corner_rows * (g.nx + 1))
            .map(|k| corner_shear_stress(p, g, f, k % (g.nx + 1), k / (g.nx + 1)))
            .collect(),
    }
}

impl ViscousStresses {
    fn corner_at(&self, g: &Grid, i: usize, j: usize) -> f32 {
        self.corner[i + j * (g.nx + 1)]
    }
    /// ∇·σ at interior x-face (i, j), x component (Pa/m): needs cell row j and corner row j + 1.
    #[inline]
    pub fn x_divergence(&self, g: &Grid, i: usize, j: usize) -> f32 {
        (self.normal[g.cell(i, j)].0 - self.normal[g.cell(i - 1, j)].0) / g.dx
            + (self.corner_at(g, i, j + 1) - self.corner_at(g, i, j)) / g.dy
    }
    /// ∇·σ at interior y-face (i, j), y component (Pa/m): needs cell row j and corner row j.
    #[inline]
    pub fn y_divergence(&self, g: &Grid, i: usize, j: usize) -> f32 {
        (self.normal[g.cell(i, j)].1 - self.normal[g.cell(i, j - 1)].1) / g.dy
            + (self.corner_at(g, i + 1, j) - self.corner_at(g, i, j)) / g.dx
    }
}

/// a_int at faces (m/s²). Wall, inlet and outlet faces get zero (parcels bounce off walls; the
/// outlet removes them). Only the x-faces of rows 0..`rows` and the y-faces of rows 0..=`rows`
/// (the south faces of those rows and the one above) are written, as `stress_cells`. With
/// `all_terms` the viscous terms are computed for every model and discarded (`black_box`)
/// where the model has none.
///
/// The viscous part is the compact MAC divergence: at an x-face
/// (σ'xx(E) − σ'xx(W))/Δx + (σxy(top corner) − σxy(bottom corner))/Δy, at a y-face likewise.
pub fn stress_faces(p: &Params, f: &mut Fields, rows: usize, all_terms: bool) {
    let g = p.grid();
    let rho = p.particle_density;
    let viscous = p.stress_model == STRESS_KTGF_STRESS;
    let discarded = all_terms && !viscous;
    let (x_rows, y_rows) = (rows.min(g.ny), (rows + 1).min(g.ny + 1));
    // x-faces of row j read corner rows j and j + 1, y-faces of row j cells j − 1, j and corner
    // row j: corner rows 0..=x_rows, cell rows below y_rows (those above rows hold empty values).
    let (corner_rows, cell_rows) = (x_rows + 1, y_rows.min(g.ny));
    let stresses = if viscous || discarded {
        viscous_stresses(p, &g, f, cell_rows, corner_rows)
    } else {
        ViscousStresses::default()
    };
    let x_viscous = |i: usize, j: usize| stresses.x_divergence(&g, i, j);
    let y_viscous = |i: usize, j: usize| stresses.y_divergence(&g, i, j);
    for j in 0..x_rows {
        for i in 0..=g.nx {
            let k = g.xface(i, j);
            f.stress_accel_x[k] = 0.0;
            if g.xface_on_side_wall(i) {
                continue;
            }
            let (w, e) = (g.cell(i - 1, j), g.cell(i, j));
            let eps = 0.5 * (f.solids_fraction[w] + f.solids_fraction[e]);
            if eps <= p.stress_min_solids_fraction {
                continue;
            }
            let mut div = -(f.isotropic_solid_stress[e] - f.isotropic_solid_stress[w]) / g.dx;
            if viscous {
                div += x_viscous(i, j);
            } else if discarded {
                // The viscous terms of a model without them: computed, then discarded.
                std::hint::black_box(x_viscous(i, j));
            }
            f.stress_accel_x[k] = div / (eps * rho);
        }
    }
    for j in 0..y_rows {
        for i in 0..g.nx {
            let k = g.yface(i, j);
            f.stress_accel_y[k] = 0.0;
            if j == 0 || g.yface_is_outlet(j) {
                continue;
            }
            let (s, n) = (g.cell(i, j - 1), g.cell(i, j));
            let eps = 0.5 * (f.solids_fraction[s] + f.solids_fraction[n]);
            if eps <= p.stress_min_solids_fraction {
                continue;
            }
            let mut div = -(f.isotropic_solid_stress[n] - f.isotropic_solid_stress[s]) / g.dy;
            if viscous {
                div += y_viscous(i, j);
            } else if discarded {
                // The viscous terms of a model without them: computed, then discarded.
                std::hint::black_box(y_viscous(i, j));
            }
            f.stress_accel_y[k] = div / (eps * rho);
        }
    }
}
