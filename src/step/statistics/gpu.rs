//! Statistics sampling — the Rust half of `statistics.wgsl` (CPU twins in
//! `crate::cpu::statistics`): `statistics_sample` (one invocation per cell) then
//! `statistics_pressure_drop` (one invocation).

use crate::gpu::{compose, GpuBuffers, GpuContext, Kernel, Shader};

pub const STATISTICS_WGSL: &str = include_str!("statistics.wgsl");

pub fn shader_source() -> String {
    compose(&[STATISTICS_WGSL])
}

pub struct StatisticsKernels {
    pub statistics_sample: Kernel,
    pub statistics_pressure_drop: Kernel,
}

impl StatisticsKernels {
    pub fn new(ctx: &GpuContext, b: &GpuBuffers) -> Result<StatisticsKernels, String> {
        let shader = Shader::new(ctx, "statistics.wgsl", &shader_source())?;
        Ok(StatisticsKernels {
            statistics_sample: Kernel::new(ctx, &shader, "statistics_sample", b)?,
            statistics_pressure_drop: Kernel::new(ctx, &shader, "statistics_pressure_drop", b)?,
        })
    }

    /// One sample (the threshold is already in the `statistics` buffer).
    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, b: &GpuBuffers) {
        self.statistics_sample.dispatch(pass, b.n_cells());
        self.statistics_pressure_drop.dispatch_groups(pass, 1, 1);
    }
}
