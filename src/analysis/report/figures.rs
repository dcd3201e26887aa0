//! The report's equivalents of the paper's Fig. 1–6 and Table 2.

use super::*;

/// Fig. 1 equivalent: the solids mass the grid holds right after seeding against the parcel
/// count (Σ εp V ρp over the cells, against the bed mass the case asks for).
pub(super) fn figure_1(o: &ReportOptions, md: &mut String) -> Result<()> {
    let mut rows = Vec::new();
    for n in [1_000usize, 5_000, 20_000, 50_000, 100_000, 250_000] {
        let case = o
            .cases
            .load(Bed::Bubbling.case_file(), &[format!("bed.parcels={n}")])?;
        let g = crate::solver::case_grid(&case);
        let params = crate::params::Params::from_case(&case, &g);
        let mut solver = crate::solver::Solver::new(
            &case,
            crate::cpu::CpuBackend::new(params),
            &crate::init::seed_parcels(&case),
        )?;
        let mut parcels = crate::state::Parcels::default();
        let mut fields = crate::state::Fields::new(&g);
        solver.download(&mut parcels, &mut fields)?;
        let grid_mass: f64 = fields
            .solids_fraction
            .iter()
            .map(|&e| e as f64 * g.cell_volume() as f64 * case.particles.density)
            .sum();
        let peak = fields.solids_fraction.iter().fold(0.0f32, |m, &e| m.max(e));
        rows.push((n, grid_mass, case.bed_mass(), peak));
    }
    line_plot(
        &fig(o, "fig1_mass_vs_parcels.png"),
        &LinePlot {
            title: "Bed mass on the grid after seeding (0.3 m static bed)".into(),
            x_label: "parcels".into(),
            y_label: "solids mass (kg)".into(),
            series: vec![
                Series {
                    name: "grid sum of eps_p V rho_p".into(),
                    points: rows.iter().map(|r| (r.0 as f64, r.1)).collect(),
                    style: SeriesStyle::LineAndPoints,
                },
                Series {
                    name: "bed mass of the case".into(),
                    points: rows.iter().map(|r| (r.0 as f64, r.2)).collect(),
                    style: SeriesStyle::Line,
                },
            ],
            x_range: None,
            y_range: Some((0.0, 1.2 * rows[0].2)),
        },
    )?;
    md.push_str("## Fig. 1 — bed mass against the parcel count\n\n");
    md.push_str("fluidbed gives each parcel the real-particle count that makes the bed's mass right for any parcel count, so the mass on the grid does not depend on it. What the count decides is how evenly the bed is represented: with a few parcels per cell single cells overpack (the peak cell εp below), which is why the paper needed at least 250 000 parcels to reach 0.6 everywhere. The grid sum after seeding on the full 90 × 140 grid:\n\n");
    md.push_str("![Fig. 1](figures/fig1_mass_vs_parcels.png)\n\n| parcels | grid mass (kg) | case bed mass (kg) | peak cell εp |\n|---|---|---|---|\n");
    for (n, m, want, peak) in &rows {
        md.push_str(&format!("| {n} | {m:.5} | {want:.5} | {peak:.3} |\n"));
    }
    md.push('\n');
    Ok(())
}

/// One map panel per run: its cell field on its grid, scaled 0..`vmax(run)`.
pub(super) fn run_maps<'a>(
    fields: &'a [(&RunData, Vec<f32>)],
    label: &str,
    vmax: impl Fn(&RunData) -> f64,
) -> Vec<FieldMap<'a>> {
    fields
        .iter()
        .map(|(r, v)| {
            let g = r.grid();
            FieldMap {
                title: r.combo.label(),
                nx: g.nx,
                ny: g.ny,
                dx: g.dx as f64,
                dy: g.dy as f64,
                values: v,
                vmin: 0.0,
                vmax: vmax(r),
                colour_bar_label: label.into(),
            }
        })
        .collect()
}

/// Panels of one bed's snapshots at `time` for every run.
pub(super) fn snapshot_panels(
    o: &ReportOptions,
    runs: &[&RunData],
    time: f64,
    file: &str,
) -> Result<f64> {
    let mut fields = Vec::new();
    let mut shown = time;
    for r in runs {
        let (t, v) = r.snapshot(time)?;
        shown = t;
        fields.push((*r, v));
    }
    let maps = run_maps(&fields, "solids fraction", |r| {
        r.case.particles.packing_limit
    });
    field_maps(&fig(o, file), &maps, 3)?;
    Ok(shown)
}

/// Bubble-count and diameter series of one run: (time, count), (time, largest diameter).
pub(super) type BubbleSeries = (Vec<(f64, f64)>, Vec<(f64, f64)>);

/// The series' times count from the jet's opening (`gas.jet_start_time`), the experiment's t = 0.
pub(super) fn bubble_series(r: &RunData) -> Result<BubbleSeries> {
    let t = Table::read(&r.dir.join("statistics/bubble_counts.csv"))?;
    let opened = r.case.gas.jet_start_time;
    let time: Vec<f64> = t.column("time")?.iter().map(|t| t - opened).collect();
    let count = t.column("bubbles")?;
    let largest = t.column("largest_diameter")?;
    Ok((
        time.iter().copied().zip(count).collect(),
        time.iter().copied().zip(largest).collect(),
    ))
}

/// Fig. 2: the single bubble per model, and its tracked size and the void count in time, all
/// timed from the jet's opening.
pub(super) fn figure_2(o: &ReportOptions, runs: &[&RunData], md: &mut String) -> Result<()> {
    let after = 0.4f64.min(o.jet_end_time);
    let opened = runs.first().map_or(0.0, |r| r.case.gas.jet_start_time);
    let shown = snapshot_panels(o, runs, opened + after, "fig2_single_bubble.png")? - opened;
    let mut count = Vec::new();
    let mut size = Vec::new();
    for r in runs {
        let (c, d) = bubble_series(r)?;
        count.push(Series {
            name: r.combo.label(),
            points: c,
            style: SeriesStyle::Line,
        });
        size.push(Series {
            name: r.combo.label(),
            points: d.into_iter().map(|(t, d)| (t, 1e3 * d)).collect(),
            style: SeriesStyle::Line,
        });
    }
    line_plot(
        &fig(o, "fig2_bubble_diameter.png"),
        &LinePlot {
            title: "Largest bubble, jet bed".into(),
            x_label: "time after the jet opened (s)".into(),
            y_label: "equivalent diameter (mm)".into(),
            series: size,
            x_range: None,
            y_range: None,
        },
    )?;
    line_plot(
        &fig(o, "fig2_void_count.png"),
        &LinePlot {
            title: "Bubbles (voids below the threshold, freeboard excluded), jet bed".into(),
            x_label: "time after the jet opened (s)".into(),
            y_label: "bubbles".into(),
            series: count,
            x_range: None,
            y_range: None,
        },
    )?;
    md.push_str(&format!(
        "## Fig. 2 — the single bubble (jet bed) {shown:.2} s after the jet opened\n\nThe bed is fluidized by the background flow first; the jet opens at t = {opened:.2} s of the run (`gas.jet_start_time`), and every time here counts from then.\n\n![Fig. 2](figures/fig2_single_bubble.png)\n\n\
         The tracked bubbles (`statistics/bubble_counts.csv` of each run; a bubble is a 4-connected void below the sample's threshold of at least {} cells and {:.0} mm equivalent diameter, the void joined to the freeboard left out):\n\n\
         ![largest bubble](figures/fig2_bubble_diameter.png)\n![bubble count](figures/fig2_void_count.png)\n\n",
        runs.first().map_or(0, |r| r.case.statistics.min_bubble_cells),
        1e3 * runs.first().map_or(0.0, |r| r.case.statistics.min_bubble_diameter),
    ));
    md.push_str("| run | largest bubble at the snapshot (mm) | its interior εp | bubbles at the snapshot | most bubbles at once |\n|---|---|---|---|---|\n");
    for r in runs {
        let (c, d) = bubble_series(r)?;
        let t = Table::read(&r.dir.join("statistics/bubble_counts.csv"))?;
        let interior: Vec<(f64, f64)> = d
            .iter()
            .map(|p| p.0)
            .zip(t.column("largest_interior_solids_fraction")?)
            .collect();
        let at = |s: &[(f64, f64)]| {
            s.iter()
                .min_by(|a, b| (a.0 - shown).abs().total_cmp(&(b.0 - shown).abs()))
                .map_or(f64::NAN, |p| p.1)
        };
        let most = c.iter().fold(0.0f64, |m, p| m.max(p.1));
        let inside = match at(&interior) {
            v if v.is_finite() => format!("{v:.3}"),
            _ => "– (no interior)".into(),
        };
        md.push_str(&format!(
            "| {} | {:.1} | {inside} | {:.0} | {most:.0} |\n",
            r.combo.label(),
            1e3 * at(&d),
            at(&c)
        ));
    }
    md.push('\n');
    Ok(())
}

/// Lateral bubble-probability profile of a bubbling run at 0.25 m.
pub(super) fn lateral_profile(r: &RunData) -> Result<Profile> {
    Profile::read_csv(
        &r.dir.join("probes/lateral_0.25m_profile.csv"),
        Some("x"),
        ValueColumn::Named("bubble_probability"),
    )
}

/// Figs. 3–5 and Table 2 for the bubbling bed.
pub(super) fn bubbling_figures(
    o: &ReportOptions,
    runs: &[&RunData],
    md: &mut String,
) -> Result<()> {
    let t3 = 1.0f64.min(o.bubbling_end_time);
    let shown = snapshot_panels(o, runs, t3, "fig3_bubbling_snapshots.png")?;
    md.push_str(&format!(
        "## Fig. 3 — bubbling bed at t = {shown:.2} s\n\n![Fig. 3](figures/fig3_bubbling_snapshots.png)\n\n"
    ));
    // Fig. 4
    let mut series = Vec::new();
    for r in runs {
        let p = lateral_profile(r)?;
        series.push(Series {
            name: r.combo.label(),
            points: p.points().to_vec(),
            style: SeriesStyle::Line,
        });
    }
    let reference = match &o.reference {
        Some(path) => Some(Profile::read_csv(path, None, ValueColumn::Default)?),
        None => None,
    };
    if let Some(m) = &reference {
        series.push(Series {
            name: format!("measured ({})", m.source),
            points: m.points().to_vec(),
            style: SeriesStyle::Points,
        });
    }
    line_plot(
        &fig(o, "fig4_lateral_bubble_probability.png"),
        &LinePlot {
            title: "Bubble probability 0.25 m above the distributor".into(),
            x_label: "x (m)".into(),
            y_label: "bubble probability".into(),
            series,
            x_range: None,
            y_range: Some((0.0, 1.0)),
        },
    )?;
    let (first, last) = (
        runs[0].statistic("first_sample"),
        runs[0].statistic("last_sample"),
    );
    md.push_str(&format!(
        "## Fig. 4 — lateral bubble probability at 0.25 m\n\nAveraged over {} samples from {first:.2} to {last:.2} s (`probes/lateral_0.25m_profile.csv`).\n\n![Fig. 4](figures/fig4_lateral_bubble_probability.png)\n\n",
        runs[0].statistic("samples")
    ));
    // Fig. 5
    let mut prob = Vec::new();
    let mut eps = Vec::new();
    for r in runs {
        let a = r.averages()?;
        let to32 = |v: Vec<f64>| v.into_iter().map(|x| x as f32).collect::<Vec<f32>>();
        prob.push((*r, to32(a.column("bubble_probability")?)));
        eps.push((*r, to32(a.column("solids_fraction")?)));
    }
    for (list, file, label, vmax) in [
        (
            &prob,
            "fig5_bubble_probability.png",
            "bubble probability",
            None,
        ),
        (
            &eps,
            "fig5_mean_solids_fraction.png",
            "mean solids fraction",
            Some(()),
        ),
    ] {
        let maps = run_maps(list, label, |r| {
            if vmax.is_some() {
                r.case.particles.packing_limit
            } else {
                1.0
            }
        });
        field_maps(&fig(o, file), &maps, 3)?;
    }
    md.push_str("## Fig. 5 — bubble probability and time-averaged solids fraction\n\nThe bubble probability counts the cells of the bubbles the detection counts (as Fig. 2 and `statistics/bubbles.csv`): the freeboard and voids below the minimum size are not bubbles.\n\n![bubble probability](figures/fig5_bubble_probability.png)\n\n![mean solids fraction](figures/fig5_mean_solids_fraction.png)\n\n");
    // Table 2
    let (reference, source) = match reference {
        Some(m) => {
            let s = m.source.clone();
            (m, s)
        }
        None => {
            let r = runs
                .iter()
                .find(|r| r.combo.model == StressModel::KtgfStress && r.combo.restitution > 0.95)
                .ok_or_else(|| {
                    Error::Input("no ktgf-stress, e = 0.99 run for the reference".into())
                })?;
            (lateral_profile(r)?, format!("the {} run", r.combo.label()))
        }
    };
    md.push_str(&format!(
        "## Table 2 — lateral bubble probability at 0.25 m against {source}\n\nRMSD = √(Σ(Y − X)²/N), CV = RMSD / √(ΣX²/N) (eq. 16–17), each run's profile interpolated onto the reference points (`fluidbed compare` computes the same).\n\n| run | RMSD | CV (%) | points |\n|---|---|---|---|\n"
    ));
    if reference.points().iter().all(|p| p.1 == 0.0) {
        md.push_str("| (none: the reference has no bubble at 0.25 m in the averaging window, so CV is undefined) | | | |\n\n");
        return Ok(());
    }
    for r in runs {
        let c = compare_profiles(&lateral_profile(r)?, &reference)?;
        md.push_str(&format!(
            "| {} | {:.4} | {:.1} | {} |\n",
            r.combo.label(),
            c.rmsd,
            100.0 * c.cv,
            c.points_used
        ));
    }
    md.push('\n');
    Ok(())
}

/// Fig. 6: the solids fraction inside bubbles against the restitution coefficient.
pub(super) fn figure_6(o: &ReportOptions, runs: &[RunData], md: &mut String) -> Result<()> {
    let mut series = Vec::new();
    md.push_str("## Fig. 6 — solids fraction inside bubbles against the restitution coefficient\n\nThe mean εp over the bubbles' interior cells, averaged over the samples (`interior_solids_fraction_in_bubbles` in summary.json): a bubble's region is its void and the solids it encloses, its interior that region without its rim (the cells with a face on the emulsion outside), so the measure is bounded by εmax, not by the threshold. In brackets the mean over the void cells (`solids_fraction_in_bubbles`), which every void cell keeps below the threshold (≈ 0.3).\n\n| bed | model | e = 0.90 | e = 0.99 |\n|---|---|---|---|\n");
    for bed in [Bed::Jet, Bed::Bubbling] {
        for model in MODELS {
            let points: Vec<(f64, f64)> = runs
                .iter()
                .filter(|r| r.combo.bed == bed && r.combo.model == model)
                .map(|r| {
                    (
                        r.combo.restitution,
                        r.statistic("interior_solids_fraction_in_bubbles"),
                    )
                })
                .collect();
            let void_means: Vec<f64> = runs
                .iter()
                .filter(|r| r.combo.bed == bed && r.combo.model == model)
                .map(|r| r.statistic("solids_fraction_in_bubbles"))
                .collect();
            let cell = |k: usize| match (points.get(k), void_means.get(k)) {
                (Some((_, v)), Some(w)) if v.is_finite() => format!("{v:.3} ({w:.3})"),
                (_, Some(w)) if w.is_finite() => format!("– (no interior; {w:.3})"),
                _ => "– (no bubble)".into(),
            };
            md.push_str(&format!(
                "| {} | {} | {} | {} |\n",
                bed.label(),
                model.as_str(),
                cell(0),
                cell(1)
            ));
            series.push(Series {
                name: format!("{}, {}", bed.label(), model.as_str()),
                points,
                style: SeriesStyle::LineAndPoints,
            });
        }
    }
    line_plot(
        &fig(o, "fig6_solids_in_bubbles.png"),
        &LinePlot {
            title: "Solids fraction inside bubbles".into(),
            x_label: "restitution coefficient".into(),
            y_label: "mean solids fraction in bubble interiors".into(),
            series,
            x_range: Some((0.88, 1.0)),
            y_range: None,
        },
    )?;
    md.push_str("\n![Fig. 6](figures/fig6_solids_in_bubbles.png)\n\n");
    Ok(())
}
