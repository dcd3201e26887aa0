//! fluidbed's one error type. Every failure a user can meet is one of these and prints as one
//! line (the CLI writes `error: <it>` and exits with status 1); nothing the GPU or the file
//! system can refuse panics.

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A case file or `--set` override that does not load or validate (the case module's
    /// `CaseError` converts into it, so this type names no layer above it).
    #[error("{0}")]
    Case(String),
    /// The GPU backend: no adapter, a case that does not fit the adapter, a shader or pipeline
    /// that does not build, a device that fails or times out, a readback that cannot be mapped.
    #[error("{0}")]
    Gpu(String),
    /// Creating the output folder or writing an output file.
    #[error("{0}")]
    Output(String),
    /// A command-line value or request that cannot be carried out.
    #[error("{0}")]
    Input(String),
    /// A run stopped on request (Ctrl-C) after writing its checkpoint.
    #[error("{0}")]
    Interrupted(String),
}

/// `Result` with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
