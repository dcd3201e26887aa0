//! GPU `scatter` / `scatter_decode` (src/step/scatter/scatter.wgsl) against their CPU twins
//! (src/step/scatter/cpu.rs) on a random parcel cloud.
//!
//! - The fixed-point accumulators must equal the CPU sums bit for bit: same integer CIC weights,
//!   same correctly rounded f32 products, same round-half-to-even, and integer sums do not depend
//!   on the order in which parcels are added.
//! - Two GPU runs, and a run with the parcels in another order, must give identical buffers.
//! - Decoded fields: εp and β are f32(count) · decode. WGSL leaves the rounding of an inexact
//!   int → float conversion (counts above 2^24) to the implementation, so the shader converts
//!   exactly (`i32_to_f32_exact`: two exact halves, one correctly rounded add = Rust's `as f32`)
//!   and the multiply is correctly rounded: εp and β must be bit-identical (0 ulp). v̄p and the drag
//!   velocity divide (decode / εp, then × count) and WGSL allows 2.5 ulp for f32 division, so they
//!   may differ from the CPU by a few ulp. εp_prev is a copy: exact.
//!
//! Skips (with a printed line) when no adapter exists, unless FLUIDBED_REQUIRE_GPU=1.

use fluidbed::cpu::scatter::{scatter, scatter_decode};
use fluidbed::gpu::buffers::GpuBuffers;
use fluidbed::gpu::scatter::ScatterKernels;
use fluidbed::gpu::{require_gpu_or_skip, GpuContext};
use fluidbed::grid::Grid;
use fluidbed::io::case::Case;
use fluidbed::params::Params;
use fluidbed::state::{Fields, Parcels, StepStats, ACC_PLANES};

use super::common::compare::{flat, max_ulps, ulps};
use super::common::rng::Rng;

const CASE: &str = r#"
name = "scatter-test"
[domain]
width = 0.3
height = 0.4
depth = 0.01
nx = 30
ny = 40
[particles]
diameter = 500e-6
density = 2500.0
[bed]
height = 0.2
solids_fraction = 0.55
parcels = 20000
"#;

fn setup() -> (Params, Grid) {
    let case = Case::from_toml_str(CASE).expect("test case parses");
    case.validate().expect("test case is valid");
    let d = &case.domain;
    let grid = Grid::new(d.nx, d.ny, d.width as f32, d.height as f32, d.depth as f32);
    (Params::from_case(&case, &grid), grid)
}

/// A cloud that exercises every branch: most parcels anywhere in the column, a dense clump in
/// one cell (large sums), some outside the walls (clamped weights), some exactly on cell
/// centres and faces (zero weights, ties), velocities up to the speed cap, drags up to the cap,
/// and about 5 % dead parcels.
fn cloud(p: &Params, g: &Grid, seed: u64) -> Parcels {
    let n = p.n_parcels as usize;
    let mut r = Rng::new(seed);
    let (w, h) = (g.width(), g.height());
    let vmax = p.max_parcel_speed;
    let mut parcels = Parcels::default();
    for k in 0..n {
        let pos = match k % 10 {
            0..=5 => [r.uniform(0.0, w), r.uniform(0.0, h)],
            6 => [r.uniform(0.10, 0.11), r.uniform(0.05, 0.06)],
            7 => [r.uniform(-0.02, w + 0.02), r.uniform(-0.02, h + 0.02)],
            8 => {
                let (i, j) = (r.below(g.nx as u64) as usize, r.below(g.ny as u64) as usize);
                let (x, y) = g.cell_centre(i, j);
                [x, y]
            }
            _ => {
                let (i, j) = (
                    r.below(g.nx as u64 + 1) as f32,
                    r.below(g.ny as u64 + 1) as f32,
                );
                [i * g.dx, j * g.dy]
            }
        };
        let speed = if k % 97 == 0 { vmax } else { 3.0 };
        parcels.pos.push(pos);
        parcels
            .vel
            .push([r.uniform(-speed, speed), r.uniform(-speed, speed)]);
        parcels.drag.push(if k % 13 == 0 {
            p.max_drag_over_eps
        } else {
            r.uniform(0.0, 0.01 * p.max_drag_over_eps)
        });
        parcels
            .alive
            .push(u32::from(!r.next_u64().is_multiple_of(20)));
    }
    parcels
}

/// Fields with a non-trivial "last step" εp, so the copy into εp_prev is visible.
fn start_fields(g: &Grid, seed: u64) -> Fields {
    let mut f = Fields::new(g);
    let mut r = Rng::new(seed);
    for e in f.solids_fraction.iter_mut() {
        *e = r.uniform(0.0, 0.6);
    }
    f
}

/// Upload, run clear + scatter + decode in one submit, read everything back.
fn gpu_run(
    ctx: &GpuContext,
    p: &Params,
    parcels: &Parcels,
    fields: &Fields,
) -> (Fields, StepStats) {
    let bufs = GpuBuffers::new(ctx, p).expect("buffers fit");
    bufs.upload(ctx, parcels, fields).expect("upload");
    let kernels = ScatterKernels::new(ctx, &bufs).expect("scatter kernels compile and bind");
    let mut enc = ctx
        .device
        .create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("scatter test"),
        });
    {
        let mut pass = enc.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("scatter"),
            timestamp_writes: None,
        });
        kernels.encode(&mut pass, &bufs);
    }
    let sub = ctx.queue.submit([enc.finish()]);
    ctx.wait(Some(sub)).expect("GPU finishes");
    let mut out_p = Parcels::default();
    let mut out_f = Fields::default();
    bufs.download(ctx, &mut out_p, &mut out_f)
        .expect("download");
    assert_eq!(&out_p, parcels, "scatter must not modify the parcels");
    let stats = bufs.read_step_stats(ctx).expect("stats");
    assert_eq!(
        bufs.read_step_stats(ctx)
            .expect("stats")
            .max_solids_fraction,
        0.0,
        "read_step_stats resets the stats"
    );
    (out_f, stats)
}

fn cpu_run(p: &Params, parcels: &Parcels, fields: &Fields) -> (Fields, f32) {
    let mut f = fields.clone();
    scatter(p, parcels, &mut f.accumulators);
    let (m, _) = scatter_decode(p, &mut f);
    (f, m)
}

fn assert_accumulators_equal(gpu: &[i32], cpu: &[i32], n_cells: usize, what: &str) {
    assert_eq!(gpu.len(), cpu.len());
    let bad: Vec<usize> = (0..gpu.len()).filter(|&k| gpu[k] != cpu[k]).collect();
    if let Some(&k) = bad.first() {
        panic!(
            "{what}: {} of {} accumulator counts differ; first: plane {}, cell {}: GPU {} vs CPU {}",
            bad.len(),
            gpu.len(),
            k / n_cells,
            k % n_cells,
            gpu[k],
            cpu[k]
        );
    }
}

/// Both ways of storing the sums: i64 atomics on pairs of planes where the adapter has them
/// (lavapipe does), and one i32 plane per sum (forced here by hiding the feature).
#[test]
fn gpu_scatter_matches_cpu() {
    let Some(mut ctx) = require_gpu_or_skip("gpu_scatter_matches_cpu") else {
        return;
    };
    println!("adapter: {}", ctx.describe());
    let paired = fluidbed::gpu::scatter::paired_accumulators(&ctx);
    scatter_matches_cpu(&ctx);
    if paired {
        ctx.features
            .remove(wgpu::Features::SHADER_INT64_ATOMIC_ALL_OPS);
        assert!(!fluidbed::gpu::scatter::paired_accumulators(&ctx));
        scatter_matches_cpu(&ctx);
    } else {
        println!("no 64-bit atomics on this adapter: only the i32 layout was tested");
    }
}

fn scatter_matches_cpu(ctx: &GpuContext) {
    println!(
        "sums in {} atomics",
        if fluidbed::gpu::scatter::paired_accumulators(ctx) {
            "paired i64"
        } else {
            "i32"
        }
    );
    let (p, g) = setup();
    let parcels = cloud(&p, &g, 7);
    let fields = start_fields(&g, 11);
    let (cpu, cpu_max) = cpu_run(&p, &parcels, &fields);
    let (gpu, stats) = gpu_run(ctx, &p, &parcels, &fields);

    assert_accumulators_equal(
        &gpu.accumulators,
        &cpu.accumulators,
        g.n_cells(),
        "GPU vs CPU",
    );
    assert!(
        cpu.accumulators.iter().any(|&c| c > 1 << 24),
        "the cloud should produce counts above 2^24"
    );

    assert_eq!(
        gpu.solids_fraction_prev, fields.solids_fraction,
        "εp_prev is last step's εp"
    );
    let u_eps = max_ulps(
        "solids_fraction",
        &gpu.solids_fraction,
        &cpu.solids_fraction,
        0,
    );
    let u_beta = max_ulps(
        "drag_coefficient",
        &gpu.drag_coefficient,
        &cpu.drag_coefficient,
        0,
    );
    let u_v = max_ulps(
        "solids_velocity",
        &flat(&gpu.solids_velocity),
        &flat(&cpu.solids_velocity),
        4,
    );
    let u_dv = max_ulps(
        "drag_velocity",
        &flat(&gpu.drag_velocity),
        &flat(&cpu.drag_velocity),
        4,
    );
    println!("decode, largest difference GPU vs CPU (ulp): εp {u_eps}, β {u_beta}, v̄p {u_v}, drag velocity {u_dv}");

    assert!(
        ulps(stats.max_solids_fraction, cpu_max) == 0,
        "max εp: GPU {} vs CPU {cpu_max}",
        stats.max_solids_fraction
    );
    let field_max = gpu.solids_fraction.iter().copied().fold(0.0f32, f32::max);
    assert_eq!(
        stats.max_solids_fraction, field_max,
        "the atomicMax reduction is the max of the decoded field"
    );
    // Nothing else was touched.
    let untouched = Fields {
        accumulators: vec![],
        ..Fields::new(&g)
    };
    assert_eq!(gpu.granular_temperature, untouched.granular_temperature);
    assert_eq!(gpu.gas_velocity_x, untouched.gas_velocity_x);
}

#[test]
fn gpu_scatter_is_deterministic_and_order_independent() {
    let Some(ctx) = require_gpu_or_skip("gpu_scatter_is_deterministic_and_order_independent")
    else {
        return;
    };
    let (p, g) = setup();
    let parcels = cloud(&p, &g, 3);
    let fields = start_fields(&g, 5);
    let (a, sa) = gpu_run(&ctx, &p, &parcels, &fields);
    let (b, sb) = gpu_run(&ctx, &p, &parcels, &fields);
    assert_eq!(a, b, "two GPU runs on the same input differ");
    assert_eq!(sa, sb);

    // The same parcels in reverse order: integer sums are order-free, so everything is identical.
    let mut rev = parcels.clone();
    rev.pos.reverse();
    rev.vel.reverse();
    rev.drag.reverse();
    rev.alive.reverse();
    let (c, _) = gpu_run(&ctx, &p, &rev, &fields);
    assert_accumulators_equal(
        &c.accumulators,
        &a.accumulators,
        g.n_cells(),
        "reversed vs original order",
    );
    assert_eq!(c, a);
}

#[test]
fn gpu_scatter_with_2d_dispatch_matches_cpu() {
    let Some(mut ctx) = require_gpu_or_skip("gpu_scatter_with_2d_dispatch_matches_cpu") else {
        return;
    };
    // Pretend the adapter allows only 16 workgroups per dimension: 20 000 parcels (79 workgroups)
    // and 7 200 counts (29) are then dispatched as 2D grids, which exercises linear_index and the
    // bound checks of the partial last row exactly as 100 M parcels would at 65 535.
    ctx.limits.max_compute_workgroups_per_dimension = 16;
    let (p, g) = setup();
    let parcels = cloud(&p, &g, 19);
    let fields = start_fields(&g, 23);
    let (cpu, _) = cpu_run(&p, &parcels, &fields);
    let (gpu, _) = gpu_run(&ctx, &p, &parcels, &fields);
    assert_eq!(gpu.accumulators.len(), ACC_PLANES * g.n_cells());
    assert_accumulators_equal(
        &gpu.accumulators,
        &cpu.accumulators,
        g.n_cells(),
        "2D dispatch vs CPU",
    );
    max_ulps(
        "solids_fraction",
        &gpu.solids_fraction,
        &cpu.solids_fraction,
        0,
    );
}

#[test]
fn oversized_state_is_refused_with_the_buffer_named() {
    let Some(ctx) = require_gpu_or_skip("oversized_state_is_refused_with_the_buffer_named") else {
        return;
    };
    let (mut p, _) = setup();
    // 8 bytes per parcel position: just above the adapter's binding limit.
    p.n_parcels = (ctx.limits.max_storage_buffer_binding_size / 8 + 1).min(u32::MAX as u64) as u32;
    match GpuBuffers::new(&ctx, &p) {
        Ok(_) => panic!("a {} -parcel state should not fit", p.n_parcels),
        Err(e) => {
            println!("refused as expected: {e}");
            assert!(
                e.contains("parcel_pos") && e.contains("max_storage_buffer_binding_size"),
                "{e}"
            );
        }
    }
}
