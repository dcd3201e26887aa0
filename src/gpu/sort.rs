//! `sort_parcels` — the Rust half of `shaders/sort.wgsl` (CPU twin `crate::cpu::sort`): a
//! counting sort of the parcels by the cell of their CIC base node into the `*_sorted` buffers,
//! then copied back over the parcel buffers (all in one compute pass, so the benchmark's
//! timestamps cover the whole sort).

use super::{shader_module, GpuBuffers, GpuContext, Kernel};

pub const SORT_WGSL: &str = include_str!("../../shaders/sort.wgsl");

pub struct SortKernels {
    pub sort_clear: Kernel,
    pub sort_count: Kernel,
    pub sort_scan: Kernel,
    pub sort_scatter: Kernel,
    pub sort_copy_back: Kernel,
}

impl SortKernels {
    pub fn new(ctx: &GpuContext, b: &GpuBuffers) -> Result<SortKernels, String> {
        let m = shader_module(ctx, "sort.wgsl", &[SORT_WGSL])?;
        let k = |entry, names: &[&str]| Kernel::new(ctx, &m, SORT_WGSL, entry, b, names);
        Ok(SortKernels {
            sort_clear: k("sort_clear", &["sort_counts"])?,
            sort_count: k(
                "sort_count",
                &["parcel_pos", "parcel_alive", "parcel_key", "sort_counts"],
            )?,
            sort_scan: k("sort_scan", &["sort_counts"])?,
            sort_scatter: k(
                "sort_scatter",
                &[
                    "parcel_pos",
                    "parcel_vel",
                    "parcel_drag",
                    "parcel_alive",
                    "parcel_key",
                    "sort_counts",
                    "parcel_pos_sorted",
                    "parcel_vel_sorted",
                    "parcel_drag_sorted",
                    "parcel_alive_sorted",
                ],
            )?,
            sort_copy_back: k(
                "sort_copy_back",
                &[
                    "parcel_pos",
                    "parcel_vel",
                    "parcel_drag",
                    "parcel_alive",
                    "parcel_pos_sorted",
                    "parcel_vel_sorted",
                    "parcel_drag_sorted",
                    "parcel_alive_sorted",
                ],
            )?,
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
