//! The `fluidbed` binary: the command line is [`fluidbed::cli`]; this file holds what belongs to
//! the process: its environment, its signal handler and its exit status.

use clap::Parser;
use fluidbed::cli::Cli;
use fluidbed::io::case::one_line;
use std::process::ExitCode;

fn main() -> ExitCode {
    // Mesa's Vulkan device-select layer connects to the display server to rank GPUs and, on a
    // headless machine, prints "XDG_RUNTIME_DIR is invalid" to stderr, breaking the one-line
    // error contract. fluidbed ranks adapters itself (gpu::device), so the layer adds nothing:
    // switch it off unless the user set the variable. Set before any thread exists.
    if std::env::var_os("NODEVICE_SELECT").is_none() {
        std::env::set_var("NODEVICE_SELECT", "1");
    }
    // clap prints --help and usage errors itself; a closed stdout must not panic there either.
    let cli = Cli::try_parse().unwrap_or_else(|e| {
        let _ = e.print();
        std::process::exit(e.exit_code());
    });
    // SIGINT (Ctrl-C), SIGTERM (what Slurm, systemd and `timeout` send) and SIGHUP (a closed
    // terminal), through ctrlc's `termination` feature: the first asks a run to finish its step,
    // write its checkpoint and end "interrupted"; a second ends the process at once, its runs'
    // summary.json saying "killed". A command with no run loop under way ends at the first.
    let _ = ctrlc::set_handler(|| {
        static PRESSED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);
        if PRESSED.swap(true, std::sync::atomic::Ordering::SeqCst) {
            fluidbed::run::kill_now(130);
        }
        if !fluidbed::run::run_loop_active() {
            fluidbed::run::kill_now(130);
        }
        eprintln!(
            "stopping at the next step: writing the checkpoint (a second Ctrl-C or signal quits at once)"
        );
        fluidbed::run::request_stop();
    });
    match cli.run() {
        Ok(code) => code,
        Err(reason) => {
            // Reasons are meant to be one line already; collapse anyway so scripts can rely on it.
            eprintln!("error: {}", one_line(&reason.to_string()));
            ExitCode::from(1)
        }
    }
}
