//! `sort_parcels` — the Rust half of `sort.wgsl` (CPU twin `crate::cpu::sort`): a
//! counting sort of the parcels by the cell of their CIC base node into the `*_sorted` buffers,
//! then copied back over the parcel buffers (all in one compute pass, so the benchmark's
//! timestamps cover the whole sort).

use crate::gpu::{compose, GpuBuffers, GpuContext, Kernel, Shader};

pub const SORT_WGSL: &str = include_str!("sort.wgsl");

pub fn shader_source() -> String {
    compose(&[SORT_WGSL])
}

pub struct SortKernels {
    pub sort_clear: Kernel,
    pub sort_count: Kernel,
    pub sort_scan: Kernel,
    pub sort_scatter: Kernel,
    pub sort_copy_back: Kernel,
}

impl SortKernels {
    pub fn new(ctx: &GpuContext, b: &GpuBuffers) -> Result<SortKernels, String> {
        let shader = Shader::new(ctx, "sort.wgsl", &shader_source())?;
        let k = |entry| Kernel::new(ctx, &shader, entry, b);
        Ok(SortKernels {
            sort_clear: k("sort_clear")?,
            sort_count: k("sort_count")?,
            sort_scan: k("sort_scan")?,
            sort_scatter: k("sort_scatter")?,
            sort_copy_back: k("sort_copy_back")?,
        })
    }

    /// Histogram, scan, scatter into the sorted buffers, copy back.
    pub fn encode(&self, pass: &mut wgpu::ComputePass<'_>, b: &GpuBuffers) {
        self.sort_clear.dispatch(pass, b.n_cells() + 1);
        self.sort_count.dispatch(pass, b.n_parcels());
        self.sort_scan.dispatch_groups(pass, 1, 1);
        self.sort_scatter.dispatch(pass, b.n_parcels());
        self.sort_copy_back.dispatch(pass, b.n_parcels());
    }
}
