//! The memory bandwidth a step is measured against (`fluidbed bench throughput`'s traffic
//! table): a streaming copy, counted as STREAM counts it (bytes read + bytes written), on the
//! device (a WGSL kernel over every core lavapipe has) and on the host (one thread: what the
//! CPU backend has).

use crate::gpu::GpuContext;
use std::time::Instant;

/// Bytes of each of the two copy buffers: four times a 32 MiB last-level cache, so the copy
/// streams from memory; within wgpu's default 128 MiB storage binding.
pub const COPY_BYTES: u64 = 128 << 20;

/// Median of `rounds` timings of `reps` copies, as bytes per second.
fn rate(bytes: u64, reps: u32, mut times: Vec<f64>) -> f64 {
    let t = crate::bench::throughput::median(&mut times);
    2.0 * bytes as f64 * reps as f64 / t
}

/// `threads` threads copying `COPY_BYTES` between two host arrays, each its slice (`rounds`
/// timings, median), B/s: one thread is what the CPU backend has, every core the machine's
/// memory bandwidth.
pub fn host_copy(threads: usize, rounds: usize) -> f64 {
    let n = (COPY_BYTES / 8) as usize;
    let from: Vec<u64> = (0..n as u64).collect();
    let mut to = vec![0u64; n];
    let chunk = n.div_ceil(threads.max(1));
    let copy = |to: &mut [u64]| {
        std::thread::scope(|s| {
            for (t, f) in to.chunks_mut(chunk).zip(from.chunks(chunk)) {
                s.spawn(move || t.copy_from_slice(std::hint::black_box(f)));
            }
        })
    };
    copy(&mut to); // touch every page before timing
    let times = (0..rounds.max(1))
        .map(|_| {
            let t = Instant::now();
            copy(&mut to);
            std::hint::black_box(&mut to);
            t.elapsed().as_secs_f64()
        })
        .collect();
    rate(COPY_BYTES, 1, times)
}

const COPY_WGSL: &str = "
@group(0) @binding(0) var<storage, read> copy_from: array<vec4<u32>>;
@group(0) @binding(1) var<storage, read_write> copy_to: array<vec4<u32>>;
@compute @workgroup_size(256)
fn stream_copy(@builtin(global_invocation_id) gid: vec3<u32>,
               @builtin(num_workgroups) groups: vec3<u32>) {
    // One element per invocation, as the step's kernels go; rows of workgroups past 65535.
    let k = gid.x + gid.y * groups.x * 256u;
    if k < arrayLength(&copy_to) {
        copy_to[k] = copy_from[k];
    }
}
";

/// A WGSL kernel copying `COPY_BYTES` on the device, `reps` copies a submission (so a real
/// GPU's submit latency does not count), `rounds` submissions timed by wall clock, median: B/s.
/// The bytes shrink to the adapter's storage-binding limit where that is smaller.
pub fn device_copy(ctx: &GpuContext, reps: u32, rounds: usize) -> Result<f64, String> {
    let bytes = COPY_BYTES
        .min(ctx.limits.max_storage_buffer_binding_size)
        .min(ctx.limits.max_buffer_size)
        / 16
        * 16;
    let device = &ctx.device;
    let buffer = |label| {
        device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            size: bytes,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        })
    };
    let (from, to) = (buffer("copy_from"), buffer("copy_to"));
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("stream_copy"),
        source: wgpu::ShaderSource::Wgsl(COPY_WGSL.into()),
    });
    let pipeline = crate::gpu::compute_pipeline(ctx, &module, "stream_copy")?;
    let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("stream_copy"),
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: from.as_entire_binding(),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: to.as_entire_binding(),
            },
        ],
    });
    let (gx, gy) = crate::gpu::workgroups_1d(
        (bytes / 16) as u32,
        ctx.limits.max_compute_workgroups_per_dimension,
    );
    let run = |n: u32| -> Result<f64, String> {
        let mut encoder = device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_pipeline(&pipeline);
            pass.set_bind_group(0, &bind_group, &[]);
            for _ in 0..n {
                pass.dispatch_workgroups(gx, gy, 1);
            }
        }
        let t = Instant::now();
        let submission = ctx.queue.submit([encoder.finish()]);
        ctx.wait(Some(submission))?;
        Ok(t.elapsed().as_secs_f64())
    };
    run(1)?; // compile and fault the pages in
    let times = (0..rounds.max(1))
        .map(|_| run(reps))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(rate(bytes, reps, times))
}

#[cfg(test)]
mod tests {
    #[test]
    fn rate_counts_a_read_and_a_write() {
        // 1 MiB copied 4 times in a median 2 ms: 2 × 4 MiB / 2 ms.
        let r = super::rate(1 << 20, 4, vec![0.003, 0.002, 0.001]);
        assert!((r - 2.0 * 4.0 * (1u64 << 20) as f64 / 0.002).abs() < 1e-6 * r);
    }
}
