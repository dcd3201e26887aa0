//! What the run summaries and benchmark reports say about the machine and the command that made
//! them: wall times mean little without the CPU, its cores and its load.

/// The CPU's model name from `/proc/cpuinfo` ("unknown CPU" where there is none).
pub fn cpu_model() -> String {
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
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The load average over 1, 5 and 15 minutes from `/proc/loadavg`, e.g. "1.02 0.87 0.55"
/// ("unknown" where there is none).
pub fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|l| l.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

/// The command line as it was given, words joined by spaces.
pub fn command_line() -> String {
    std::env::args().collect::<Vec<_>>().join(" ")
}

/// The machine as a run's summary.json records it: the CPU model and the cores this process may
/// use (a GPU run's adapter is the summary's "adapter").
pub fn summary() -> serde_json::Value {
    serde_json::json!({ "cpu": cpu_model(), "cores": cores() })
}

/// One line naming a recorded machine, e.g. "AMD EPYC 7B13, 2 cores" ("not recorded" for a
/// summary written before runs named their machine).
pub fn describe(machine: &serde_json::Value) -> String {
    match (machine["cpu"].as_str(), machine["cores"].as_u64()) {
        (Some(cpu), Some(cores)) => format!("{cpu}, {cores} cores"),
        _ => "not recorded".into(),
    }
}
