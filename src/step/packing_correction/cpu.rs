//! Pass 1b, `packing_correction` (CPU twin of `packing_correction.wgsl`): the implicit
//! packing correction of SPEC §3.3, after OpenFOAM's `PackingModels::Implicit`, in its order:
//! the parcels have moved (the last step's `gather_advect`), the scatter has put their εp on the
//! grid, and the correction now moves them out of the cells that move over-filled.
//!
//! With D = Δt τ′(εp)/ρp (τ′ = ∂τ/∂εp of the model's packing stress, `closures::implicit_packing_stress`,
//! as the secant between the two cells of each face),
//! solve (εp* − εp)/Δt = ∇·(D ∇εp*) with no flux through any boundary, by the pressure's CG
//! (`crate::cpu::pressure_solve::system_solve`). The solve's flux −D∇εp* over the face εp*, carried
//! onto the distributor where it supports (`packing_wall_velocity`), is the
//! correction velocity u_c (`packing_velocity`); every parcel moves by u_c Δt and keeps u_c in
//! its velocity (`packing_move`); the scatter then runs again. Implicit in εp*, the correction is
//! stable at any Δt: the packing stress sets no bound on it. Δt is the last step's, the step whose
//! motion packed the cells.
//!
//! The per-cell and per-face rules (τ′/ρp, D_f, the packed layer's free surface, u_c) and their
//! constants are `crate::physics::packing`'s, shared with the GPU backend.

use crate::cpu::gather_advect::wall_bounce;
use crate::grid::{interpolate, CENTRE_OFFSET, FACE_OFFSET};
use crate::params::Params;
use crate::physics::packing::{
    packing_face_coefficient_between, packing_face_velocity, packing_stiffness_over_density,
    packing_wall_velocity,
};
use crate::state::{Fields, Parcels, StepStats};

/// `packing_assemble`: τ′/ρp per cell, and the system εp* + Σ_f (Δt D_f/h²)(εp*_P − εp*_nb) =
/// εp (face coefficients zero on walls, distributor and outlet) with the warm start εp* = εp.
pub fn packing_assemble(p: &Params, f: &mut Fields) {
    let g = p.grid();
    for c in 0..g.n_cells() {
        f.packing_stiffness[c] = packing_stiffness_over_density(p, f.solids_fraction[c]);
    }
    let e = &f.solids_fraction;
    for j in 0..g.ny {
        for i in 0..=g.nx {
            f.packing_coef_x[g.xface(i, j)] = if g.xface_on_side_wall(i) {
                0.0
            } else {
                let west = (i >= 2).then(|| e[g.cell(i - 2, j)]);
                let east = (i + 1 < g.nx).then(|| e[g.cell(i + 1, j)]);
                packing_face_coefficient_between(
                    p,
                    west,
                    e[g.cell(i - 1, j)],
                    e[g.cell(i, j)],
                    east,
                )
            };
        }
    }
    for j in 0..=g.ny {
        for i in 0..g.nx {
            f.packing_coef_y[g.yface(i, j)] = if j == 0 || g.yface_is_outlet(j) {
                0.0
            } else {
                let south = (j >= 2).then(|| e[g.cell(i, j - 2)]);
                let north = (j + 1 < g.ny).then(|| e[g.cell(i, j + 1)]);
                packing_face_coefficient_between(
                    p,
                    south,
                    e[g.cell(i, j - 1)],
                    e[g.cell(i, j)],
                    north,
                )
            };
        }
    }
    let (ix2, iy2) = (1.0 / (g.dx * g.dx), 1.0 / (g.dy * g.dy));
    for j in 0..g.ny {
        for i in 0..g.nx {
            let c = g.cell(i, j);
            let kx = f.packing_coef_x[g.xface(i, j)] + f.packing_coef_x[g.xface(i + 1, j)];
            let ky = f.packing_coef_y[g.yface(i, j)] + f.packing_coef_y[g.yface(i, j + 1)];
            f.packing_diag[c] = 1.0 + kx * ix2 + ky * iy2;
            f.packing_rhs[c] = f.solids_fraction[c];
            f.packing_fraction[c] = f.solids_fraction[c];
        }
    }
}

/// `packing_velocity`: u_c at every interior face, [`packing_wall_velocity`] on the
/// distributor, zero on the side walls and the outlet. Also puts εp_prev back into εp,
/// so the scatter that follows the move keeps εp_prev at the last step's final εp (∂εg/∂t
/// spans the whole step, correction included).
pub fn packing_velocity(p: &Params, f: &mut Fields) {
    let g = p.grid();
    let x = &f.packing_fraction;
    for j in 0..g.ny {
        for i in 0..=g.nx {
            let k = g.xface(i, j);
            f.packing_velocity_x[k] = if g.xface_on_side_wall(i) {
                0.0
            } else {
                let (a, b) = (x[g.cell(i - 1, j)], x[g.cell(i, j)]);
                packing_face_velocity(p, f.packing_coef_x[k], a, b, g.dx)
            };
        }
    }
    for j in 0..=g.ny {
        for i in 0..g.nx {
            let k = g.yface(i, j);
            f.packing_velocity_y[k] = if j == 0 || g.yface_is_outlet(j) {
                0.0
            } else {
                let (a, b) = (x[g.cell(i, j - 1)], x[g.cell(i, j)]);
                packing_face_velocity(p, f.packing_coef_y[k], a, b, g.dy)
            };
        }
    }
    if g.ny > 1 {
        for i in 0..g.nx {
            f.packing_velocity_y[g.yface(i, 0)] =
                packing_wall_velocity(f.packing_velocity_y[g.yface(i, 1)], 1.0);
        }
    }
    f.solids_fraction.copy_from_slice(&f.solids_fraction_prev);
}

/// `packing_move`: every live parcel moves by u_c Δt (u_c interpolated like a_int, the normal
/// component linear between faces; the displacement bounded to `cfl_parcel` cells through
/// `max_stress_accel` Δt) and adds u_c to its velocity; bounces off the walls and the
/// distributor as in `gather_advect`; removed (and counted) if it crosses the outlet.
pub fn packing_move(p: &Params, f: &Fields, parcels: &mut Parcels, stats: &mut StepStats) {
    let g = p.grid();
    let (nx, ny) = (g.nx, g.ny);
    let h = g.height();
    let dt = p.dt;
    let cap = p.max_stress_accel * dt;
    // The step's εp maxima are those of the scatter that follows (the state the step computes
    // with), not of the over-filled field this pass corrects.
    stats.max_solids_fraction = 0.0;
    stats.max_gas_fraction = 0.0;
    for k in 0..parcels.len() {
        if parcels.alive[k] == 0 {
            continue;
        }
        let [x, y] = parcels.pos[k];
        let mut ux = interpolate(p, x, y, FACE_OFFSET, CENTRE_OFFSET, nx + 1, ny, |i, j| {
            f.packing_velocity_x[g.xface(i, j)]
        });
        let mut uy = interpolate(p, x, y, CENTRE_OFFSET, FACE_OFFSET, nx, ny + 1, |i, j| {
            f.packing_velocity_y[g.yface(i, j)]
        });
        let u = (ux * ux + uy * uy).sqrt();
        if u > cap {
            ux *= cap / u;
            uy *= cap / u;
        }
        let [vx, vy] = parcels.vel[k];
        let w = p.packing_velocity_weight;
        let (mut nvx, mut nvy) = (vx + w * ux, vy + w * uy);
        let speed = (nvx * nvx + nvy * nvy).sqrt();
        if speed > p.max_parcel_speed {
            nvx *= p.max_parcel_speed / speed;
            nvy *= p.max_parcel_speed / speed;
            stats.parcels_speed_capped += 1;
        }
        let ([px, py], vel) = wall_bounce(p, [x + dt * ux, y + dt * uy], [nvx, nvy]);
        parcels.pos[k] = [px, py];
        parcels.vel[k] = vel;
        if py >= h {
            parcels.alive[k] = 0;
            stats.parcels_removed += 1;
        }
    }
}
