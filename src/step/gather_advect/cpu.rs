//! Pass 6, `gather_advect` (CPU twin of `gather_advect.wgsl`): interpolate gas velocity,
//! pressure gradient and a_int to each parcel with the same CIC kernel as the scatter, update the
//! velocity with implicit drag, move, bounce off walls and the distributor, remove at the outlet
//! (with `numerics.packing_projection` the move is `packing_projection`'s).

use crate::grid::{
    interpolate, pressure_gradient_x, pressure_gradient_y, CENTRE_OFFSET, FACE_OFFSET,
};
use crate::params::Params;
use crate::physics::closures::drag_over_solids_fraction;
use crate::state::{Fields, Parcels, StepStats};

/// Side walls and distributor: a parcel that crossed one is mirrored back and bounces (normal
/// restitution, tangential retention); the outlet is the caller's. `wall_bounce` in common.wgsl.
#[inline]
pub fn wall_bounce(p: &Params, pos: [f32; 2], vel: [f32; 2]) -> ([f32; 2], [f32; 2]) {
    let (w, h) = (p.dx * p.nx as f32, p.dy * p.ny as f32);
    let ([mut x, mut y], [mut vx, mut vy]) = (pos, vel);
    if x < 0.0 {
        x = (-x).min(w);
        vx *= -p.wall_restitution;
        vy *= p.wall_tangential;
    } else if x > w {
        x = (2.0 * w - x).max(0.0);
        vx *= -p.wall_restitution;
        vy *= p.wall_tangential;
    }
    if y < 0.0 {
        y = (-y).min(h);
        vy *= -p.wall_restitution;
        vx *= p.wall_tangential;
    }
    ([x, y], [vx, vy])
}

/// Move every live parcel one step (only its velocity with `numerics.packing_projection`: the
/// projection moves it). Accumulates removals, speed caps and the largest speed.
pub fn gather_advect(p: &Params, f: &Fields, parcels: &mut Parcels, stats: &mut StepStats) {
    let g = p.grid();
    let (nx, ny) = (g.nx, g.ny);
    let h = g.height();
    let dt = p.dt;
    let rho = p.particle_density;
    for k in 0..parcels.len() {
        if parcels.alive[k] == 0 {
            continue;
        }
        let [x, y] = parcels.pos[k];
        let [vx, vy] = parcels.vel[k];
        let ug = interpolate(p, x, y, FACE_OFFSET, CENTRE_OFFSET, nx + 1, ny, |i, j| {
            f.gas_velocity_x[g.xface(i, j)]
        });
        let vg = interpolate(p, x, y, CENTRE_OFFSET, FACE_OFFSET, nx, ny + 1, |i, j| {
            f.gas_velocity_y[g.yface(i, j)]
        });
        let dpdx = interpolate(p, x, y, FACE_OFFSET, CENTRE_OFFSET, nx + 1, ny, |i, j| {
            pressure_gradient_x(&g, &f.pressure, i, j)
        });
        let dpdy = interpolate(p, x, y, CENTRE_OFFSET, FACE_OFFSET, nx, ny + 1, |i, j| {
            pressure_gradient_y(&g, &f.pressure, i, j)
        });
        let mut ax = interpolate(p, x, y, FACE_OFFSET, CENTRE_OFFSET, nx + 1, ny, |i, j| {
            f.stress_accel_x[g.xface(i, j)]
        });
        let mut ay = interpolate(p, x, y, CENTRE_OFFSET, FACE_OFFSET, nx, ny + 1, |i, j| {
            f.stress_accel_y[g.yface(i, j)]
        });
        let a_mag = (ax * ax + ay * ay).sqrt();
        if a_mag > p.max_stress_accel {
            let s = p.max_stress_accel / a_mag;
            ax *= s;
            ay *= s;
        }
        let eps = interpolate(p, x, y, CENTRE_OFFSET, CENTRE_OFFSET, nx, ny, |i, j| {
            f.solids_fraction[g.cell(i, j)]
        });
        let slip = ((ug - vx) * (ug - vx) + (vg - vy) * (vg - vy)).sqrt();
        let drag = drag_over_solids_fraction(
            eps,
            slip,
            p.gas_density,
            p.gas_viscosity,
            p.particle_diameter,
        )
        .min(p.max_drag_over_eps);
        // Implicit drag: v' = (v + Δt (D ug + f)) / (1 + Δt D), D = (β/εp)/ρp.
        let d = drag / rho;
        let mut nvx = (vx + dt * (d * ug - dpdx / rho + ax)) / (1.0 + dt * d);
        let mut nvy = (vy + dt * (d * vg - dpdy / rho + p.gravity_y + ay)) / (1.0 + dt * d);
        let speed = (nvx * nvx + nvy * nvy).sqrt();
        if !speed.is_finite() {
            stats.non_finite = 1;
        }
        if speed > p.max_parcel_speed {
            let s = p.max_parcel_speed / speed;
            nvx *= s;
            nvy *= s;
            stats.parcels_speed_capped += 1;
        }
        parcels.drag[k] = drag;
        // With the projection (pass 6b) the parcels move after it.
        if p.packing_projection != 0 {
            parcels.vel[k] = [nvx, nvy];
            continue;
        }
        advect(p, h, parcels, k, [nvx, nvy], stats);
    }
}

/// Move live parcel `k` by `vel` Δt: bounce off the walls and the distributor, removed (and
/// counted) past the outlet at height `h` (m).
pub fn advect(
    p: &Params,
    h: f32,
    parcels: &mut Parcels,
    k: usize,
    vel: [f32; 2],
    stats: &mut StepStats,
) {
    let [x, y] = parcels.pos[k];
    let [nvx, nvy] = vel;
    let ([nx_, ny_], [nvx, nvy]) = wall_bounce(p, [x + p.dt * nvx, y + p.dt * nvy], [nvx, nvy]);
    parcels.pos[k] = [nx_, ny_];
    parcels.vel[k] = [nvx, nvy];
    if ny_ >= h {
        parcels.alive[k] = 0;
        stats.parcels_removed += 1;
        return;
    }
    stats.max_parcel_speed = stats.max_parcel_speed.max((nvx * nvx + nvy * nvy).sqrt());
}
