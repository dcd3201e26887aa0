//! The report's "Which stress carries the solids" section (issue 27): each run's
//! `statistics/stress_budget.csv` as a grouped bar chart per bed and a table.

use super::*;
use crate::analysis::plot::{bar_chart_log, BarChart, BarGroup};
use crate::analysis::stress_budget::{read_stress_budget, TERMS};

/// Legend names of the terms, in [`TERMS`] order.
const TERM_LABELS: [&str; 6] = [
    "solid pressure -grad p_p",
    "viscous div(sigma)",
    "explicit limiter",
    "packing correction u_c/dt",
    "packing projection w/dt",
    "gas pressure -grad p / rho_p",
];

/// The table's column heads, in [`TERMS`] order.
const TERM_HEADS: [&str; 6] = [
    "∇p_p",
    "viscous",
    "limiter",
    "packing u_c/Δt",
    "projection w/Δt",
    "gas ∇p/ρp",
];

/// The table's head row: the run, then one column per term of [`TERMS`].
fn table_head() -> String {
    format!(
        "| run | {} |\n|---|{}\n",
        TERM_HEADS.join(" | "),
        "---|".repeat(TERM_HEADS.len())
    )
}

/// (mean, p90, net mean) of every term of a run, in [`TERMS`] order; `None` without the file
/// (a run with no statistics sample, or one written before the budget existed).
fn run_budget(r: &RunData) -> Result<Option<Vec<(f64, f64, f64)>>> {
    let path = r.dir.join("statistics/stress_budget.csv");
    if !path.exists() {
        return Ok(None);
    }
    let rows = read_stress_budget(&path)?;
    let terms = TERMS
        .iter()
        .map(|t| {
            rows.iter()
                .find(|row| row.0 == *t)
                .map_or((f64::NAN, f64::NAN, f64::NAN), |row| (row.1, row.2, row.3))
        })
        .collect();
    Ok(Some(terms))
}

/// The section, after the last figure: one chart per bed and the table of means.
pub(super) fn stress_budget_section(
    o: &ReportOptions,
    runs: &[RunData],
    md: &mut String,
) -> Result<()> {
    md.push_str("## Which stress carries the solids\n\n");
    md.push_str(&format!(
        "The time-averaged magnitude of each term's acceleration on the solids (m/s², per unit solids mass) over the bed's cells (εp above {:.2} εmax, {}), at every statistics sample (`statistics/stress_budget.csv` of each run). \
         With implicit packing the limiter (the MP-PIC τ for `mppic`) acts through the packing correction, counted as u_c/Δt. Bars: the mean; black marks: the 90th percentile; grey line: g = 9.81 m/s²; \"0\": zero, a term the model lacks or one that never acted at a sample. \
         In the tables each mean is followed by its net part in parentheses, the magnitude of the cell's face-averaged vector: what does not cancel across a cell (a term far above its net part mostly kicks back and forth).\n\n",
        crate::analysis::stress_budget::BED_SHARE_OF_PACKING_LIMIT,
        "a cell's magnitude the RMS over its four faces"
    ));
    for bed in [Bed::Jet, Bed::Bubbling] {
        let mut groups = Vec::new();
        let mut table = String::new();
        for r in runs.iter().filter(|r| r.combo.bed == bed) {
            match run_budget(r)? {
                Some(terms) => {
                    let cells: Vec<String> = terms
                        .iter()
                        .map(|t| format!("{:.3} ({:.3})", t.0, t.2))
                        .collect();
                    table.push_str(&format!(
                        "| {} | {} |\n",
                        r.combo.label(),
                        cells.join(" | ")
                    ));
                    groups.push(BarGroup {
                        label: format!(
                            "{}\ne = {:.2}",
                            r.combo.model.as_str(),
                            r.combo.restitution
                        ),
                        values: terms.iter().map(|t| (t.0, t.1)).collect(),
                    });
                }
                None => table.push_str(&format!(
                    "| {} | – (no stress_budget.csv) |{}\n",
                    r.combo.label(),
                    " |".repeat(TERM_HEADS.len() - 1)
                )),
            }
        }
        let file = match bed {
            Bed::Jet => "stress_budget_jet.png",
            Bed::Bubbling => "stress_budget_bubbling.png",
        };
        md.push_str(&format!("### {}\n\n", bed.label()));
        if !groups.is_empty() {
            bar_chart_log(
                &fig(o, file),
                &BarChart {
                    title: format!("Which stress carries the solids, {}", bed.label()),
                    y_label: "mean acceleration magnitude (m/s², log)".into(),
                    bars: TERM_LABELS.iter().map(|s| s.to_string()).collect(),
                    marker: "90th percentile".into(),
                    groups,
                    reference: Some(("g".into(), crate::params::GRAVITY_F64)),
                },
            )?;
            md.push_str(&format!("![stress budget](figures/{file})\n\n"));
        }
        md.push_str(&table_head());
        md.push_str(&table);
        md.push('\n');
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_has_a_column_for_every_term() {
        let head = table_head();
        let lines: Vec<&str> = head.lines().collect();
        // The run's column and one per term, in the head and in the rule below it.
        for line in &lines {
            assert_eq!(line.matches('|').count(), TERMS.len() + 2, "{line}");
        }
        assert!(lines[0].contains("projection w/Δt"));
    }
}
