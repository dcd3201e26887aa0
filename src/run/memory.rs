//! What a run will hold in memory, estimated from the buffer table before anything is
//! allocated (`fluidbed check` prints it; `check` and `run` refuse a case that cannot fit), so a
//! too-large case fails with one line instead of an allocation abort mid-start.

use crate::io::case::Case;
use crate::params::Params;
use crate::solver::case_grid;
use crate::state::{Fields, Parcels};
use crate::{Error, Result};

/// Whole copies of the state (parcels and fields) the run loop holds on the host besides the
/// backend's own: the state downloaded at each output, the last good output kept for the
/// end-of-run files, and the checkpoint's serialized bytes while it is written.
pub const HOST_STATE_COPIES: u64 = 3;

/// Bytes a case needs, by where they live.
#[derive(Clone, Debug, PartialEq)]
pub struct MemoryEstimate {
    /// One copy of `Parcels` and `Fields` (every member of their `MEMBERS` tables).
    pub state_bytes: u64,
    /// The GPU backend's buffers and textures: the state, then the scratch of `gpu/buffers.rs`.
    pub device_bytes: u64,
    /// The largest single GPU buffer (what the adapter's max_buffer_size must hold).
    pub largest_device_buffer: (&'static str, u64),
    /// Host memory with the CPU backend: its state and scratch (taken as the GPU scratch, the
    /// same CG, multigrid and sort vectors) plus [`HOST_STATE_COPIES`].
    pub host_bytes_cpu: u64,
    /// Host memory with the GPU backend: [`HOST_STATE_COPIES`] of the state.
    pub host_bytes_gpu: u64,
}

/// Bytes as GiB with two decimals (the unit of the refusal).
fn gib(bytes: u64) -> f64 {
    bytes as f64 / (1u64 << 30) as f64
}

/// Bytes as MiB with one decimal (the unit of `check`'s line).
fn mib(bytes: u64) -> f64 {
    bytes as f64 / (1u64 << 20) as f64
}

impl MemoryEstimate {
    pub fn of(case: &Case) -> MemoryEstimate {
        let grid = case_grid(case);
        let parcels = case.bed.parcels;
        let params = Params::from_case(case, &grid);
        let state_bytes = Parcels::MEMBERS
            .iter()
            .chain(Fields::MEMBERS)
            .map(|m| (m.len(&grid, parcels) * m.element_bytes) as u64)
            .sum();
        let buffers = crate::gpu::buffers::buffer_sizes(&params);
        let textures: u64 = crate::gpu::buffers::texture_sizes(&params)
            .iter()
            .map(|(_, w, h, f)| {
                *w as u64 * *h as u64 * f.block_copy_size(None).unwrap_or(16) as u64
            })
            .sum();
        let device_bytes = buffers.iter().map(|(_, b)| b).sum::<u64>() + textures;
        let largest_device_buffer = buffers
            .iter()
            .copied()
            .max_by_key(|(_, b)| *b)
            .unwrap_or(("none", 0));
        let copies = HOST_STATE_COPIES * state_bytes;
        MemoryEstimate {
            state_bytes,
            device_bytes,
            largest_device_buffer,
            host_bytes_cpu: device_bytes.max(state_bytes) + copies,
            host_bytes_gpu: copies,
        }
    }

    /// The line `fluidbed check` prints.
    pub fn line(&self) -> String {
        format!(
            "{} MiB host with the CPU backend, {} MiB host + {} MiB device with the GPU backend (largest GPU buffer {}: {} MiB)",
            sig(mib(self.host_bytes_cpu)),
            sig(mib(self.host_bytes_gpu)),
            sig(mib(self.device_bytes)),
            self.largest_device_buffer.0,
            sig(mib(self.largest_device_buffer.1)),
        )
    }

    /// Refuse `needed` host bytes above what the machine has (see [`available_host_bytes`]),
    /// naming both and the case's size.
    pub fn refuse_above_available(&self, case: &Case, needed: u64, backend: &str) -> Result<()> {
        let Some((available, source)) = available_host_bytes() else {
            return Ok(());
        };
        if needed <= available {
            return Ok(());
        }
        Err(Error::Input(format!(
            "{} x {} cells and {} parcels need about {:.2} GiB of host memory ({backend}; estimate from the buffer table), above the {:.2} GiB available ({source}); use fewer cells (domain.nx, domain.ny) or parcels (bed.parcels)",
            case.domain.nx,
            case.domain.ny,
            case.bed.parcels,
            gib(needed),
            gib(available),
        )))
    }
}

/// Three significant digits at least, without an exponent.
fn sig(x: f64) -> String {
    if x >= 100.0 {
        format!("{x:.0}")
    } else if x >= 1.0 {
        format!("{x:.1}")
    } else {
        format!("{x:.3}")
    }
}

/// Host memory a run may use: `FLUIDBED_MEMORY_LIMIT` (bytes) if set, else `MemAvailable` of
/// /proc/meminfo (what the kernel can hand out without swapping); None where neither is known.
pub fn available_host_bytes() -> Option<(u64, &'static str)> {
    if let Some(limit) = std::env::var("FLUIDBED_MEMORY_LIMIT")
        .ok()
        .and_then(|v| v.trim().parse::<u64>().ok())
    {
        return Some((limit, "FLUIDBED_MEMORY_LIMIT"));
    }
    let meminfo = std::fs::read_to_string("/proc/meminfo").ok()?;
    let kib = meminfo
        .lines()
        .find_map(|l| l.strip_prefix("MemAvailable:"))?
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse::<u64>()
        .ok()?;
    Some((kib * 1024, "MemAvailable in /proc/meminfo"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn case(nx: usize, ny: usize, parcels: usize) -> Case {
        let mut c = Case::from_toml_str(
            "name = \"m\"\n[domain]\nwidth = 0.1\nheight = 0.2\ndepth = 0.005\nnx = 10\nny = 20\n\
             [particles]\ndiameter = 500e-6\ndensity = 2660.0\n\
             [bed]\nheight = 0.05\nsolids_fraction = 0.5\nparcels = 2000\n",
        )
        .unwrap();
        (c.domain.nx, c.domain.ny, c.bed.parcels) = (nx, ny, parcels);
        c
    }

    /// The state is linear in cells and parcels: doubling the parcels adds exactly one parcel
    /// table per copy; the pos, vel, drag and alive members are 8 + 8 + 4 + 4 = 24 bytes.
    #[test]
    fn estimate_follows_the_member_tables() {
        let a = MemoryEstimate::of(&case(10, 20, 2000));
        let b = MemoryEstimate::of(&case(10, 20, 4000));
        let per_parcel: u64 = Parcels::MEMBERS
            .iter()
            .map(|m| m.element_bytes as u64)
            .sum();
        assert_eq!(per_parcel, 24);
        assert_eq!(b.state_bytes - a.state_bytes, 2000 * per_parcel);
        assert_eq!(
            b.host_bytes_gpu - a.host_bytes_gpu,
            HOST_STATE_COPIES * 2000 * per_parcel
        );
        assert!(
            a.device_bytes > a.state_bytes,
            "the GPU adds scratch: {a:?}"
        );
        assert!(a.host_bytes_cpu > a.host_bytes_gpu);
    }

    #[test]
    fn the_largest_grid_needs_tens_of_gib() {
        let e = MemoryEstimate::of(&case(8192, 8192, 2000));
        assert!(gib(e.host_bytes_gpu) > 20.0, "{e:?}");
        let line = e.line();
        assert!(
            line.contains("MiB host") && line.contains("device"),
            "{line}"
        );
    }
}
