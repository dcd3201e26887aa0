//! The backend factory the verification suite is written over: every whole-run test is one
//! generic function taking a [`BackendKind`], instantiated once per backend (tests/verification.rs).

use fluidbed::backend::Backend;
use fluidbed::cpu::CpuBackend;
use fluidbed::gpu::{require_gpu_or_skip, GpuBackend};
use fluidbed::params::Params;

/// Which backend a test runs on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BackendKind {
    /// The CPU reference backend (always available).
    Cpu,
    /// The GPU backend, the default one (`--backend auto`), on the preferred adapter.
    Gpu,
}

/// The backend `kind` built for `params`, or `None` when the GPU test must be skipped: without
/// an adapter `require_gpu_or_skip` prints "skipping <test_name>: no GPU adapter (<reason>)" and
/// the test returns; under FLUIDBED_REQUIRE_GPU=1 it panics instead (CI must not skip silently).
/// An adapter that exists but cannot build the backend (a case too large for it, a shader that
/// fails to compile) is a failure, never a skip.
pub fn make_backend(
    kind: BackendKind,
    params: &Params,
    test_name: &str,
) -> Option<Box<dyn Backend>> {
    match kind {
        BackendKind::Cpu => Some(Box::new(CpuBackend::new(*params))),
        BackendKind::Gpu => {
            let ctx = require_gpu_or_skip(test_name)?;
            let be = GpuBackend::new(ctx, params)
                .unwrap_or_else(|e| panic!("{test_name}: the GPU backend does not build: {e}"));
            Some(Box::new(be))
        }
    }
}
