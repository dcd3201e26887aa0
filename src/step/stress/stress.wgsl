// stress.wgsl — pass 2 (SPEC §3.3): the model's solid stress at cell centres, then its divergence
// per unit solids mass at faces, a_int = ∇·τp / (εp ρp) (m/s²).
// The viscous part (ktgf-stress) is compact on the MAC grid: normal stresses at cell centres,
// shear stress at cell corners, each differenced once across a face.
// Rust side: gpu.rs. CPU twins: cpu.rs `stress_cells`,
// `corner_shear_stress` (here one invocation per corner writing `corner_shear_stress`) and
// `stress_faces`.
// Composed as common.wgsl + closures.wgsl + this file.

@group(0) @binding(1) var<storage, read> solids_fraction: array<f32>;
@group(0) @binding(2) var<storage, read> solids_fraction_prev: array<f32>;
@group(0) @binding(3) var<storage, read> solids_velocity: array<vec2<f32>>;
@group(0) @binding(4) var<storage, read> drag_coefficient: array<f32>;
@group(0) @binding(5) var<storage, read_write> granular_temperature: array<f32>;
@group(0) @binding(6) var<storage, read_write> isotropic_solid_stress: array<f32>;
@group(0) @binding(7) var<storage, read_write> solids_shear_viscosity: array<f32>;
@group(0) @binding(8) var<storage, read_write> solids_bulk_viscosity: array<f32>;
// Per cell corner (nx + 1 per row, ny + 1 rows) σxy in Pa, Johnson–Jackson on side walls (GPU
// scratch; the CPU keeps it in a local vector inside stress_faces).
@group(0) @binding(9) var<storage, read_write> corner_shear_stress: array<f32>;
@group(0) @binding(10) var<storage, read_write> stress_accel_x: array<f32>;
@group(0) @binding(11) var<storage, read_write> stress_accel_y: array<f32>;
@group(0) @binding(12) var<storage, read_write> step_stats: array<atomic<u32>>;
// Per cell (σ'xx, σ'yy, 0, 0) of the ktgf-stress model, written by stress_cells from the values
// it already holds (GPU scratch): stress_faces reads it instead of recomputing the velocity
// gradient as the CPU's normal_viscous_stress does (same values).
@group(0) @binding(13) var<storage, read_write> solids_viscous_stress: array<vec4<f32>>;
// Row bounds of the pass (GPU scratch, words ROWS_*; the CPU keeps them in CpuBackend):
// the occupied rows the last scatter_decode found, the rows the last pass needed, and the rows
// this pass covers; and the workgroup counts of its indirect dispatches (DISPATCH_*).
@group(0) @binding(14) var<storage, read_write> stress_rows: array<atomic<u32>>;
@group(0) @binding(15) var<storage, read_write> stress_dispatch: array<u32>;

// The indirect workgroup counts for n invocations at word `at` (common.wgsl workgroups_for).
fn write_workgroups(at: u32, n: u32) {
    let w = workgroups_for(n);
    stress_dispatch[at] = w.x;
    stress_dispatch[at + 1u] = w.y;
    stress_dispatch[at + 2u] = w.z;
}

// One invocation, before the pass (src/cpu/mod.rs CpuBackend::stress): the rows to compute are
// those the solids need (occupied + 1, stress_rows_needed) and those the last pass needed (so a
// row the bed has left is reset to the empty-cell values); the cells, shear and faces of those
// rows become the indirect dispatches.
@compute @workgroup_size(1)
fn stress_rows_bound() {
    let needed = min(atomicLoad(&stress_rows[ROWS_OCCUPIED]) + 1u, params.ny);
    let rows = max(needed, atomicLoad(&stress_rows[ROWS_NEEDED_LAST]));
    atomicStore(&stress_rows[ROWS_NEEDED_LAST], needed);
    atomicStore(&stress_rows[ROWS_STRESS], rows);
    write_workgroups(DISPATCH_CELLS, rows * params.nx);
    write_workgroups(DISPATCH_FACES,
                     (params.nx + 1u) * rows + params.nx * min(rows + 1u, params.ny + 1u));
    write_workgroups(DISPATCH_CORNERS, corner_count(rows));
}

// Corners the faces of `rows` rows read: corner rows 0..=rows (at most ny), nx + 1 per row.
fn corner_count(rows: u32) -> u32 {
    return (params.nx + 1u) * (min(rows, params.ny) + 1u);
}

fn corner(i: u32, j: u32) -> u32 {
    return i + j * (params.nx + 1u);
}

// Fraction v_w/v_c of a side-wall cell's tangential velocity kept at the wall (cpu.rs
// wall_slip_fraction: Johnson–Jackson slip against the half-cell viscous flux, both at Θ = 1).
fn wall_slip_fraction(eps: f32) -> f32 {
    let g0 = radial_distribution(eps, params.packing_limit, params.g0_max);
    let emu = eps * shear_viscosity_free_path_limited(eps, params.particle_density,
        params.particle_diameter, 1.0, params.restitution, g0, params.free_path_solids_fraction);
    let half_cell = 2.0 * emu / params.dx;
    let wall = johnson_jackson_coefficient(eps, 1.0);
    if (half_cell + wall > 0.0) {
        return half_cell / (half_cell + wall);
    }
    return 1.0;
}

// Central differences inside, one-sided at the distributor and outlet; with ktgf-stress a
// side-wall cell differences its x-faces, the wall face at the wall's velocity (cpu.rs
// solids_velocity_gradient).
fn solids_velocity_gradient(i: u32, j: u32) -> VelocityGradient {
    let il = select(i - 1u, 0u, i == 0u);
    let ir = min(i + 1u, last_column());
    let jb = select(j - 1u, 0u, j == 0u);
    let jt = min(j + 1u, last_row());
    let hx = f32(ir - il) * params.dx;
    let hy = f32(jt - jb) * params.dy;
    let l = solids_velocity[cell(il, j)];
    let r = solids_velocity[cell(ir, j)];
    let b = solids_velocity[cell(i, jb)];
    let t = solids_velocity[cell(i, jt)];
    var g: VelocityGradient;
    g.dudx = (r.x - l.x) / hx;
    g.dvdx = (r.y - l.y) / hx;
    g.dudy = (t.x - b.x) / hy;
    g.dvdy = (t.y - b.y) / hy;
    if ((i == 0u || i == last_column()) && storage_params.stress_model == STRESS_KTGF_STRESS) {
        let c = cell(i, j);
        let here = solids_velocity[c];
        let at_wall = vec2<f32>(0.0, wall_slip_fraction(solids_fraction[c]) * here.y);
        var west = at_wall;
        if (i != 0u) {
            let w = solids_velocity[cell(i - 1u, j)];
            west = vec2<f32>(0.5 * (w.x + here.x), 0.5 * (w.y + here.y));
        }
        var east = at_wall;
        if (i != last_column()) {
            let e = solids_velocity[cell(i + 1u, j)];
            east = vec2<f32>(0.5 * (here.x + e.x), 0.5 * (here.y + e.y));
        }
        g.dudx = (east.x - west.x) / params.dx;
        g.dvdx = (east.y - west.y) / params.dx;
    }
    return g;
}

// Rate of approach to packing (1/s), cpu.rs packing_rate.
fn packing_rate(eps: f32, eps_prev: f32) -> f32 {
    if (eps <= params.stress_min_solids_fraction || storage_params.dt_prev <= 0.0) {
        return 0.0;
    }
    let gap = max(max(params.packing_limit - eps, params.mppic_epsilon * (1.0 - eps)),
                  STIFFNESS_MIN_GAP * params.packing_limit);
    return max(eps - eps_prev, 0.0) / params.dt_prev / gap;
}

// Fold a value into a max statistic (common.wgsl stat_max_bits: as the CPU's f32::max fold).
// Read first: the maximum rarely grows, and a plain load leaves the shared cache line alone where
// an atomicMax per cell made the cores take turns owning it (same result either way).
fn stat_max(slot: u32, x: f32) {
    let bits = stat_max_bits(x);
    if (bits > atomicLoad(&step_stats[slot])) {
        atomicMax(&step_stats[slot], bits);
    }
}

// One invocation per cell: Θ, the isotropic stress, εpμp, εpλp (or the MP-PIC τ) and the
// stress-wave speed, solids viscosity and packing-rate maxima.
@compute @workgroup_size(WG)
fn stress_cells(@builtin(global_invocation_id) gid: vec3<u32>,
                @builtin(num_workgroups) nwg: vec3<u32>) {
    let c = linear_index(gid, nwg);
    if (c >= n_cells()) {
        return;
    }
    let ij = cell_ij(c);
    let i = ij.x;
    let j = ij.y;
    let rho = params.particle_density;
    let dp = params.particle_diameter;
    let e = params.restitution;
    let emax = params.packing_limit;
    let eps = solids_fraction[c];
    stat_max(STAT_MAX_PACKING_RATE, packing_rate(eps, solids_fraction_prev[c]));
    var stiffness: f32;
    var isotropic: f32;
    var theta = 0.0;
    var emu = 0.0;
    var elam = 0.0;
    let implicit = storage_params.packing_implicit != 0u;
    let mppic = storage_params.stress_model == STRESS_MPPIC;
    let viscous = storage_params.stress_model == STRESS_KTGF_STRESS;
    if (mppic && implicit && !ALL_MODEL_TERMS) {
        isotropic = 0.0;
        stiffness = 0.0;
    } else if (mppic && !ALL_MODEL_TERMS) {
        isotropic = mppic_stress(eps, params.mppic_pressure, params.mppic_exponent, emax,
                                 params.mppic_epsilon);
        stiffness = mppic_stiffness(eps, params.mppic_pressure, params.mppic_exponent, emax,
                                    params.mppic_epsilon);
    } else {
        let g0 = radial_distribution(eps, emax, params.g0_max);
        let grad = solids_velocity_gradient(i, j);
        theta = bounded_granular_temperature(eps, grad, drag_coefficient[c], rho, dp, e, g0,
                                             params.theta_min, params.theta_max,
                                             compression_heating_bound(grad, params.dx, params.dy));
        // At most what one explicit step can apply without overshooting (0023).
        theta = max(min(theta, collisional_impulse_bound(grad, params.dx, params.dy, params.dt,
                                                         eps, e, g0)),
                    params.theta_min);
        var limiter = 0.0;
        if (!implicit) {
            limiter = packing_limiter_stress(eps, params.limiter_onset, params.mppic_pressure,
                                             params.mppic_exponent, emax, params.mppic_epsilon);
        }
        isotropic = solid_pressure(eps, rho, theta, e, g0) + limiter;
        stiffness = rho * theta * (1.0 + 4.0 * (1.0 + e) * eps * g0);
        // The optional frictional pressure (zero coefficient: off), in both KTGF models.
        isotropic += frictional_pressure(eps, params.friction_coefficient,
                                         params.friction_exponent, params.friction_gap_exponent,
                                         params.friction_onset, emax);
        stiffness += frictional_stiffness(eps, params.friction_coefficient,
                                          params.friction_exponent, params.friction_gap_exponent,
                                          params.friction_onset, emax);
        if (eps > params.limiter_onset && !implicit) {
            stiffness += mppic_stiffness(eps, params.mppic_pressure, params.mppic_exponent, emax,
                                         params.mppic_epsilon);
        }
        if ((viscous || ALL_MODEL_TERMS) && eps > params.stress_min_solids_fraction) {
            let mu = shear_viscosity_free_path_limited(eps, rho, dp, theta, e, g0,
                                                       params.free_path_solids_fraction);
            emu = eps * mu;
            elam = eps * bulk_viscosity(eps, rho, dp, theta, e, g0);
            // Only a model with viscous stress has the explicit viscosity Δt limit.
            if (viscous) {
                stat_max(STAT_MAX_SOLIDS_VISCOSITY, mu / rho);
            }
        }
        if (viscous || ALL_MODEL_TERMS) {
            solids_viscous_stress[c] =
                vec4<f32>(normal_viscous_stress_of(emu, elam, grad), 0.0, 0.0);
        }
        if (mppic) {
            // All terms computed (ALL_MODEL_TERMS), the model's own used: the KTGF pressure
            // and stiffness are written where nothing reads them.
            discard_term(n_xfaces() + n_yfaces() + c, isotropic + stiffness);
            if (implicit) {
                isotropic = 0.0;
                stiffness = 0.0;
            } else {
                isotropic = mppic_stress(eps, params.mppic_pressure, params.mppic_exponent, emax,
                                         params.mppic_epsilon);
                stiffness = mppic_stiffness(eps, params.mppic_pressure, params.mppic_exponent,
                                            emax, params.mppic_epsilon);
            }
        }
    }
    if (eps <= params.stress_min_solids_fraction) {
        stiffness = 0.0;
    }
    granular_temperature[c] = theta;
    solids_shear_viscosity[c] = emu;
    solids_bulk_viscosity[c] = elam;
    isotropic_solid_stress[c] = isotropic;
    // The CPU takes the square root of the largest stiffness/ρ; sqrt is monotone, so the
    // largest square root is the same value (NaN cells are skipped by both).
    let c2 = stiffness / rho;
    if (!is_nan(c2)) {
        stat_max(STAT_MAX_STRESS_WAVE_SPEED, sqrt(max(c2, 0.0)));
    }
}

// Normal viscous stresses (σ'xx, σ'yy) in Pa from εpμp, εpλp and the velocity gradient
// (cpu.rs normal_viscous_stress).
fn normal_viscous_stress_of(emu: f32, elam: f32, gr: VelocityGradient) -> vec2<f32> {
    if (emu == 0.0 && elam == 0.0) {
        return vec2<f32>(0.0, 0.0);
    }
    let div = divergence(gr);
    let bulk = (elam - 2.0 / 3.0 * emu) * div;
    return vec2<f32>(2.0 * emu * gr.dudx + bulk, 2.0 * emu * gr.dvdy + bulk);
}

// Normal viscous stresses at cell (i, j), as stress_cells stored them.
fn normal_viscous_stress(i: u32, j: u32) -> vec2<f32> {
    return solids_viscous_stress[cell(i, j)].xy;
}

// Johnson–Jackson wall shear coefficient (Pa s/m).
fn johnson_jackson_coefficient(eps: f32, theta: f32) -> f32 {
    let g0 = radial_distribution(eps, params.packing_limit, params.g0_max);
    return PI / 6.0 * sqrt(3.0) * params.specularity * eps * params.particle_density * g0
        * sqrt(max(theta, 0.0)) / params.packing_limit;
}

// Johnson–Jackson shear C v_w (Pa) on the wall face of side-wall cell c (cpu.rs
// wall_shear_stress).
fn wall_shear_stress(c: u32) -> f32 {
    let eps = solids_fraction[c];
    return johnson_jackson_coefficient(eps, granular_temperature[c])
        * (wall_slip_fraction(eps) * solids_velocity[c].y);
}

// One invocation per corner of the ROWS_STRESS rows' faces (ktgf-stress only): σxy at corner
// (i, j) from face-interpolated velocity differences across it and the four cells' mean εpμp;
// Johnson–Jackson on side walls, none at the distributor and outlet (cpu.rs
// corner_shear_stress).
@compute @workgroup_size(WG)
fn stress_shear(@builtin(global_invocation_id) gid: vec3<u32>,
                @builtin(num_workgroups) nwg: vec3<u32>) {
    let k = linear_index(gid, nwg);
    if (k >= corner_count(atomicLoad(&stress_rows[ROWS_STRESS]))) {
        return;
    }
    let i = k % (params.nx + 1u);
    let j = k / (params.nx + 1u);
    var sxy = 0.0;
    if (j == 0u || j == params.ny) {
        sxy = 0.0;
    } else if (i == 0u || i == params.nx) {
        var col = 0u;
        if (i != 0u) {
            col = last_column();
        }
        let wall = 0.5 * (wall_shear_stress(cell(col, j - 1u)) + wall_shear_stress(cell(col, j)));
        if (i == 0u) {
            sxy = wall;
        } else {
            sxy = -wall;
        }
    } else {
        let sw = cell(i - 1u, j - 1u);
        let se = cell(i, j - 1u);
        let nw = cell(i - 1u, j);
        let ne = cell(i, j);
        let emu = 0.25 * ((solids_shear_viscosity[sw] + solids_shear_viscosity[se])
                          + (solids_shear_viscosity[nw] + solids_shear_viscosity[ne]));
        if (emu != 0.0) {
            let v_sw = solids_velocity[sw];
            let v_se = solids_velocity[se];
            let v_nw = solids_velocity[nw];
            let v_ne = solids_velocity[ne];
            let dudy = (0.5 * (v_nw.x + v_ne.x) - 0.5 * (v_sw.x + v_se.x)) / params.dy;
            let dvdx = (0.5 * (v_se.y + v_ne.y) - 0.5 * (v_sw.y + v_nw.y)) / params.dx;
            sxy = emu * (dudy + dvdx);
        }
    }
    corner_shear_stress[k] = sxy;
}

// Viscous divergence at x-face (i, j) and y-face (i, j) (cpu.rs stress_faces).
fn x_viscous(i: u32, j: u32) -> f32 {
    return (normal_viscous_stress(i, j).x - normal_viscous_stress(i - 1u, j).x) / params.dx
        + (corner_shear_stress[corner(i, j + 1u)] - corner_shear_stress[corner(i, j)]) / params.dy;
}

fn y_viscous(i: u32, j: u32) -> f32 {
    return (normal_viscous_stress(i, j).y - normal_viscous_stress(i, j - 1u).y) / params.dy
        + (corner_shear_stress[corner(i + 1u, j)] - corner_shear_stress[corner(i, j)]) / params.dx;
}

// One invocation per face: the x-faces of the ROWS_STRESS rows first, then their y-faces and
// the one row above (all of them when the host dispatches the whole grid, with ROWS_STRESS = ny).
// Wall, inlet and outlet faces get zero.
@compute @workgroup_size(WG)
fn stress_faces(@builtin(global_invocation_id) gid: vec3<u32>,
                @builtin(num_workgroups) nwg: vec3<u32>) {
    let k = linear_index(gid, nwg);
    let rows = atomicLoad(&stress_rows[ROWS_STRESS]);
    let nxf = (params.nx + 1u) * rows;
    let viscous = storage_params.stress_model == STRESS_KTGF_STRESS;
    let rho = params.particle_density;
    if (k < nxf) {
        let ij = xface_ij(k);
        let i = ij.x;
        let j = ij.y;
        var a = 0.0;
        if (!xface_on_side_wall(i)) {
            let w = cell(i - 1u, j);
            let e = cell(i, j);
            let eps = 0.5 * (solids_fraction[w] + solids_fraction[e]);
            if (eps > params.stress_min_solids_fraction) {
                var div = -(isotropic_solid_stress[e] - isotropic_solid_stress[w]) / params.dx;
                if (viscous) {
                    div += x_viscous(i, j);
                } else if (ALL_MODEL_TERMS) {
                    discard_term(k, x_viscous(i, j));
                }
                a = div / (eps * rho);
            }
        }
        stress_accel_x[k] = a;
        return;
    }
    let ky = k - nxf;
    if (ky >= params.nx * min(rows + 1u, params.ny + 1u)) {
        return;
    }
    let ij = yface_ij(ky);
    let i = ij.x;
    let j = ij.y;
    var a = 0.0;
    if (j > 0u && !yface_is_outlet(j)) {
        let s = cell(i, j - 1u);
        let n = cell(i, j);
        let eps = 0.5 * (solids_fraction[s] + solids_fraction[n]);
        if (eps > params.stress_min_solids_fraction) {
            var div = -(isotropic_solid_stress[n] - isotropic_solid_stress[s]) / params.dy;
            if (viscous) {
                div += y_viscous(i, j);
            } else if (ALL_MODEL_TERMS) {
                discard_term(n_xfaces() + ky, y_viscous(i, j));
            }
            a = div / (eps * rho);
        }
    }
    stress_accel_y[ky] = a;
}
