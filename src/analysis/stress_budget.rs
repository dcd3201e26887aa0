//! Which stress carries the solids (issue 27, SPEC §2.4): at each statistics sample, the
//! magnitude of the acceleration (m/s², per unit solids mass) that each term exerts on the
//! solids, over the bed's cells, from the state both backends download, so a CPU and a GPU run
//! use the same code and a GPU run pays no extra kernel.
//!
//! Every term is evaluated at the faces with the solver's own formulas:
//! - `solid_pressure`: −∇p_p/(εp ρp) of the isotropic stress the face stage differentiates
//!   (the KTGF p_p; the MP-PIC τ for `mppic` with explicit packing), the explicit limiter left out;
//! - `viscous`: ∇·(σ' + σxy)/(εp ρp), the compact stencil of `cpu::stress` (`ktgf-stress` only);
//! - `limiter`: −∇τ_lim/(εp ρp) of the packing limiter where it is explicit (KTGF models with
//!   `numerics.packing = "explicit"`, `closures::packing_limiter_stress`);
//! - `packing_correction`: u_c/Δt of the implicit correction (`cpu::packing_correction`), with
//!   the Δt its solve used: u_c = −Δt τ′∇εp*/(ρp εp), so u_c/Δt is the implicit packing stress's
//!   −∇τ/(εp ρp) (for `mppic` that is its MP-PIC τ; for the KTGF models the limiter);
//! - `packing_projection`: w/Δt of the velocity projection at εmax (`cpu::packing_projection`,
//!   where `numerics.packing_projection` is on), w = −∇φ the push it added to the velocities in
//!   the step's last pass (the correction beside it then moves positions only, so its u_c/Δt
//!   is no force there);
//! - `gas_pressure`: −∇p/ρp, the gradient the parcels gather (`cpu::gather_advect`).
//!
//! A cell's magnitude is √(½(a²_w + a²_e) + ½(a²_s + a²_n)) over its four faces: exact for a
//! uniform field, and a face-to-face oscillation (a packing kick, a two-cell mode) counts at its
//! amplitude instead of cancelling as in a centre average of the faces. That centre average,
//! |(½(a_w + a_e), ½(a_s + a_n))|, is kept too (`net`): the part that does not cancel across the
//! cell, so net ≪ magnitude says a term mostly kicks back and forth.

use crate::cpu::stress::viscous_stresses;
use crate::grid::{pressure_gradient_x, pressure_gradient_y, Grid};
use crate::io::output::{run_id_comment, write_atomic};
use crate::params::{Params, GRAVITY_F64, STRESS_KTGF_STRESS, STRESS_MPPIC};
use crate::physics::closures::packing_limiter_stress;
use crate::state::Fields;
use crate::{Error, Result};
use std::path::Path;

/// The terms of the budget, in the order of every array here.
pub const TERMS: [&str; 6] = [
    "solid_pressure",
    "viscous",
    "limiter",
    "packing_correction",
    "packing_projection",
    "gas_pressure",
];
pub const SOLID_PRESSURE: usize = 0;
pub const VISCOUS: usize = 1;
pub const LIMITER: usize = 2;
pub const PACKING_CORRECTION: usize = 3;
pub const PACKING_PROJECTION: usize = 4;
pub const GAS_PRESSURE: usize = 5;
pub const N_TERMS: usize = TERMS.len();

/// A bed cell holds more than this share of εmax: half, about the bubble threshold the
/// statistics take by default (the mean of the extremes, ≈ 0.3 for εmax = 0.6), so the
/// emulsion is counted and bubbles and freeboard are not.
pub const BED_SHARE_OF_PACKING_LIMIT: f32 = 0.5;

/// Each term's acceleration (m/s²) at every x-face and y-face, in [`TERMS`] order.
#[derive(Clone, Debug, PartialEq)]
pub struct BudgetFaces {
    pub x: Vec<[f32; N_TERMS]>,
    pub y: Vec<[f32; N_TERMS]>,
}

/// The terms at the faces of state `f`. `packing_dt`: the Δt of the step's packing solve where
/// its correction moved the parcels (`None`: no correction this step, the u_c fields are stale
/// or zero and are not read); `projection_dt`: the step's Δt where the projection ran.
pub fn budget_faces(
    p: &Params,
    f: &Fields,
    packing_dt: Option<f32>,
    projection_dt: Option<f32>,
) -> BudgetFaces {
    let g = p.grid();
    let rho = p.particle_density;
    let eps = &f.solids_fraction;
    // The explicit limiter the KTGF models add to p_p (`cpu::stress::stress_cells`).
    let explicit_limiter = p.packing_implicit == 0 && p.stress_model != STRESS_MPPIC;
    let limiter: Vec<f32> = eps
        .iter()
        .map(|&e| {
            if explicit_limiter {
                packing_limiter_stress(
                    e,
                    p.limiter_onset,
                    p.mppic_pressure,
                    p.mppic_exponent,
                    p.packing_limit,
                    p.mppic_epsilon,
                )
            } else {
                0.0
            }
        })
        .collect();
    let solid: Vec<f32> = f
        .isotropic_solid_stress
        .iter()
        .zip(&limiter)
        .map(|(s, l)| s - l)
        .collect();
    let viscous =
        (p.stress_model == STRESS_KTGF_STRESS).then(|| viscous_stresses(p, &g, f, g.ny, g.ny + 1));
    let face_eps = |a: usize, b: usize| {
        let e = 0.5 * (eps[a] + eps[b]);
        (e > p.stress_min_solids_fraction).then_some(e * rho)
    };
    let mut x = vec![[0.0; N_TERMS]; g.n_xfaces()];
    let mut y = vec![[0.0; N_TERMS]; g.n_yfaces()];
    for j in 0..g.ny {
        for i in 0..=g.nx {
            let t = &mut x[g.xface(i, j)];
            t[GAS_PRESSURE] = -pressure_gradient_x(&g, &f.pressure, i, j) / rho;
            if let Some(dt) = packing_dt {
                t[PACKING_CORRECTION] = f.packing_velocity_x[g.xface(i, j)] / dt;
            }
            if let Some(dt) = projection_dt {
                t[PACKING_PROJECTION] = f.projection_velocity_x[g.xface(i, j)] / dt;
            }
            if g.xface_on_side_wall(i) {
                continue;
            }
            let (w, e) = (g.cell(i - 1, j), g.cell(i, j));
            let Some(mass) = face_eps(w, e) else { continue };
            t[SOLID_PRESSURE] = -(solid[e] - solid[w]) / g.dx / mass;
            t[LIMITER] = -(limiter[e] - limiter[w]) / g.dx / mass;
            if let Some(v) = &viscous {
                t[VISCOUS] = v.x_divergence(&g, i, j) / mass;
            }
        }
    }
    for j in 0..=g.ny {
        for i in 0..g.nx {
            let t = &mut y[g.yface(i, j)];
            t[GAS_PRESSURE] = -pressure_gradient_y(&g, &f.pressure, i, j) / rho;
            if let Some(dt) = packing_dt {
                t[PACKING_CORRECTION] = f.packing_velocity_y[g.yface(i, j)] / dt;
            }
            if let Some(dt) = projection_dt {
                t[PACKING_PROJECTION] = f.projection_velocity_y[g.yface(i, j)] / dt;
            }
            if j == 0 || g.yface_is_outlet(j) {
                continue;
            }
            let (s, n) = (g.cell(i, j - 1), g.cell(i, j));
            let Some(mass) = face_eps(s, n) else { continue };
            t[SOLID_PRESSURE] = -(solid[n] - solid[s]) / g.dy / mass;
            t[LIMITER] = -(limiter[n] - limiter[s]) / g.dy / mass;
            if let Some(v) = &viscous {
                t[VISCOUS] = v.y_divergence(&g, i, j) / mass;
            }
        }
    }
    BudgetFaces { x, y }
}

/// Each term's magnitude in cell c: √(½(a²_w + a²_e) + ½(a²_s + a²_n)).
pub fn cell_magnitudes(g: &Grid, faces: &BudgetFaces, c: usize) -> [f32; N_TERMS] {
    let (i, j) = g.cell_ij(c);
    let (w, e) = (&faces.x[g.xface(i, j)], &faces.x[g.xface(i + 1, j)]);
    let (s, n) = (&faces.y[g.yface(i, j)], &faces.y[g.yface(i, j + 1)]);
    std::array::from_fn(|k| {
        (0.5 * (w[k] * w[k] + e[k] * e[k]) + 0.5 * (s[k] * s[k] + n[k] * n[k])).sqrt()
    })
}

/// Each term's net magnitude in cell c: |(½(a_w + a_e), ½(a_s + a_n))|.
pub fn cell_net(g: &Grid, faces: &BudgetFaces, c: usize) -> [f32; N_TERMS] {
    let (i, j) = g.cell_ij(c);
    let (w, e) = (&faces.x[g.xface(i, j)], &faces.x[g.xface(i + 1, j)]);
    let (s, n) = (&faces.y[g.yface(i, j)], &faces.y[g.yface(i, j + 1)]);
    std::array::from_fn(|k| {
        let (x, y) = (0.5 * (w[k] + e[k]), 0.5 * (s[k] + n[k]));
        (x * x + y * y).sqrt()
    })
}

/// One sample of the budget: per term, the mean and the 90th percentile (nearest rank) of
/// the magnitude over the bed's cells, and the mean of the net magnitude.
#[derive(Clone, Debug, PartialEq)]
pub struct BudgetSample {
    pub bed_cells: usize,
    pub mean: [f64; N_TERMS],
    pub p90: [f64; N_TERMS],
    pub net: [f64; N_TERMS],
}

/// The bed-cell threshold of a run (εp): [`BED_SHARE_OF_PACKING_LIMIT`] of εmax.
pub fn bed_threshold(p: &Params) -> f32 {
    BED_SHARE_OF_PACKING_LIMIT * p.packing_limit
}

/// The budget of state `f` over its cells with εp above `threshold` (see [`budget_faces`]).
/// (The state, its two step lengths and the threshold are the natural arguments.)
pub fn budget_sample(
    p: &Params,
    f: &Fields,
    packing_dt: Option<f32>,
    projection_dt: Option<f32>,
    threshold: f32,
) -> BudgetSample {
    let g = p.grid();
    let faces = budget_faces(p, f, packing_dt, projection_dt);
    let bed: Vec<usize> = (0..g.n_cells())
        .filter(|&c| f.solids_fraction[c] > threshold)
        .collect();
    let cells: Vec<[f32; N_TERMS]> = bed
        .iter()
        .map(|&c| cell_magnitudes(&g, &faces, c))
        .collect();
    let n = cells.len();
    let mut mean = [0.0; N_TERMS];
    let mut p90 = [0.0; N_TERMS];
    let mut net = [0.0; N_TERMS];
    for &c in &bed {
        for (sum, v) in net.iter_mut().zip(cell_net(&g, &faces, c)) {
            *sum += v as f64 / n as f64;
        }
    }
    if n > 0 {
        for k in 0..N_TERMS {
            let mut v: Vec<f32> = cells.iter().map(|m| m[k]).collect();
            mean[k] = v.iter().map(|&a| a as f64).sum::<f64>() / n as f64;
            let rank = (0.9 * n as f64).ceil() as usize - 1;
            p90[k] = *v.select_nth_unstable_by(rank, f32::total_cmp).1 as f64;
        }
    }
    BudgetSample {
        bed_cells: n,
        mean,
        p90,
        net,
    }
}

/// The budget summed over a run's samples (kept in the run record, so a restart continues it).
#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StressBudget {
    /// Samples taken, and those with at least one bed cell.
    pub samples: u64,
    pub samples_with_bed: u64,
    /// Samples whose step repeated the packing correction: their u_c is the last repeat's.
    pub repeated_samples: u64,
    /// Bed cells summed over the samples.
    pub bed_cells: u64,
    /// Σ over every bed cell of every sample of each term's magnitude (m/s²).
    pub magnitude_sum: [f64; N_TERMS],
    /// Σ over the samples of each sample's 90th percentile (m/s²).
    pub p90_sum: [f64; N_TERMS],
    /// Σ over every bed cell of every sample of each term's net magnitude (m/s²).
    #[serde(default)]
    pub net_sum: [f64; N_TERMS],
    /// The bed-cell threshold (εp).
    pub threshold: f32,
}

impl StressBudget {
    pub fn add(&mut self, s: &BudgetSample, threshold: f32, repeated: bool) {
        self.samples += 1;
        self.threshold = threshold;
        self.repeated_samples += u64::from(repeated);
        if s.bed_cells == 0 {
            return;
        }
        self.samples_with_bed += 1;
        self.bed_cells += s.bed_cells as u64;
        for k in 0..N_TERMS {
            self.magnitude_sum[k] += s.mean[k] * s.bed_cells as f64;
            self.p90_sum[k] += s.p90[k];
            self.net_sum[k] += s.net[k] * s.bed_cells as f64;
        }
    }

    /// Mean magnitude of term k over every bed cell of every sample (m/s²; NaN without one).
    pub fn mean(&self, k: usize) -> f64 {
        self.magnitude_sum[k] / self.bed_cells as f64
    }

    /// Mean net magnitude of term k over every bed cell of every sample (m/s²).
    pub fn net(&self, k: usize) -> f64 {
        self.net_sum[k] / self.bed_cells as f64
    }

    /// The samples' 90th percentiles of term k, averaged (m/s²; NaN without a bed cell).
    pub fn p90(&self, k: usize) -> f64 {
        self.p90_sum[k] / self.samples_with_bed as f64
    }

    /// The `stress_budget` entry of summary.json's statistics.
    pub fn summary(&self) -> serde_json::Value {
        let mut terms = serde_json::Map::new();
        for (k, name) in TERMS.iter().enumerate() {
            terms.insert(
                name.to_string(),
                serde_json::json!({ "mean": self.mean(k), "p90": self.p90(k), "net_mean": self.net(k) }),
            );
        }
        serde_json::json!({
            "units": "m/s^2 per unit solids mass",
            "bed_solids_fraction_above": self.threshold,
            "samples": self.samples,
            "samples_with_repeated_packing_correction": self.repeated_samples,
            "bed_cells_per_sample": self.bed_cells as f64 / self.samples_with_bed.max(1) as f64,
            "gravity": GRAVITY_F64,
            "terms": terms,
            "file": "statistics/stress_budget.csv",
        })
    }

    /// `stress_budget.csv` in `dir`: a `# run_id` line, `#` lines saying what the numbers are,
    /// then `term,mean,p90,net_mean,samples,bed_cells_per_sample,bed_solids_fraction_above`, one row per
    /// term and one for gravity (the reference, constant).
    pub fn write(&self, dir: &Path, run_id: &str) -> Result<()> {
        std::fs::create_dir_all(dir)
            .map_err(|e| Error::Output(format!("cannot create '{}': {e}", dir.display())))?;
        let cells = self.bed_cells as f64 / self.samples_with_bed.max(1) as f64;
        let mut s = format!("# {}\n", run_id_comment(run_id));
        s.push_str(&format!(
            "# Acceleration magnitude (m/s^2, per unit solids mass) of each term over the bed's cells (solids fraction > {}), \
             time-averaged over {} statistics samples; mean: over every bed cell of every sample; p90: each sample's 90th percentile, averaged. \
             A cell's magnitude is sqrt(mean of squares of its two x-faces + mean of squares of its two y-faces); \
             net_mean: the mean of |(mean of its x-faces, mean of its y-faces)|, what does not cancel across the cell.\n",
            self.threshold, self.samples
        ));
        s.push_str("# solid_pressure: -grad(p_p)/(eps rho_p) (the MP-PIC tau for mppic with explicit packing); viscous: div(sigma' + sigma_xy)/(eps rho_p) (ktgf-stress); \
             limiter: the explicit packing limiter; packing_correction: u_c/dt of the implicit correction (the MP-PIC tau for mppic, the limiter for KTGF); \
             gas_pressure: -grad(p)/rho_p; gravity: g for reference.\n");
        s.push_str(&format!(
            "# {} of the samples' steps repeated the packing correction: there u_c is the last repeat's.\n",
            self.repeated_samples
        ));
        s.push_str(
            "term,mean,p90,net_mean,samples,bed_cells_per_sample,bed_solids_fraction_above\n",
        );
        let rows = (0..N_TERMS)
            .map(|k| (TERMS[k], self.mean(k), self.p90(k), self.net(k)))
            .chain(std::iter::once((
                "gravity",
                GRAVITY_F64,
                GRAVITY_F64,
                GRAVITY_F64,
            )));
        for (name, mean, p90, net) in rows {
            s.push_str(&format!(
                "{name},{mean},{p90},{net},{},{cells},{}\n",
                self.samples, self.threshold
            ));
        }
        write_atomic(&dir.join("stress_budget.csv"), s.as_bytes())
    }
}

/// A row of `stress_budget.csv`: term, mean, p90, net mean.
pub type BudgetRow = (String, f64, f64, f64);

/// One run's `stress_budget.csv`, in file order.
pub fn read_stress_budget(path: &Path) -> Result<Vec<BudgetRow>> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::Input(format!("reading '{}': {e}", path.display())))?;
    let mut rows = Vec::new();
    for line in text.lines().filter(|l| !l.starts_with('#')).skip(1) {
        let mut it = line.split(',');
        let (Some(name), Some(mean), Some(p90), Some(net)) =
            (it.next(), it.next(), it.next(), it.next())
        else {
            return Err(Error::Input(format!(
                "'{}': a row without term, mean, p90 and net_mean: {line}",
                path.display()
            )));
        };
        let num = |v: &str| v.trim().parse::<f64>().unwrap_or(f64::NAN);
        rows.push((name.to_string(), num(mean), num(p90), num(net)));
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::{STRESS_KTGF_PRESSURE, STRESS_KTGF_STRESS};

    /// A 6 × 5 grid of 1 cm cells with every cell at εp = 0.5, ρp = 2000 kg/m³.
    fn setup(model: u32, implicit: bool) -> (Params, Fields) {
        let p = Params {
            nx: 6,
            ny: 5,
            dx: 0.01,
            dy: 0.01,
            lz: 0.01,
            stress_model: model,
            particle_density: 2000.0,
            packing_limit: 0.6,
            stress_min_solids_fraction: 1e-6,
            limiter_onset: 0.57,
            mppic_pressure: 100.0,
            mppic_exponent: 3.0,
            mppic_epsilon: 0.01,
            restitution: 0.9,
            g0_max: 1000.0,
            packing_implicit: u32::from(implicit),
            ..bytemuck::Zeroable::zeroed()
        };
        let g = p.grid();
        let mut f = Fields::new(&g);
        f.solids_fraction.fill(0.5);
        (p, f)
    }

    #[test]
    fn known_gradients_give_known_means() {
        let (p, mut f) = setup(STRESS_KTGF_PRESSURE, true);
        let g = p.grid();
        for c in 0..g.n_cells() {
            let (i, j) = g.cell_ij(c);
            let (x, y) = g.cell_centre(i, j);
            // p_p = 1000 x + 500 y Pa: |∇p_p| = 1118.03 Pa/m, /(0.5 · 2000) = 1.11803 m/s²
            // at every interior face. Gas p = 9000 (0.05 − y) Pa: ∇p/ρp = 4.5 m/s².
            f.isotropic_solid_stress[c] = 1000.0 * x + 500.0 * y;
            f.pressure[c] = 9000.0 * (0.05 - y);
        }
        // u_c = (0.01, −0.02) m/s on every face, Δt = 1e-3 s: 22.3607 m/s²; the projection's
        // w = (0.003, 0.004) m/s with its Δt of 2e-3 s: 2.5 m/s².
        f.packing_velocity_x.fill(0.01);
        f.packing_velocity_y.fill(-0.02);
        f.projection_velocity_x.fill(0.003);
        f.projection_velocity_y.fill(0.004);
        // Only the interior cells are bed cells: the border cells have wall/outlet faces.
        for c in 0..g.n_cells() {
            let (i, j) = g.cell_ij(c);
            if i == 0 || i == g.last_column() || j == 0 || j == g.last_row() {
                f.solids_fraction[c] = 0.2;
            }
        }
        // The border's εp enters the face εp of the bed cells' outer faces; keep it out.
        let inner = |c: usize| {
            let (i, j) = g.cell_ij(c);
            i > 1 && i < g.last_column() - 1 && j > 1 && j < g.last_row() - 1
        };
        let s = budget_sample(&p, &f, Some(1e-3), None, 0.3);
        assert_eq!(s.bed_cells, 12);
        // The 2 × 1 inner-most cells see only 0.5-faces; check them cell by cell first.
        let faces = budget_faces(&p, &f, Some(1e-3), None);
        let projected = budget_faces(&p, &f, Some(1e-3), Some(2e-3));
        for c in (0..g.n_cells()).filter(|&c| inner(c)) {
            let m = cell_magnitudes(&g, &faces, c);
            // The projection's term only where it ran, and then w/Δt.
            assert_eq!(m[PACKING_PROJECTION], 0.0);
            let mp = cell_magnitudes(&g, &projected, c)[PACKING_PROJECTION];
            assert!((mp - 2.5).abs() < 1e-5, "{mp}");
            // f32 sums of ~1e3 Pa over 1 cm: the gradient is good to ~1e-5 relative.
            assert!((m[SOLID_PRESSURE] - 1.118_034).abs() < 1e-4, "{m:?}");
            assert!((m[GAS_PRESSURE] - 4.5).abs() < 1e-4, "{m:?}");
            assert!((m[PACKING_CORRECTION] - 22.360_68).abs() < 1e-3, "{m:?}");
            assert_eq!((m[VISCOUS], m[LIMITER]), (0.0, 0.0));
        }
        // Over all 12 bed cells the outer faces of the border ring have face εp 0.35: x-faces
        // 1000/700, y-faces 500/700 m/s², the rest 1 and 0.5. By hand (cell magnitudes 1.37859
        // ×4, 1.33057 ×2, 1.17478 ×4, 1.11803 ×2): mean 1.259223, nearest-rank p90 1.378590.
        assert!((s.mean[SOLID_PRESSURE] - 1.259_223).abs() < 1e-4, "{s:?}");
        assert!((s.p90[SOLID_PRESSURE] - 1.378_590).abs() < 1e-4, "{s:?}");
        // Over all 12 bed cells the gas and packing terms are uniform (no face is a wall's or
        // the outlet's), so their mean and p90 are the values above.
        assert!((s.mean[GAS_PRESSURE] - 4.5).abs() < 1e-4, "{s:?}");
        assert!(
            (s.mean[PACKING_CORRECTION] - 22.360_68).abs() < 1e-3,
            "{s:?}"
        );
        assert!(
            (s.p90[PACKING_CORRECTION] - 22.360_68).abs() < 1e-3,
            "{s:?}"
        );
        // Uniform fields have no part that cancels: net = magnitude.
        assert!((s.net[GAS_PRESSURE] - 4.5).abs() < 1e-4, "{s:?}");
        assert!(
            (s.net[PACKING_CORRECTION] - 22.360_68).abs() < 1e-3,
            "{s:?}"
        );
        // u_c alternating in sign from x-face to x-face (a kick back and forth, 10 m/s²): every
        // cell's two x-faces cancel, so net is 0 while the magnitude keeps the amplitude.
        for j in 0..g.ny {
            for i in 0..=g.nx {
                f.packing_velocity_x[g.xface(i, j)] = if i % 2 == 0 { 0.01 } else { -0.01 };
            }
        }
        f.packing_velocity_y.fill(0.0);
        let kick = budget_sample(&p, &f, Some(1e-3), None, 0.3);
        assert!(
            (kick.mean[PACKING_CORRECTION] - 10.0).abs() < 1e-4,
            "{kick:?}"
        );
        assert_eq!(kick.net[PACKING_CORRECTION], 0.0, "{kick:?}");
        // Without a correction this step the u_c fields are not read.
        let none = budget_sample(&p, &f, None, None, 0.3);
        assert_eq!(none.mean[PACKING_CORRECTION], 0.0);
    }

    #[test]
    fn the_explicit_limiter_is_split_from_p_p() {
        let (p, mut f) = setup(STRESS_KTGF_PRESSURE, false);
        let g = p.grid();
        // εp rising 0.58 → 0.59 across the columns: the limiter is explicit and nonzero.
        for c in 0..g.n_cells() {
            let (i, _) = g.cell_ij(c);
            f.solids_fraction[c] = 0.58 + 0.002 * i as f32;
            let lim = packing_limiter_stress(f.solids_fraction[c], 0.57, 100.0, 3.0, 0.6, 0.01);
            f.isotropic_solid_stress[c] = 10.0 + lim;
        }
        let faces = budget_faces(&p, &f, None, None);
        let (w, e) = (g.cell(2, 2), g.cell(3, 2));
        let t = faces.x[g.xface(3, 2)];
        // p_p is uniform: no solid-pressure force, all of the isotropic gradient is the limiter.
        assert!(t[SOLID_PRESSURE].abs() < 1e-3, "{t:?}");
        let lim = |c: usize| f.isotropic_solid_stress[c] - 10.0;
        let mass = 0.5 * (f.solids_fraction[w] + f.solids_fraction[e]) * 2000.0;
        let want = -(lim(e) - lim(w)) / 0.01 / mass;
        assert!(
            want < -1.0 && (t[LIMITER] - want).abs() < 1e-3 * want.abs(),
            "{t:?} {want}"
        );
    }

    #[test]
    fn the_viscous_term_is_the_stencil_of_the_stress_pass() {
        let (p, mut f) = setup(STRESS_KTGF_STRESS, true);
        let g = p.grid();
        for c in 0..g.n_cells() {
            let (i, j) = g.cell_ij(c);
            f.solids_velocity[c] = [0.1 * (j as f32).sin(), 0.05 * i as f32];
            f.solids_shear_viscosity[c] = 0.2;
            f.solids_bulk_viscosity[c] = 0.1;
            f.granular_temperature[c] = 1e-3;
        }
        let faces = budget_faces(&p, &f, None, None);
        // The stress pass with p_p = 0 leaves only the viscous part in a_int.
        let mut s = f.clone();
        crate::cpu::stress::stress_faces(&p, &mut s, g.ny, false);
        let mut nonzero = 0;
        for (k, t) in faces.x.iter().enumerate() {
            assert_eq!(t[VISCOUS], s.stress_accel_x[k], "x-face {k}");
            nonzero += usize::from(t[VISCOUS] != 0.0);
        }
        for (k, t) in faces.y.iter().enumerate() {
            assert_eq!(t[VISCOUS], s.stress_accel_y[k], "y-face {k}");
        }
        assert!(nonzero > 10);
    }

    #[test]
    fn the_run_sums_weight_every_bed_cell() {
        let mut b = StressBudget::default();
        let s = |n, v| BudgetSample {
            bed_cells: n,
            mean: [v; N_TERMS],
            p90: [2.0 * v; N_TERMS],
            net: [0.5 * v; N_TERMS],
        };
        b.add(&s(10, 1.0), 0.3, false);
        b.add(&s(30, 3.0), 0.3, true);
        b.add(&s(0, 0.0), 0.3, false);
        // (10 · 1 + 30 · 3) / 40 = 2.5; p90 (2 + 6)/2 = 4 over the two samples with a bed.
        assert_eq!(b.mean(0), 2.5);
        assert_eq!(b.p90(0), 4.0);
        assert_eq!(b.net(0), 1.25);
        assert_eq!(
            (b.samples, b.samples_with_bed, b.repeated_samples),
            (3, 2, 1)
        );
    }
}
