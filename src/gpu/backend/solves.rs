//! The device CG's host side: a solve in batches of iterations between readbacks of its
//! scalars, on any of the step's systems, and the projection's parcel-operator pass, whose
//! active-set rounds each solve and join, the join count read back with the CG's scalars.

use super::{CgSystem, GpuBackend, Kernels};
use crate::gpu::pressure_solve::{CgScalars, PressureSolveKernels};
use crate::state::CgReport;
use crate::Result;

impl GpuBackend {
    /// The CG: start and the last solve's iteration count in one submission, then batches of
    /// `k` iterations until the device has stopped. With `join` (the parcel projection's
    /// rounds) every submission ends with the join, which acts on the device only once the CG
    /// has stopped, and its count comes back in the scalars' read: one host synchronization a
    /// round fewer. Returns the scalars and the count (0 without `join`).
    pub(super) fn pressure_solve_batches(
        &mut self,
        system: CgSystem,
        label: &'static str,
        max_iterations: u32,
        k: u32,
        preconditioner: crate::numerics::Preconditioner,
        join: bool,
    ) -> Result<(CgScalars, u32)> {
        let last = self.last_iterations[system.history_slot()];
        let first = PressureSolveKernels::first_batch(last, k).min(max_iterations);
        self.pass(label, |pass, ks, _| {
            ks.cg(system).encode_start(pass, preconditioner);
            ks.cg(system).encode_iterations(pass, first, preconditioner);
        });
        let mut recorded = first;
        let mut s = self.cg_scalars_after(join)?;
        while s.0.done == 0 && recorded < max_iterations {
            let batch = k.min(max_iterations - recorded);
            self.pass(label, |pass, ks, _| {
                ks.cg(system).encode_iterations(pass, batch, preconditioner)
            });
            recorded += batch;
            s = self.cg_scalars_after(join)?;
        }
        Ok(s)
    }

    /// A whole solve on `system`: the starting scalars, the batches, the report; a zero
    /// right-hand side gives the zero solution (`solution`), as on the CPU. (The system, its
    /// names and the solve's four settings are the natural arguments.)
    #[allow(clippy::too_many_arguments)]
    pub(super) fn cg_solve(
        &mut self,
        system: CgSystem,
        label: &'static str,
        solution: &'static str,
        tolerance: f32,
        max_iterations: u32,
        check_interval: u32,
        preconditioner: crate::numerics::Preconditioner,
    ) -> Result<CgReport> {
        let (s, _) = self.cg_solve_scalars(
            system,
            label,
            solution,
            (tolerance, max_iterations, check_interval),
            preconditioner,
            false,
        )?;
        Ok(cg_report(&s))
    }

    /// `cg_solve`'s final scalars (`bb` = 0: the right-hand side was zero, the solution is),
    /// and with `join` the join count (`pressure_solve_batches`).
    pub(super) fn cg_solve_scalars(
        &mut self,
        system: CgSystem,
        label: &'static str,
        solution: &'static str,
        (tolerance, max_iterations, check_interval): (f32, u32, u32),
        preconditioner: crate::numerics::Preconditioner,
        join: bool,
    ) -> Result<(CgScalars, u32)> {
        let k = check_interval.max(1);
        self.kernels.cg(system).write_start(
            &self.ctx,
            &self.buffers,
            tolerance,
            max_iterations,
            preconditioner,
        );
        let (s, joined) =
            self.pressure_solve_batches(system, label, max_iterations, k, preconditioner, join)?;
        self.last_iterations[system.history_slot()] = Some(s.iterations);
        if s.bb == 0.0 {
            let x = self.buffers.buffer(solution).clone();
            self.encoder().clear_buffer(&x, 0, None);
        }
        Ok((s, joined))
    }

    /// The face projection's solve from the system `encode_assemble` left: φ by the CG with
    /// multigrid, then w per face.
    pub(super) fn face_projection_solve(
        &mut self,
        tolerance: f32,
        max_iterations: u32,
        check_interval: u32,
    ) -> Result<CgReport> {
        let report = self.cg_solve(
            CgSystem::Projection,
            "packing_projection",
            "projection_potential",
            tolerance,
            max_iterations,
            check_interval,
            crate::numerics::Preconditioner::Multigrid,
        )?;
        self.pass("packing_projection", |pass, k, b| {
            let p = k.packing_projection.as_ref().expect("built");
            p.encode_velocity(pass, b)
        });
        Ok(report)
    }

    /// One projection pass on the parcel operator (`crate::cpu::projection_parcels::parcel_pass`):
    /// in the first, the faces' w into the velocities; then the system on the device and rounds
    /// of the active set, each a solve and the joins, whose count (read with the solve's last
    /// scalars) decides whether another round runs.
    pub(super) fn parcel_projection_pass(
        &mut self,
        tolerance: f32,
        max_iterations: u32,
        check_interval: u32,
        first: bool,
    ) -> Result<CgReport> {
        use crate::physics::packing::PROJECTION_ACTIVE_SET_ROUNDS as ACTIVE_SET_ROUNDS;
        let mut report = CgReport {
            converged: true,
            ..Default::default()
        };
        if first {
            // The velocities take the faces' w (cpu::packing_projection::projection_pass), the
            // sums refilled where they would leave the parcels.
            self.pass("packing_projection", |pass, k, b| {
                let p = k.packing_projection.as_ref().expect("built");
                p.encode_assemble(pass, b)
            });
            report = self.face_projection_solve(tolerance, max_iterations, check_interval)?;
            self.pass("packing_projection", |pass, k, b| {
                let p = k.packing_projection.as_ref().expect("built");
                p.encode_apply(pass, b, &k.scatter);
            });
        }
        self.pass("packing_projection", |pass, k, b| {
            let excess = &k
                .packing_projection
                .as_ref()
                .expect("built")
                .projection_excess;
            parcels(k).encode_assemble(pass, b, &k.scatter, excess, first)
        });
        for round in 0..ACTIVE_SET_ROUNDS {
            let (s, joined) = self.cg_solve_scalars(
                CgSystem::ProjectionParcels { first, round },
                "packing_projection",
                "projection_lambda",
                (tolerance, max_iterations, check_interval),
                crate::numerics::Preconditioner::Multigrid,
                true,
            )?;
            if s.bb == 0.0 {
                break;
            }
            let r = cg_report(&s);
            report.iterations += r.iterations.max(1);
            report.relative_residual = r.relative_residual;
            report.converged &= r.converged;
            if joined == 0 {
                break;
            }
            self.pass("packing_projection", |pass, k, b| {
                parcels(k).encode_faces(pass, b)
            });
        }
        if first {
            self.pass("packing_projection", |pass, k, b| {
                parcels(k).encode_keep_first(pass, b)
            });
        }
        Ok(report)
    }

    /// The CG's scalars (slot 0) in one read; with `join`, after the join (cleared, then
    /// recorded: it acts only if the CG has stopped) and with its count behind them.
    fn cg_scalars_after(&mut self, join: bool) -> Result<(CgScalars, u32)> {
        const SCALARS: u64 = std::mem::size_of::<CgScalars>() as u64;
        let cg = self.buffers.buffer("cg").clone();
        let staging = self.cg_staging.clone();
        if !join {
            let bytes = self.read_small(cg, staging, SCALARS)?;
            return Ok((bytemuck::pod_read_unaligned(&bytes), 0));
        }
        let joined = self.buffers.buffer("projection_joined").clone();
        self.encoder().clear_buffer(&joined, 0, None);
        self.pass("packing_projection", |pass, k, b| {
            parcels(k).encode_join(pass, b)
        });
        let bytes = self.read_parts(&[(cg, SCALARS), (joined, 4)], staging)?;
        let s = bytemuck::pod_read_unaligned(&bytes[..SCALARS as usize]);
        let n = &bytes[SCALARS as usize..];
        Ok((s, u32::from_le_bytes([n[0], n[1], n[2], n[3]])))
    }
}

/// The parcel operator's kernels, which `projection_pass` builds before any parcel pass.
fn parcels(k: &Kernels) -> &crate::gpu::packing_projection::ParcelKernels {
    k.packing_projection
        .as_ref()
        .and_then(|p| p.parcels.as_ref())
        .expect("built by projection_pass")
}

/// A solve's report from its final scalars; a zero right-hand side is solved by zero.
pub(super) fn cg_report(s: &CgScalars) -> CgReport {
    if s.bb == 0.0 {
        return CgReport {
            iterations: 0,
            relative_residual: 0.0,
            converged: true,
        };
    }
    CgReport {
        iterations: s.iterations,
        // A NaN residual must reach the run's divergence check, so no clamping here.
        relative_residual: (s.rr / s.bb).sqrt(),
        converged: s.rr <= s.stop2,
    }
}
