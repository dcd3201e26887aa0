//! `fluidbed bench kernel`: one GPU entry point dispatched over and over on the state a case
//! reaches after some steps, to see what a change to that kernel buys. On this project's 2-core
//! VM the timings of one kernel wander by ±30 % from minute to minute; run the command under
//! `valgrind --tool=callgrind` with `--reps 0` and with `--reps N --rounds 1` (after one run under
//! callgrind that fills lavapipe's shader cache; a native run does not, seemingly because the
//! cache is keyed by the CPU features valgrind reports differently): the difference of the two
//! instruction totals over N is the kernel's instructions per dispatch plus 1/N of one round's
//! submit and readback, repeatable to ~0.1 % (docs/architecture.md quotes such counts).
//!
//! The CG kernels start from a solve that cannot stop (pressure zeroed, tolerance 0, after at
//! least one step so the pressure equation has a right-hand side; `cg_update` after one
//! `cg_apply`, so its d·Ad is this solve's), and the device-side stop flag is read before and
//! after the timing: a run whose dispatches returned at once is an error, not a time.

use crate::gpu::backend::map_and_read;
use crate::gpu::pressure_solve::CgScalars;
use crate::gpu::{GpuBackend, GpuBuffers, GpuContext};
use crate::init::seed_parcels;
use crate::io::case::Case;
use crate::numerics::Preconditioner;
use crate::solver::Solver;
use crate::{Error, Result};

/// The entry points `time_kernel` knows, in step order (a pass's several entry points as the
/// pass records them): `sort`, `scatter` as its pass records it on an
/// upload (with `scatter_clear`), `packing_velocity`, `packing_move` (with `scatter_clear`: it adds
/// the moved parcels to the sums), `gather_advect` as its pass records it (`scatter_clear`,
/// `gather_prepare`, the parcels and their sums for the next step), the multigrid kernels on
/// level 0, the coarse cycle from its first level, and one statistics sample (`statistics_sample`
/// and `statistics_pressure_drop`).
pub const KERNELS: [&str; 19] = [
    "sort",
    "scatter",
    "scatter_decode",
    "packing_assemble",
    "packing_velocity",
    "packing_move",
    "stress",
    "gas_predictor",
    "pressure_assemble",
    "correct",
    "gather_advect",
    "cg_apply",
    "cg_update",
    "mg_restrict",
    "mg_coarse_cycle",
    "mg_prolong_smooth",
    "cg_direction_update",
    "cg_start",
    "statistics",
];

/// `Ok` for a name in [`KERNELS`]; otherwise the one-line error naming the known ones.
pub fn check_kernel(entry: &str) -> Result<()> {
    if KERNELS.contains(&entry) {
        return Ok(());
    }
    Err(Error::Input(format!(
        "unknown kernel {entry}; expected one of {}",
        KERNELS.join(", ")
    )))
}

/// Run `warmup` steps of `case` on `gpu`, then `rounds` times one compute pass of `reps`
/// dispatches of `entry`; returns the device milliseconds per dispatch of each round (empty for
/// `reps` = 0, which only sets up: the baseline for an instruction count).
pub fn time_kernel(
    case: &Case,
    gpu: GpuBackend,
    entry: &str,
    warmup: usize,
    reps: u32,
    rounds: usize,
) -> Result<Vec<f64>> {
    check_kernel(entry)?;
    let mut solver = Solver::new(case, gpu, &seed_parcels(case))?;
    for _ in 0..warmup {
        solver.step()?;
    }
    let gpu = &solver.backend;
    let (ctx, b, k) = (&gpu.ctx, &gpu.buffers, &gpu.kernels);
    let ps = &k.pressure_solve;
    let level0 = entry == "mg_restrict" || entry == "mg_prolong_smooth";
    if level0 && ps.coarse_level() == 0 {
        return Err(Error::Input(format!(
            "on this {} x {} grid level 0 is inside mg_coarse_cycle ({} cells or fewer), so the solve never dispatches {entry} there; time mg_coarse_cycle",
            case.domain.nx,
            case.domain.ny,
            crate::multigrid::COARSE_CYCLE_MAX_CELLS
        )));
    }
    let solve = entry.starts_with("cg_") || entry.starts_with("mg_");
    if solve {
        let zeros = vec![0.0f32; b.n_cells() as usize];
        ctx.queue
            .write_buffer(b.buffer("pressure"), 0, bytemuck::cast_slice(&zeros));
        ps.write_start(ctx, b, 0.0, u32::MAX, Preconditioner::Multigrid);
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&Default::default());
            ps.encode_start(&mut pass, Preconditioner::Multigrid);
            if entry == "cg_update" {
                ps.cg_apply.dispatch_groups(&mut pass, ps.groups(), 1);
            }
        }
        ctx.wait(Some(ctx.queue.submit([enc.finish()])))
            .map_err(Error::Gpu)?;
        if read_cg(ctx, b)?.done != 0 {
            return Err(Error::Input(format!(
                "the CG set up for timing {entry} stopped at its start (zero right-hand side after {warmup} steps?): use --warmup 1 or more"
            )));
        }
    }
    let record = |pass: &mut wgpu::ComputePass<'_>| match entry {
        "sort" => k.sort.encode(pass, b),
        "scatter" => k.scatter.encode_accumulate(pass, b),
        "scatter_decode" => k.scatter.scatter_decode.dispatch(pass, b.n_cells()),
        "packing_assemble" => k.packing_correction.encode_assemble(pass, b),
        "stress" => k.stress.encode(pass, b, true),
        "gas_predictor" => k.gas_predictor.encode(pass, b),
        "pressure_assemble" => k.pressure_assemble.encode(pass, b),
        "correct" => k.correct.encode(pass, b),
        "gather_advect" => k.gather_advect.encode(pass, b, true, &k.scatter),
        "packing_velocity" => k.packing_correction.encode_velocity(pass, b),
        "packing_move" => {
            k.scatter.encode_clear(pass, b);
            k.packing_move.encode_move(pass, b)
        }
        "statistics" => k.statistics.encode(pass, b),
        "cg_apply" => ps.cg_apply.dispatch_groups(pass, ps.groups(), 1),
        "cg_update" => ps.cg_update.dispatch_groups(pass, ps.groups(), 1),
        "cg_direction_update" => ps.cg_direction_update.dispatch_groups(pass, ps.groups(), 1),
        "cg_start" => ps.cg_start.dispatch_groups(pass, ps.groups(), 1),
        "mg_restrict" => ps.mg_restrict.dispatch_level(pass, 0, ps.groups()),
        "mg_prolong_smooth" => ps.mg_prolong_smooth.dispatch_level(pass, 0, ps.groups()),
        _ => ps
            .mg_coarse_cycle
            .dispatch_level(pass, ps.coarse_level(), 1),
    };
    if reps == 0 {
        return Ok(Vec::new());
    }
    if !ctx.has_timestamps() {
        return Err(Error::Input(format!(
            "{} has no TIMESTAMP_QUERY feature: no kernel times (under callgrind, count instructions instead)",
            ctx.adapter_info.name
        )));
    }
    let queries = ctx.device.create_query_set(&wgpu::QuerySetDescriptor {
        label: Some("kernel bench"),
        ty: wgpu::QueryType::Timestamp,
        count: 2,
    });
    let buffer = |usage| {
        ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("kernel bench timestamps"),
            size: 16,
            usage,
            mapped_at_creation: false,
        })
    };
    let resolve = buffer(wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC);
    let staging = buffer(wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST);
    let period_ns = ctx.queue.get_timestamp_period() as f64;
    let mut times = Vec::with_capacity(rounds);
    for _ in 0..rounds {
        let mut enc = ctx.device.create_command_encoder(&Default::default());
        {
            let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
                label: Some(entry),
                timestamp_writes: Some(wgpu::ComputePassTimestampWrites {
                    query_set: &queries,
                    beginning_of_pass_write_index: Some(0),
                    end_of_pass_write_index: Some(1),
                }),
            });
            for _ in 0..reps {
                record(&mut pass);
            }
        }
        enc.resolve_query_set(&queries, 0..2, &resolve, 0);
        enc.copy_buffer_to_buffer(&resolve, 0, &staging, 0, 16);
        let submission = ctx.queue.submit([enc.finish()]);
        let ticks: [u64; 2] = bytemuck::pod_read_unaligned(
            &map_and_read(ctx, &staging, 16, Some(submission)).map_err(Error::Gpu)?,
        );
        let ms = ticks[1].saturating_sub(ticks[0]) as f64 * period_ns * 1e-6;
        times.push(ms / reps as f64);
    }
    if solve && read_cg(ctx, b)?.done != 0 {
        return Err(Error::Input(format!(
            "the CG stopped while {entry} was timed: the times would be of dispatches that returned at once"
        )));
    }
    Ok(times)
}

/// Slot 0 of the CG scalars.
fn read_cg(ctx: &GpuContext, b: &GpuBuffers) -> Result<CgScalars> {
    let bytes = std::mem::size_of::<CgScalars>() as u64;
    let staging = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("kernel bench cg"),
        size: bytes,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut enc = ctx.device.create_command_encoder(&Default::default());
    enc.copy_buffer_to_buffer(b.buffer("cg"), 0, &staging, 0, bytes);
    let submission = ctx.queue.submit([enc.finish()]);
    let data = map_and_read(ctx, &staging, bytes, Some(submission)).map_err(Error::Gpu)?;
    Ok(bytemuck::pod_read_unaligned(&data))
}
