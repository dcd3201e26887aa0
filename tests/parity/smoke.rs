//! The GPU state and the kernel benchmark: every buffer binds by name, every kernel runs.

use super::*;

/// Every buffer `buffer_sizes` sizes can be bound by its WGSL name (the two lists in
/// src/gpu/buffers.rs stay in step).
#[test]
fn every_state_buffer_is_bindable_by_name() {
    let case = reduced_bed();
    let params = Params::from_case(&case, &case_grid(&case));
    let Some(ctx) = require_gpu_or_skip("every_state_buffer_is_bindable_by_name") else {
        return;
    };
    let b = fluidbed::gpu::GpuBuffers::new(&ctx, &params).expect("buffers");
    for (name, _) in fluidbed::gpu::buffers::buffer_sizes(&params) {
        assert!(
            b.by_name(name).is_some(),
            "no buffer bound to the name {name}"
        );
    }
    assert!(b.by_name("params").is_some());
    assert!(b.by_name("storage_params").is_some());
    assert!(b.by_name("no_such_buffer").is_none());
    // Textures: the sampled name and the storage (`_out`) name reach the same texture, of the
    // size texture_sizes gives.
    for (name, w, h, format) in fluidbed::gpu::buffers::texture_sizes(&params) {
        let t = b
            .texture_by_name(name)
            .unwrap_or_else(|| panic!("no texture {name}"));
        let out = b
            .texture_by_name(&format!("{name}_out"))
            .unwrap_or_else(|| panic!("no texture {name}_out"));
        assert_eq!(t, out, "{name} and {name}_out are different textures");
        assert_eq!(
            (t.width(), t.height(), t.format()),
            (w, h, format),
            "{name}"
        );
        assert!(
            b.by_name(name).is_none(),
            "{name} is both a buffer and a texture"
        );
    }
    assert!(b.texture_by_name("no_such_texture_out").is_none());
}

/// `fluidbed bench kernel` runs every entry it names on a real state (binding or setup errors
/// would surface here, not in a benchmark session), reports one finite, positive time per round
/// (time_kernel fails if the CG's stop flag was set before or after the timing, i.e. if the CG
/// dispatches returned at once), and refuses a name it does not know and a CG set up from a
/// zero right-hand side (no warm-up step).
#[test]
fn kernel_bench_runs_every_kernel() {
    use fluidbed::bench::kernel::{time_kernel, KERNELS};
    let case = reduced_bed();
    let params = Params::from_case(&case, &case_grid(&case));
    for entry in KERNELS {
        let Some(ctx) = require_gpu_or_skip("kernel_bench_runs_every_kernel") else {
            return;
        };
        if !ctx.has_timestamps() {
            println!(
                "kernel_bench_runs_every_kernel: skipped, the adapter has no timestamp queries"
            );
            return;
        }
        let gpu = GpuBackend::new(ctx, &params).expect("GPU backend builds");
        let times = time_kernel(&case, gpu, entry, 2, 2, 2).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(times.len(), 2, "{entry}");
        assert!(
            times.iter().all(|t| t.is_finite() && *t > 0.0),
            "{entry}: {times:?}"
        );
    }
    let Some(ctx) = require_gpu_or_skip("kernel_bench_runs_every_kernel") else {
        return;
    };
    let gpu = GpuBackend::new(ctx, &params).expect("GPU backend builds");
    let e = time_kernel(&case, gpu, "no_such_kernel", 0, 1, 1)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("no_such_kernel") && e.contains("cg_apply"),
        "{e}"
    );
    let Some(ctx) = require_gpu_or_skip("kernel_bench_runs_every_kernel") else {
        return;
    };
    let gpu = GpuBackend::new(ctx, &params).expect("GPU backend builds");
    let e = time_kernel(&case, gpu, "cg_apply", 0, 1, 1)
        .unwrap_err()
        .to_string();
    assert!(e.contains("stopped at its start"), "{e}");
}

/// The traffic count of `bench throughput`: a kernel's bound bytes are the sizes of the
/// buffers its entry point binds (uniforms left out), and a step's count per pass is what its
/// dispatches bound and how many there were: the gather moves at least every parcel's
/// position and velocity, and a second step's count is its own (taking the count resets it).
#[test]
fn pass_traffic_counts_the_bound_buffers_and_dispatches() {
    let case = reduced_bed();
    let params = Params::from_case(&case, &case_grid(&case));
    let Some(ctx) = require_gpu_or_skip("pass_traffic_counts_the_bound_buffers_and_dispatches")
    else {
        return;
    };
    let gpu = GpuBackend::new(ctx, &params).expect("GPU backend");
    let sizes = fluidbed::gpu::buffers::buffer_sizes(&params);
    let size = |name: &str| sizes.iter().find(|(n, _)| *n == name).unwrap().1;
    let (module, info) =
        fluidbed::gpu::validate_wgsl("scatter", &fluidbed::gpu::scatter::shader_source(false))
            .unwrap();
    let want: u64 = fluidbed::gpu::entry_bindings(&module, &info, "scatter_decode")
        .unwrap()
        .iter()
        .filter(|b| b.kind == fluidbed::gpu::BindingKind::Storage)
        .map(|b| match b.name.as_str() {
            "storage_params" => gpu.buffers.storage_params.size(),
            name => size(name),
        })
        .sum();
    assert_eq!(gpu.kernels.scatter.scatter_decode.bound_bytes, want);
    assert!(want > 0);

    let mut s = Solver::new(&case, gpu, &seed_parcels(&case)).unwrap();
    s.backend.take_pass_traffic();
    let report = s.step().unwrap();
    let first = s.backend.take_pass_traffic();
    // Every CG iteration dispatches at least its operator, its update and its direction update,
    // after the start and its scalars (a recorded iteration past the device's stop still counts).
    let cg_dispatches = first
        .iter()
        .find(|(p, _)| *p == "pressure_solve")
        .map_or(0, |(_, t)| t.dispatches);
    let least = 2 + 3 * report.cg.iterations as u64;
    assert!(
        report.cg.iterations > 0 && cg_dispatches >= least,
        "pressure_solve: {cg_dispatches} dispatches counted for {} iterations (at least {least})",
        report.cg.iterations
    );
    let of = |v: &[(&str, PassTraffic)], pass: &str| {
        v.iter().find(|(p, _)| *p == pass).map(|(_, t)| t.bytes)
    };
    let parcels = size("parcel_pos") + size("parcel_vel");
    let gather = of(&first, "gather_advect").expect("the gather counted");
    assert!(
        gather >= parcels,
        "gather_advect bound {gather} B, less than the parcels' {parcels} B"
    );
    assert!(of(&first, "pressure_solve").unwrap_or(0) > 0);
    s.step().unwrap();
    let second = s.backend.take_pass_traffic();
    // The same pass list, each counted once (not the two steps' sum: at most 3× the first,
    // since CG iterations and projection rounds vary between steps).
    let g2 = of(&second, "gather_advect").unwrap();
    assert!(
        g2 < 3 * gather,
        "the count did not reset: {g2} after {gather}"
    );
    assert!(s.backend.take_pass_traffic().is_empty());
}
