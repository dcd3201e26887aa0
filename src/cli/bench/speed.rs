//! The speed benchmarks' commands: `bench throughput` (with its traffic table), `bench
//! bandwidth` and `bench timestep`.

use super::{BenchArgs, BenchOutput};
use crate::backend::Skips;
use crate::io::case::load_case;
use crate::run::machine;
use crate::run::BackendChoice;
use crate::{Error, Result};
use clap::Args;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Args)]
#[command(
    after_help = "Example (docs/benchmarks.md, issue 12: explicit packing against the shipped implicit one):\n  \
    fluidbed bench timestep --variant before=numerics.packing=explicit,model.free_path_limit=false --variant after --warmup-time 0.25 --time 0.1 --rounds 5"
)]
pub(in crate::cli) struct TimestepArgs {
    /// The case.
    #[arg(default_value = "cases/hernandez_bubbling.toml")]
    case: PathBuf,
    /// Override a case value for every variant (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// A variant: NAME, or NAME=KEY=VALUE[,KEY=VALUE...] (repeatable; default: the case as it is).
    #[arg(long = "variant", value_name = "NAME[=KEY=VALUE,...]")]
    variants: Vec<String>,
    /// Start every run from this checkpoint (`checkpoint.bin` of a run of the case's grid and
    /// parcels: the developed bed) instead of the seeded bed; --warmup-time and --time count
    /// from its time.
    #[arg(long, value_name = "CHECKPOINT")]
    from: Option<PathBuf>,
    /// Simulated time every run reaches untimed first (s).
    #[arg(
        long,
        default_value_t = 0.3,
        value_name = "SECONDS",
        allow_negative_numbers = true
    )]
    warmup_time: f64,
    /// Simulated time of the timed window (s).
    #[arg(
        long,
        default_value_t = 0.1,
        value_name = "SECONDS",
        allow_negative_numbers = true
    )]
    time: f64,
    /// The window is taken in this many rounds alternating between the runs.
    #[arg(long, default_value_t = 5)]
    rounds: usize,
    #[command(flatten)]
    out: BenchOutput,
}

pub(in crate::cli) fn throughput(args: BenchArgs) -> Result<ExitCode> {
    use crate::backend::Backend;
    use crate::bench::throughput::{report_tables, throughput_interleaved, Timer};
    let case = load_case(&args.case, &args.set)?;
    if args.steps == 0 {
        return Err(Error::Input("--steps must be at least 1".into()));
    }
    args.out.check_report()?;
    let params = crate::params::Params::from_case(&case, &crate::solver::case_grid(&case));
    outln!(
        "case {} ({} parcels, {} x {} cells), {} warm-up + {} timed (in {} alternating rounds) + {} profiled steps",
        case.name,
        case.bed.parcels,
        case.domain.nx,
        case.domain.ny,
        args.warmup,
        args.steps,
        args.rounds.clamp(1, args.steps),
        args.steps
    );
    let mut timers: Vec<(Timer<Box<dyn Backend>>, &'static str)> = Vec::new();
    let mut gpu_buffers = None;
    // Skipping settings to time: the default, --no-skip, or the default and one skip (or all)
    // off side by side.
    let without = match args.skip_both.as_deref() {
        Some("all") => Some(Skips::NONE),
        Some(name) => Some(Skips::all_but(name).expect("clap checks the name")),
        None => None,
    };
    let skips: Vec<Skips> = match (without, args.no_skip) {
        (Some(off), _) => vec![Skips::ALL, off],
        (None, true) => vec![Skips::NONE],
        (None, false) => vec![Skips::ALL],
    };
    let skip_name = args.skip_both.clone();
    let mut add = |mut backend: Box<dyn Backend>, skips: Skips, source| -> Result<()> {
        backend.set_skips(skips);
        let mut timer = Timer::new(&case, backend, args.warmup, args.shuffle)?;
        if let Some(name) = &skip_name {
            let base = timer.name().to_string();
            timer.rename(match (skips == Skips::ALL, name.as_str()) {
                (true, _) => format!("{base}, skipping"),
                (false, "all") => format!("{base}, no skip"),
                (false, name) => format!("{base}, no {name} skip"),
            });
        }
        timers.push((timer, source));
        Ok(())
    };
    if args.out.backend.times(BackendChoice::Gpu) {
        for &skip in &skips {
            let ctx =
                crate::gpu::gpu_context().map_err(|e| Error::Gpu(format!("GPU backend: {e}")))?;
            // On lavapipe the timestamps miss part of some passes' work (docs/benchmarks.md).
            let source = if ctx.adapter_info.device_type == wgpu::DeviceType::Cpu {
                "GPU timestamp queries; on this CPU adapter they miss part of some passes' work, \
                 which falls in the host row: `fluidbed bench kernel` times one kernel"
            } else {
                "GPU timestamp queries"
            };
            let gpu = crate::gpu::GpuBackend::new(ctx, &params)?;
            gpu_buffers = Some(gpu.buffers.total_bytes);
            add(Box::new(gpu), skip, source)?;
        }
    }
    if args.out.backend.times(BackendChoice::Cpu) {
        for &skip in &skips {
            add(
                Box::new(crate::cpu::CpuBackend::new(params)),
                skip,
                "host timers",
            )?;
        }
    }
    let results = throughput_interleaved(timers, args.steps, args.rounds)?;
    let mut tables = report_tables(&results);
    if results.iter().any(|t| !t.pass_traffic.is_empty()) {
        // After the timed steps, so the copies load none of them.
        let ctx = crate::gpu::gpu_context().map_err(|e| Error::Gpu(format!("GPU backend: {e}")))?;
        let device = crate::bench::bandwidth::device_copy(&ctx, 10, 5).map_err(Error::Gpu)?;
        let host = crate::bench::bandwidth::host_copy(1, 5);
        let cores = machine::cores();
        let machine = crate::bench::bandwidth::host_copy(cores, 5);
        tables.push_str(&crate::bench::throughput::traffic_table(
            &results,
            device,
            &format!("a streaming copy on {}", ctx.adapter_info.name),
        ));
        tables.push_str(&format!(
            "\nhost memory, a streaming copy: {:.1} GB/s on one thread (the CPU backend's), {:.1} GB/s on {cores}\n",
            host / 1e9,
            machine / 1e9
        ));
    }
    if let Some(bytes) = gpu_buffers {
        tables.push_str(&format!(
            "\nGPU state buffers: {:.1} MiB\n",
            bytes as f64 / (1 << 20) as f64
        ));
    }
    if let Some(bytes) = crate::bench::throughput::peak_resident_bytes() {
        tables.push_str(&format!(
            "\npeak resident memory of the benchmark process: {:.0} MiB\n",
            bytes as f64 / (1 << 20) as f64
        ));
    }
    out!("{tables}");
    if let Some(path) = &args.out.report {
        let cpu_model = machine::cpu_model();
        let cores = machine::cores();
        let doc = format!(
            "# fluidbed bench throughput\n\n- case: `{}` ({} parcels, {} × {} cells, stress model {})\n- machine: {cpu_model}, {cores} cores available\n- command: `{}`\n- {} warm-up steps, then {} timed steps (medians; taken in {} rounds alternating between the backends, so both see the same machine load), then {} profiled steps for the split{}{}\n\n{tables}",
            args.case.display(),
            case.bed.parcels,
            case.domain.nx,
            case.domain.ny,
            case.model.stress.as_str(),
            machine::command_line(),
            args.warmup,
            args.steps,
            args.rounds.clamp(1, args.steps),
            args.steps,
            if args.shuffle { "; parcels shuffled at the start" } else { "" },
            match (args.skip_both.as_deref(), args.no_skip) {
                (Some("all"), _) => "; each backend with and without skipping (--skip-both)".into(),
                (Some(name), _) =>
                    format!("; each backend with every skip and without the {name} skip (--skip-both {name})"),
                (None, true) => "; no work skipped (--no-skip)".to_string(),
                _ => String::new(),
            },
        );
        crate::io::output::write_atomic(path, doc.as_bytes())?;
        outln!("written to {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}

pub(in crate::cli) fn bandwidth() -> Result<ExitCode> {
    use crate::bench::bandwidth::{device_copy, host_copy};
    let cores = machine::cores();
    outln!("host, one thread: {:.1} GB/s", host_copy(1, 5) / 1e9);
    outln!(
        "host, {} threads: {:.1} GB/s",
        cores,
        host_copy(cores, 5) / 1e9
    );
    let ctx = crate::gpu::gpu_context().map_err(|e| Error::Gpu(format!("GPU backend: {e}")))?;
    let device = device_copy(&ctx, 10, 5).map_err(Error::Gpu)?;
    outln!("{}: {:.1} GB/s", ctx.adapter_info.name, device / 1e9);
    Ok(ExitCode::SUCCESS)
}

pub(in crate::cli) fn timestep(args: TimestepArgs) -> Result<ExitCode> {
    use crate::bench::timestep::{timestep_bench, timestep_table, TimestepBench, Variant};
    for (flag, v) in [("--warmup-time", args.warmup_time), ("--time", args.time)] {
        if !(v.is_finite() && v >= 0.0) || (flag == "--time" && v == 0.0) {
            return Err(Error::Input(format!(
                "{flag} = {v}: must be a positive number"
            )));
        }
    }
    args.out.check_report()?;
    let variants = if args.variants.is_empty() {
        vec![Variant::parse("case")?]
    } else {
        args.variants
            .iter()
            .map(|v| Variant::parse(v))
            .collect::<Result<Vec<_>>>()?
    };
    // GPU first, as `bench throughput`.
    let backends: Vec<&str> = [(BackendChoice::Gpu, "gpu"), (BackendChoice::Cpu, "cpu")]
        .into_iter()
        .filter(|&(backend, _)| args.out.backend.times(backend))
        .map(|(_, name)| name)
        .collect();
    let make =
        |b: &str, params: &crate::params::Params| -> Result<Box<dyn crate::backend::Backend>> {
            Ok(if b == "gpu" {
                let ctx = crate::gpu::gpu_context()
                    .map_err(|e| Error::Gpu(format!("GPU backend: {e}")))?;
                Box::new(crate::gpu::GpuBackend::new(ctx, params)?)
            } else {
                Box::new(crate::cpu::CpuBackend::new(*params))
            })
        };
    let from = args
        .from
        .as_deref()
        .map(crate::io::checkpoint::Checkpoint::read)
        .transpose()?;
    let bench = TimestepBench {
        case: &args.case,
        from: from.as_ref(),
        sets: &args.set,
        variants: &variants,
        backends: &backends,
        warmup_time: args.warmup_time,
        time: args.time,
        rounds: args.rounds,
    };
    let results = timestep_bench(&bench, &make, &|line| eprintln!("{line}"))?;
    let table = timestep_table(&results);
    out!("{table}");
    if let Some(path) = &args.out.report {
        let doc = format!(
            "# fluidbed bench timestep\n\n- case: `{}`\n- command: `{}`\n- every run from {}, untimed for {} s, then {} s timed in {} rounds alternating between the runs\n\n{table}",
            args.case.display(),
            machine::command_line(),
            match (&args.from, &from) {
                (Some(path), Some(c)) =>
                    format!("the checkpoint `{}` (t = {} s)", path.display(), c.header.solver.time),
                _ => "the seeded bed".to_string(),
            },
            args.warmup_time,
            args.time,
            args.rounds.max(1),
        );
        crate::io::output::write_atomic(path, doc.as_bytes())?;
        outln!("written to {}", path.display());
    }
    Ok(ExitCode::SUCCESS)
}
