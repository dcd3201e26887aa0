//! IO: what a run reads and writes (issue 28 groups it here).
//!
//! - [`case`]: the case file (TOML schema, key table, validation, `--set` overrides, the
//!   shipped cases) and its mapping onto what the step runs with;
//! - [`output`]: a run's output folder, its lock and its files (PNG, probe CSVs, VTK and the
//!   ParaView series);
//! - [`checkpoint`]: the whole run state in one checksummed file.
//!
//! The run loop (`run/`) and the command line (`cli/`) that use them are the application and
//! stay apart.

pub mod case;
pub mod checkpoint;
pub mod output;
