//! What the benchmark reports say about the machine and the command that made them: wall times
//! mean little without the CPU, its cores and its load.

/// The CPU's model name from `/proc/cpuinfo` ("unknown CPU" where there is none).
pub(super) fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split(':').nth(1))
                .map(|m| m.trim().to_string())
        })
        .unwrap_or_else(|| "unknown CPU".into())
}

/// The cores this process may use (1 if unknown).
pub(super) fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The load average over 1, 5 and 15 minutes from `/proc/loadavg`, e.g. "1.02 0.87 0.55"
/// ("unknown" where there is none).
pub(super) fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|l| l.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

/// The command line as it was given, words joined by spaces.
pub(super) fn command_line() -> String {
    std::env::args().collect::<Vec<_>>().join(" ")
}
