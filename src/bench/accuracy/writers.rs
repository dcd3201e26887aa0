//! accuracy.csv, the wall-time-against-error figure per bed and accuracy.md.

use super::*;

pub(super) fn pct(v: f64) -> String {
    if v.is_nan() {
        "–".into()
    } else {
        format!("{:.1}", 100.0 * v)
    }
}

/// A status short enough for a table cell (the CSV has it whole).
pub(super) fn short_status(status: &str) -> String {
    let s: String = status.chars().take(90).collect();
    let s = s.replace('|', "/");
    if status.chars().count() > 90 {
        format!("{s}…")
    } else {
        s
    }
}

pub(super) fn csv(results: &[BedResult]) -> String {
    let mut s = String::from(
        "bed,run,varied,nx,ny,parcels,parcels_per_bed_cell,cell_size_m,dt_max_s,cfl_gas,cfl_parcel,cg_tolerance,stress,convection,backend,seed,status,wall_s,thread_cpu_s,simulated_s,wall_per_simulated_s,cost_per_simulated_s,steps,parcel_steps_per_s,err_solids_fraction,err_bubble_profile,err_pressure_drop,err_pressure_drop_std,err_bed_height,err_bubble_diameter,err_combined\n",
    );
    for b in results {
        for r in &b.rows {
            let st = &r.settings;
            let e = &r.errors;
            let _ = writeln!(
                s,
                "{},{},{},{},{},{},{:.2},{:.5},{:e},{},{},{:e},{},{},{},{},{},{:.2},{:.2},{:.4},{:.2},{:.2},{},{:.0},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5}",
                r.bed,
                r.run,
                r.varied,
                r.facts.nx,
                r.facts.ny,
                r.facts.parcels,
                r.facts.parcels_per_bed_cell,
                r.facts.cell_size,
                r.facts.dt_max,
                st.cfl_gas,
                st.cfl_parcel,
                st.cg_tolerance,
                st.stress,
                r.facts.convection,
                st.backend,
                st.seed,
                r.facts.status,
                r.facts.wall_time,
                r.facts.thread_cpu_time,
                r.facts.simulated_time,
                r.wall_per_simulated_second,
                r.cost_per_simulated_second,
                r.facts.steps,
                r.facts.parcel_steps_per_second,
                e.solids_fraction,
                e.bubble_profile,
                e.pressure_drop,
                e.pressure_drop_std,
                e.bed_height,
                e.bubble_diameter,
                e.combined
            );
        }
    }
    s
}

pub(super) fn plot(o: &AccuracyOptions, b: &BedResult) -> Result<PathBuf> {
    let file = o.out_dir.join(format!("accuracy_{}.png", b.bed));
    let mut series: Vec<Series> = Vec::new();
    let mut dims: Vec<&str> = Vec::new();
    for r in &b.rows {
        if r.varied != "reference" && !dims.contains(&r.varied.as_str()) {
            dims.push(&r.varied);
        }
    }
    for d in dims {
        series.push(Series {
            name: d.to_string(),
            points: b
                .rows
                .iter()
                .filter(|r| r.varied == d)
                .map(|r| (r.cost_per_simulated_second, 100.0 * r.errors.combined))
                .collect(),
            style: SeriesStyle::Points,
        });
    }
    series.push(Series {
        name: "Pareto front".into(),
        points: b
            .pareto
            .iter()
            .filter_map(|n| b.rows.iter().find(|r| &r.run == n))
            .map(|r| (r.cost_per_simulated_second, 100.0 * r.errors.combined))
            .collect(),
        style: SeriesStyle::Line,
    });
    // The references cost tens of times the rest: named in the title, not drawn, so the
    // settings users choose between are not squeezed against the axis.
    let xs: Vec<f64> = b
        .rows
        .iter()
        .filter(|r| r.varied != "reference")
        .map(|r| r.cost_per_simulated_second)
        .filter(|v| v.is_finite())
        .collect();
    let (lo, hi) = xs
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(l, h), &v| (l.min(v), h.max(v)));
    series.push(Series {
        name: format!("noise floor (seed 2 vs 1): {} %", pct(b.floor.combined)),
        points: vec![
            (lo, 100.0 * b.floor.combined),
            (hi, 100.0 * b.floor.combined),
        ],
        style: SeriesStyle::Line,
    });
    let reference = &b.rows[0];
    line_plot(
        &file,
        &LinePlot {
            title: format!(
                "{} bed: run time against error (reference: {:.0} s per s, error 0)",
                b.bed, reference.cost_per_simulated_second
            ),
            x_label: "compute s per simulated s (CPU runs: thread CPU time; GPU: wall)".into(),
            y_label: "combined error against the reference (%)".into(),
            series,
            x_range: None,
            y_range: None,
        },
    )?;
    Ok(file)
}

pub(super) fn markdown(o: &AccuracyOptions, results: &[BedResult], wall: f64) -> String {
    let mut md = String::from("# fluidbed bench accuracy: run time against error\n\n");
    // A time summed over every run that has it (a failed run has none).
    let total = |time: &dyn Fn(&RunFacts) -> f64| -> f64 {
        results
            .iter()
            .flat_map(|b| &b.rows)
            .map(|r| time(&r.facts))
            .filter(|v| v.is_finite())
            .sum()
    };
    let _ = writeln!(
        md,
        "Made by `{}` ({} runs; their own wall times add up to {:.0} s, their CPU-backend \
         thread CPU times to {:.0} s; this command took {:.0} s, finished runs reused). Every setting is varied alone around the \
         baseline (the shipped case with nx, ny × {} and the parcels × {:.4}, so the parcels per \
         cell are the case's); each run is compared with the bed's reference (grid × 1.5, parcels \
         per cell × 2, dt_max × 0.25, CG tolerance 1e-8, packing CG 1e-7, the second-order convection); a second reference with another seed gives the noise floor.\n",
        std::env::args()
            .enumerate()
            .map(|(k, a)| if k == 0 { "fluidbed".to_string() } else { a })
            .collect::<Vec<_>>()
            .join(" "),
        results.iter().map(|b| b.rows.len()).sum::<usize>(),
        total(&|f| f.wall_time),
        total(&|f| f.thread_cpu_time),
        wall,
        o.scale,
        o.scale * o.scale
    );
    md.push_str(
        "Errors (%): εp = RMSD of the time-averaged solids fraction after restriction to the \
         coarser grid, over the reference bed's mean εp; bubbles = RMSD of the lateral bubble-\
         probability profile at its height, in probability (0.05 = 5 % of the time; relative \
         to the profile's mean it would be ~100 % where bubbles are rare); Δp and σ(Δp) = the pressure drop's time mean and \
         standard deviation; H = the time-averaged bed height; d_b = the largest bubble's \
         diameter every 0.1 s (jet bed). Combined = the largest of εp, bubbles, Δp, H and d_b \
         (σ(Δp) is shown but not ranked: over the window its own sampling error is of the \
         floor's size). Other stress models are another physics: shown, not ranked. The cost \
         ranked on is compute seconds per simulated second: a CPU run's thread CPU time (its \
         one thread's compute, unmoved by other load on the machine; on an idle core it is \
         the wall time) and a GPU run's wall time (run alone, after the CPU runs); the wall \
         times are in the table and the CSV too.\n\n",
    );
    for b in results {
        let _ = writeln!(
            md,
            "## {} bed (`{}`, {} s simulated, {})\n",
            b.bed, b.case, b.end_time, b.averaging
        );
        let _ = writeln!(md, "![wall time against error](accuracy_{}.png)\n", b.bed);
        md.push_str("| run | varied | grid | parcels (per bed cell) | dt_max (s) | cost s / sim s | wall s / sim s | εp | bubbles | Δp | σ(Δp) | H | d_b | combined | status |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
        for r in &b.rows {
            let e = &r.errors;
            let front = if b.pareto.contains(&r.run) {
                " ★"
            } else {
                ""
            };
            let _ = writeln!(
                md,
                "| {}{front} | {} | {} × {} | {} ({:.0}) | {:.1e} | {:.1} | {:.1} | {} | {} | {} | {} | {} | {} | {} | {} |",
                r.run,
                r.varied,
                r.facts.nx,
                r.facts.ny,
                r.facts.parcels,
                r.facts.parcels_per_bed_cell,
                r.facts.dt_max,
                r.cost_per_simulated_second,
                r.wall_per_simulated_second,
                pct(e.solids_fraction),
                pct(e.bubble_profile),
                pct(e.pressure_drop),
                pct(e.pressure_drop_std),
                pct(e.bed_height),
                pct(e.bubble_diameter),
                pct(e.combined),
                short_status(&r.facts.status)
            );
        }
        let f = &b.floor;
        let _ = writeln!(
            md,
            "\nNoise floor (reference_seed2 against reference): εp {} %, bubbles {} %, Δp {} %, \
             σ(Δp) {} %, H {} %, d_b {} %, combined {} %. ★ marks the Pareto front.\n",
            pct(f.solids_fraction),
            pct(f.bubble_profile),
            pct(f.pressure_drop),
            pct(f.pressure_drop_std),
            pct(f.bed_height),
            pct(f.bubble_diameter),
            pct(f.combined)
        );
        if let Some(q) = &b.quarter_step {
            let _ = writeln!(
                md,
                "The baseline against `dt_0.25` (a quarter of its dt_max, as the reference): εp {} %, \
                 bubbles {} %, Δp {} %, σ(Δp) {} %, H {} %, d_b {} %, combined {} % (floor {} %).\n",
                pct(q.solids_fraction),
                pct(q.bubble_profile),
                pct(q.pressure_drop),
                pct(q.pressure_drop_std),
                pct(q.bed_height),
                pct(q.bubble_diameter),
                pct(q.combined),
                pct(b.floor.combined)
            );
        }
        let reference = &b.rows[0];
        for (target, pick) in [(10.0, &b.within_10), (3.0, &b.within_3)] {
            let floor_note = if 100.0 * b.floor.combined > target {
                format!(
                    " (below the noise floor of {} %: the sweep cannot tell errors this small; \
                     average longer)",
                    pct(b.floor.combined)
                )
            } else {
                String::new()
            };
            match pick
                .as_ref()
                .and_then(|n| b.rows.iter().find(|r| &r.run == n))
            {
                Some(r) => {
                    let _ = writeln!(
                        md,
                        "- **{target:.0} % target:** `{}` ({} varied; {} × {} cells, {} parcels, \
                         dt_max {:.1e} s, CG {:.0e}, {}, {}): {:.1} compute s per simulated s, \
                         combined error {} %; the reference takes {:.1} ({:.1}× as long){floor_note}.",
                        r.run,
                        r.varied,
                        r.facts.nx,
                        r.facts.ny,
                        r.facts.parcels,
                        r.facts.dt_max,
                        r.settings.cg_tolerance,
                        r.settings.stress,
                        r.settings.backend,
                        r.cost_per_simulated_second,
                        pct(r.errors.combined),
                        reference.cost_per_simulated_second,
                        reference.cost_per_simulated_second / r.cost_per_simulated_second
                    );
                }
                None => {
                    let _ = writeln!(
                        md,
                        "- **{target:.0} % target:** no run of the sweep is within it{floor_note}."
                    );
                }
            }
        }
        md.push('\n');
    }
    md
}
