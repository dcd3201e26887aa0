//! Agreement between a predicted and a measured profile: the paper's root-mean-square
//! deviation (eq. 16) and coefficient of variation (eq. 17),
//!
//! ```text
//! RMSD = sqrt( Σ (Y_k − X_k)² / N ),    CV = RMSD / sqrt( Σ X_k² / N ),
//! ```
//!
//! with X the reference (measured) values, Y the predicted ones and N the number of points both
//! are known at. CV is RMSD relative to the root-mean-square of the measurement, so profiles of
//! different quantities (a solids fraction, a velocity, a bubble probability) can be compared on
//! one scale.
//!
//! A simulated profile and a measurement are rarely sampled at the same coordinates, so
//! [`compare_profiles`] interpolates the *predicted* profile linearly onto the *measured*
//! coordinates: the measurements are where the truth is known, and interpolating the (usually
//! denser) simulation keeps every measured value as it was reported. Measured points outside the
//! predicted profile's coordinate range are not extrapolated: they are skipped, and the
//! [`Comparison`] says how many.
//!
//! [`Profile`] is a list of (coordinate, value) pairs, read from a CSV file with a header row
//! (columns picked by header name) or built in code, and kept sorted by coordinate.

use crate::{Error, Result};
use std::path::Path;

/// Root-mean-square deviation of `predicted` (Y) from `reference` (X), eq. 16:
/// `sqrt(Σ(Y−X)²/N)`. An error for slices of different lengths or empty ones; a NaN in either
/// gives NaN.
pub fn rmsd(predicted: &[f64], reference: &[f64]) -> Result<f64> {
    check_pair(predicted, reference)?;
    let n = reference.len() as f64;
    let sum: f64 = predicted
        .iter()
        .zip(reference)
        .map(|(y, x)| (y - x) * (y - x))
        .sum();
    Ok((sum / n).sqrt())
}

/// Coefficient of variation, eq. 17: the RMSD divided by the root-mean-square of the
/// reference, `RMSD / sqrt(ΣX²/N)`. An error where [`rmsd`] gives one, or where every reference
/// value is zero (CV undefined).
pub fn cv(predicted: &[f64], reference: &[f64]) -> Result<f64> {
    let deviation = rmsd(predicted, reference)?;
    let n = reference.len() as f64;
    let rms_reference = (reference.iter().map(|x| x * x).sum::<f64>() / n).sqrt();
    if rms_reference == 0.0 {
        return Err(Error::Input(
            "CV is undefined: every reference value is zero".to_string(),
        ));
    }
    Ok(deviation / rms_reference)
}

fn check_pair(predicted: &[f64], reference: &[f64]) -> Result<()> {
    if predicted.len() != reference.len() {
        return Err(Error::Input(format!(
            "RMSD of {} predicted values against {} reference values: the counts must match",
            predicted.len(),
            reference.len()
        )));
    }
    if reference.is_empty() {
        return Err(Error::Input(
            "RMSD of no values: at least one point is needed".to_string(),
        ));
    }
    Ok(())
}

/// Which column of a profile CSV holds the values.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ValueColumn<'a> {
    /// The first column that is not the coordinate: the second column when the coordinate is
    /// the first.
    Default,
    /// The column with this header; an error if the file has none.
    Named(&'a str),
    /// The column with this header if the file has one; otherwise, in a file of exactly two
    /// columns, the one that is not the coordinate (a measurement file usually holds one
    /// quantity under a name of its own). An error for a wider file without the name.
    NamedOrOnly(&'a str),
}

/// A profile: (coordinate, value) pairs sorted by strictly increasing coordinate, all finite,
/// at least two of them. `source` (a file name, or a label for a profile built in code) and the
/// two column names are what error messages and reports call it.
#[derive(Clone, Debug, PartialEq)]
pub struct Profile {
    /// Where the profile came from: the CSV path as given, or a label.
    pub source: String,
    /// Name of the coordinate column (e.g. `x`).
    pub coordinate_name: String,
    /// Name of the value column (e.g. `bubble_probability`).
    pub value_name: String,
    points: Vec<(f64, f64)>,
}

impl Profile {
    /// A profile from (coordinate, value) pairs in any order. An error for fewer than two
    /// points, a non-finite coordinate or value, or a coordinate that appears twice (each
    /// naming `source` and the point's position in `points`, counted from 1).
    pub fn new(
        source: &str,
        coordinate_name: &str,
        value_name: &str,
        points: Vec<(f64, f64)>,
    ) -> Result<Profile> {
        let mut located = Vec::with_capacity(points.len());
        for (k, &(x, v)) in points.iter().enumerate() {
            let at = format!("{source} point {}", k + 1);
            check_finite(&at, coordinate_name, x)?;
            check_finite(&at, value_name, v)?;
            located.push((x, v, k + 1));
        }
        build(source, coordinate_name, value_name, located, "point")
    }

    /// Read a profile from the CSV file at `path` (see [`Profile::parse_csv`]); `source` in
    /// messages is the path as given.
    pub fn read_csv(path: &Path, coordinate: Option<&str>, value: ValueColumn) -> Result<Profile> {
        let source = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| Error::Input(format!("cannot read profile '{source}': {e}")))?;
        Profile::parse_csv(&text, &source, coordinate, value)
    }

    /// Parse a profile from CSV text with a header row. The coordinate column is the one named
    /// `coordinate`, or the first column when `None`; the value column is chosen by `value`.
    /// Cells are trimmed, lines starting with `#` are comments, other columns are ignored and
    /// the rows may come in any coordinate order. Errors name `source`, the column and the
    /// line: a missing column, an empty or non-numeric cell, a non-finite number, a row of the
    /// wrong width, a repeated coordinate, fewer than two rows.
    pub fn parse_csv(
        text: &str,
        source: &str,
        coordinate: Option<&str>,
        value: ValueColumn,
    ) -> Result<Profile> {
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .from_reader(text.as_bytes());
        let header = reader
            .headers()
            .map_err(|e| Error::Input(format!("{source}: header: {e}")))?
            .clone();
        let names: Vec<&str> = header.iter().collect();
        if names.iter().all(|n| n.is_empty()) {
            return Err(Error::Input(format!(
                "{source}: empty, expected a header row such as 'x,value'"
            )));
        }
        let listed = names.join(", ");
        let find = |name: &str| names.iter().position(|&n| n == name);
        let missing =
            |name: &str| Error::Input(format!("{source}: no column '{name}' (columns: {listed})"));
        let c = match coordinate {
            Some(name) => find(name).ok_or_else(|| missing(name))?,
            None => 0,
        };
        let other = || -> Result<usize> {
            (0..names.len()).find(|&k| k != c).ok_or_else(|| {
                Error::Input(format!(
                    "{source}: only one column ('{listed}'); a profile needs a coordinate and a value column"
                ))
            })
        };
        let v = match value {
            ValueColumn::Default => other()?,
            ValueColumn::Named(name) => find(name).ok_or_else(|| missing(name))?,
            ValueColumn::NamedOrOnly(name) => match find(name) {
                Some(k) => k,
                None if names.len() == 2 => other()?,
                None => return Err(missing(name)),
            },
        };
        if v == c {
            return Err(Error::Input(format!(
                "{source}: column '{}' cannot be both the coordinate and the value",
                names[c]
            )));
        }
        let (c_name, v_name) = (names[c], names[v]);

        let mut located = Vec::new();
        for record in reader.records() {
            let record =
                record.map_err(|e| Error::Input(crate::io::output::csv_error_line(source, &e)))?;
            let line = record.position().map_or(0, |p| p.line()) as usize;
            let at = format!("{source} line {line}");
            let x = parse_cell(&at, c_name, record.get(c))?;
            let y = parse_cell(&at, v_name, record.get(v))?;
            located.push((x, y, line));
        }
        build(source, c_name, v_name, located, "line")
    }

    /// The (coordinate, value) pairs, coordinates strictly increasing.
    pub fn points(&self) -> &[(f64, f64)] {
        &self.points
    }

    /// Number of points (at least 2).
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Always false: a profile has at least two points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The smallest and largest coordinate.
    pub fn range(&self) -> (f64, f64) {
        (self.points[0].0, self.points[self.points.len() - 1].0)
    }

    /// The profile's value at `coordinate` by linear interpolation between the two neighbouring
    /// points (a point's own value at its coordinate); `None` outside [`Profile::range`]: no
    /// extrapolation.
    pub fn value_at(&self, coordinate: f64) -> Option<f64> {
        let (lo, hi) = self.range();
        if !(lo..=hi).contains(&coordinate) {
            return None;
        }
        let k = self.points.partition_point(|p| p.0 < coordinate);
        let (x1, v1) = self.points[k];
        if x1 == coordinate {
            return Some(v1);
        }
        // lo < coordinate < x1, so k >= 1.
        let (x0, v0) = self.points[k - 1];
        Some(v0 + (v1 - v0) * (coordinate - x0) / (x1 - x0))
    }

    /// The profile interpolated onto `coordinates`: `Some(value)` inside its range, `None`
    /// (skipped, not extrapolated) outside.
    pub fn resample(&self, coordinates: &[f64]) -> Vec<Option<f64>> {
        coordinates.iter().map(|&x| self.value_at(x)).collect()
    }

    /// The profile as CSV text: a header `coordinate_name,value_name`, then one row per point
    /// with every number written so that it reads back exactly.
    pub fn to_csv(&self) -> String {
        let mut w = csv::Writer::from_writer(Vec::new());
        // Writing to a Vec cannot fail.
        w.write_record([&self.coordinate_name, &self.value_name])
            .expect("write to memory");
        for &(x, v) in &self.points {
            w.write_record([x.to_string(), v.to_string()])
                .expect("write to memory");
        }
        String::from_utf8(w.into_inner().expect("flush to memory")).expect("CSV text is UTF-8")
    }

    /// Write [`Profile::to_csv`] to `path` (atomically: a reader never sees half a file).
    pub fn write_csv(&self, path: &Path) -> Result<()> {
        crate::io::output::write_atomic(path, self.to_csv().as_bytes())
    }
}

fn check_finite(at: &str, column: &str, x: f64) -> Result<()> {
    if x.is_finite() {
        Ok(())
    } else {
        Err(Error::Input(format!(
            "{at}, column '{column}': {x} is not a finite number"
        )))
    }
}

fn parse_cell(at: &str, column: &str, cell: Option<&str>) -> Result<f64> {
    let text = cell.unwrap_or("");
    if text.is_empty() {
        return Err(Error::Input(format!(
            "{at}, column '{column}': empty, expected a number"
        )));
    }
    let x: f64 = text
        .parse()
        .map_err(|_| Error::Input(format!("{at}, column '{column}': '{text}' is not a number")))?;
    check_finite(at, column, x)?;
    Ok(x)
}

/// Sort finite (coordinate, value, position) triples into a profile; `unit` names the position
/// ("line" of a file, "point" of a list) in the messages.
fn build(
    source: &str,
    coordinate_name: &str,
    value_name: &str,
    mut located: Vec<(f64, f64, usize)>,
    unit: &str,
) -> Result<Profile> {
    if located.len() < 2 {
        return Err(Error::Input(format!(
            "{source}: {} point(s) of '{coordinate_name}' and '{value_name}'; a profile needs at least 2",
            located.len()
        )));
    }
    // Stable: equal coordinates stay in input order for the message below.
    located.sort_by(|a, b| a.0.total_cmp(&b.0));
    if let Some(w) = located.windows(2).find(|w| w[0].0 == w[1].0) {
        return Err(Error::Input(format!(
            "{source}: coordinate '{coordinate_name}' = {} appears twice ({unit}s {} and {})",
            w[0].0, w[0].2, w[1].2
        )));
    }
    Ok(Profile {
        source: source.to_string(),
        coordinate_name: coordinate_name.to_string(),
        value_name: value_name.to_string(),
        points: located.into_iter().map(|(x, v, _)| (x, v)).collect(),
    })
}

/// The outcome of [`compare_profiles`]: eq. 16–17 over the measured points that lie within the
/// predicted profile's range, and which points those were.
#[derive(Clone, Debug, PartialEq)]
pub struct Comparison {
    /// Measured points compared (N of eq. 16–17).
    pub points_used: usize,
    /// Measured points outside the predicted profile's coordinate range, not compared.
    pub points_skipped: usize,
    /// Root-mean-square deviation, eq. 16, in the unit of the values.
    pub rmsd: f64,
    /// Coefficient of variation, eq. 17 (dimensionless).
    pub cv: f64,
    /// Coordinates of the compared points (the measured ones, increasing).
    pub coordinates: Vec<f64>,
    /// The predicted profile interpolated to `coordinates` (Y).
    pub predicted: Vec<f64>,
    /// The measured values at `coordinates` (X).
    pub measured: Vec<f64>,
    /// Coordinates of the skipped measured points.
    pub skipped: Vec<f64>,
}

impl Comparison {
    /// One line for people and scripts, e.g. `RMSD 0.0123, CV 0.0456 (12 points of
    /// measured.csv; 2 outside profile.csv's range skipped)`. Numbers are written in the
    /// shortest form that reads back as the same f64, so nothing is lost to rounding.
    pub fn summary(&self, predicted: &str, measured: &str) -> String {
        let points = if self.points_used == 1 {
            "point"
        } else {
            "points"
        };
        let skipped = match self.points_skipped {
            0 => format!("none outside {predicted}'s range"),
            n => format!("{n} outside {predicted}'s range skipped"),
        };
        format!(
            "RMSD {}, CV {} ({} {points} of {measured}; {skipped})",
            self.rmsd, self.cv, self.points_used
        )
    }
}

/// Compare `predicted` with `measured` (eq. 16–17). The predicted profile is interpolated
/// linearly onto the measured coordinates (the measurements are where the truth is known, and
/// their values are used as reported); measured points outside the predicted range are skipped
/// and counted, never extrapolated. An error when no measured point lies in the predicted
/// range, or when every compared measured value is zero (CV undefined).
pub fn compare_profiles(predicted: &Profile, measured: &Profile) -> Result<Comparison> {
    let mut coordinates = Vec::new();
    let mut y = Vec::new();
    let mut x = Vec::new();
    let mut skipped = Vec::new();
    for &(at, value) in measured.points() {
        match predicted.value_at(at) {
            Some(p) => {
                coordinates.push(at);
                y.push(p);
                x.push(value);
            }
            None => skipped.push(at),
        }
    }
    if coordinates.is_empty() {
        let (lo, hi) = predicted.range();
        return Err(Error::Input(format!(
            "no point of {} lies within {}'s '{}' range [{lo}, {hi}]",
            measured.source, predicted.source, predicted.coordinate_name
        )));
    }
    let rmsd = rmsd(&y, &x)?;
    let cv = cv(&y, &x).map_err(|_| {
        Error::Input(format!(
            "CV is undefined: every compared value of '{}' in {} is zero",
            measured.value_name, measured.source
        ))
    })?;
    Ok(Comparison {
        points_used: coordinates.len(),
        points_skipped: skipped.len(),
        rmsd,
        cv,
        coordinates,
        predicted: y,
        measured: x,
        skipped,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs().max(1.0)
    }

    fn err(r: Result<Profile>) -> String {
        r.expect_err("expected an error").to_string()
    }

    #[test]
    fn rmsd_and_cv_by_hand() {
        // Y − X = (1, −1, 1, −1): Σ(Y−X)²/N = 1. ΣX²/N = (1 + 4 + 9 + 16)/4 = 7.5.
        let x = [1.0, 2.0, 3.0, 4.0];
        let y = [2.0, 1.0, 4.0, 3.0];
        assert_eq!(rmsd(&y, &x).unwrap(), 1.0);
        assert!(close(cv(&y, &x).unwrap(), 1.0 / 7.5f64.sqrt()));
        assert_eq!(rmsd(&x, &x).unwrap(), 0.0);
        assert_eq!(cv(&x, &x).unwrap(), 0.0);
        // A constant offset d has RMSD d.
        let shifted: Vec<f64> = x.iter().map(|v| v + 0.25).collect();
        assert!(close(rmsd(&shifted, &x).unwrap(), 0.25));
    }

    #[test]
    fn rmsd_and_cv_refuse_bad_pairs() {
        assert!(rmsd(&[1.0], &[1.0, 2.0]).is_err());
        assert!(rmsd(&[], &[]).is_err());
        let e = cv(&[1.0, 2.0], &[0.0, 0.0]).unwrap_err().to_string();
        assert!(e.contains("CV is undefined"), "{e}");
    }

    #[test]
    fn interpolation_is_linear_and_does_not_extrapolate() {
        // Given out of order: sorted on construction.
        let p = Profile::new("p", "x", "v", vec![(1.0, 10.0), (0.0, 0.0), (3.0, 0.0)]).unwrap();
        assert_eq!(p.points(), &[(0.0, 0.0), (1.0, 10.0), (3.0, 0.0)]);
        assert_eq!(p.range(), (0.0, 3.0));
        assert_eq!(p.value_at(0.0), Some(0.0));
        assert_eq!(p.value_at(1.0), Some(10.0));
        assert_eq!(p.value_at(3.0), Some(0.0));
        assert!(close(p.value_at(0.25).unwrap(), 2.5));
        assert!(close(p.value_at(2.5).unwrap(), 2.5));
        assert_eq!(p.value_at(-1e-9), None);
        assert_eq!(p.value_at(3.5), None);
        assert_eq!(p.resample(&[-1.0, 0.5, 4.0]), vec![None, Some(5.0), None]);
    }

    #[test]
    fn profile_new_refuses_bad_points() {
        let e = err(Profile::new("p", "x", "v", vec![(0.0, 1.0)]));
        assert!(e.contains("at least 2"), "{e}");
        let e = err(Profile::new(
            "p",
            "x",
            "v",
            vec![(0.0, 1.0), (1.0, f64::NAN)],
        ));
        assert!(e.contains("p point 2") && e.contains("'v'"), "{e}");
        let e = err(Profile::new("p", "x", "v", vec![(0.5, 1.0), (0.5, 2.0)]));
        assert!(
            e.contains("appears twice") && e.contains("points 1 and 2"),
            "{e}"
        );
    }

    #[test]
    fn comparison_uses_measured_points_inside_the_predicted_range() {
        // Predicted y = 2x on [0, 1]; measured at 0.25, 0.5, 0.75 (inside) and 1.5 (outside).
        let predicted = Profile::new("sim.csv", "x", "v", vec![(0.0, 0.0), (1.0, 2.0)]).unwrap();
        let measured = Profile::new(
            "exp.csv",
            "x",
            "v",
            vec![(0.25, 0.5), (0.5, 1.5), (0.75, 1.5), (1.5, 9.0)],
        )
        .unwrap();
        let c = compare_profiles(&predicted, &measured).unwrap();
        assert_eq!((c.points_used, c.points_skipped), (3, 1));
        assert_eq!(c.coordinates, vec![0.25, 0.5, 0.75]);
        assert_eq!(c.predicted, vec![0.5, 1.0, 1.5]);
        assert_eq!(c.measured, vec![0.5, 1.5, 1.5]);
        assert_eq!(c.skipped, vec![1.5]);
        // Deviations (0, −0.5, 0): RMSD = sqrt(0.25/3); ΣX²/N = (0.25 + 2.25 + 2.25)/3.
        assert!(close(c.rmsd, (0.25f64 / 3.0).sqrt()));
        assert!(close(c.cv, (0.25f64 / 4.75).sqrt()));
        let line = c.summary("sim.csv", "exp.csv");
        assert!(
            line.ends_with("(3 points of exp.csv; 1 outside sim.csv's range skipped)"),
            "{line}"
        );
    }

    #[test]
    fn comparison_without_overlap_is_an_error() {
        let predicted = Profile::new("sim.csv", "x", "v", vec![(0.0, 0.0), (1.0, 2.0)]).unwrap();
        let measured = Profile::new("exp.csv", "x", "v", vec![(2.0, 1.0), (3.0, 1.0)]).unwrap();
        let e = compare_profiles(&predicted, &measured)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("no point of exp.csv") && e.contains("[0, 1]"),
            "{e}"
        );
    }

    #[test]
    fn csv_columns_by_default_and_by_name() {
        let text = "# lateral profile at y = 0.25 m\n x , eps , prob\n0.2, 0.5, 0.1\n0.0,0.6,0.0\n0.1,0.55,0.05\n";
        let p = Profile::parse_csv(text, "a.csv", None, ValueColumn::Default).unwrap();
        assert_eq!(
            (p.coordinate_name.as_str(), p.value_name.as_str()),
            ("x", "eps")
        );
        assert_eq!(p.points(), &[(0.0, 0.6), (0.1, 0.55), (0.2, 0.5)]);
        let p = Profile::parse_csv(text, "a.csv", None, ValueColumn::Named("prob")).unwrap();
        assert_eq!(p.points(), &[(0.0, 0.0), (0.1, 0.05), (0.2, 0.1)]);
        // Coordinate by name; the default value is then the first other column.
        let p = Profile::parse_csv(text, "a.csv", Some("eps"), ValueColumn::Default).unwrap();
        assert_eq!(
            (p.coordinate_name.as_str(), p.value_name.as_str()),
            ("eps", "x")
        );
        // NamedOrOnly: the name where present, the only other column of a two-column file.
        let p = Profile::parse_csv(text, "a.csv", None, ValueColumn::NamedOrOnly("prob")).unwrap();
        assert_eq!(p.value_name, "prob");
        let two = "x,measured\n0,1\n1,2\n";
        let p = Profile::parse_csv(two, "b.csv", None, ValueColumn::NamedOrOnly("prob")).unwrap();
        assert_eq!(p.value_name, "measured");
        let e = err(Profile::parse_csv(
            text,
            "a.csv",
            None,
            ValueColumn::NamedOrOnly("velocity"),
        ));
        assert!(e.contains("a.csv: no column 'velocity'"), "{e}");
    }

    #[test]
    fn csv_errors_name_file_column_and_line() {
        let cases: [(&str, Option<&str>, ValueColumn, &[&str]); 10] = [
            (
                "# comment lines count\nx,v\n0,1\n1,abc\n",
                None,
                ValueColumn::Default,
                &["f.csv line 4", "'abc' is not a number"],
            ),
            (
                "x,v\n0,1\n1,2\n",
                None,
                ValueColumn::Named("w"),
                &["f.csv: no column 'w'", "columns: x, v"],
            ),
            (
                "x,v\n0,1\n1,2\n",
                Some("z"),
                ValueColumn::Default,
                &["no column 'z'"],
            ),
            (
                "x,v\n0,1\n1,abc\n",
                None,
                ValueColumn::Default,
                &["f.csv line 3", "'v'", "'abc' is not a number"],
            ),
            (
                "x,v\n0,1\n,2\n",
                None,
                ValueColumn::Default,
                &["f.csv line 3", "'x'", "empty"],
            ),
            (
                "x,v\n0,1\n1,inf\n",
                None,
                ValueColumn::Default,
                &["f.csv line 3", "not a finite number"],
            ),
            (
                "x,v\n0,1\n",
                None,
                ValueColumn::Default,
                &["f.csv: 1 point(s)", "at least 2"],
            ),
            (
                "x,v\n0,1\n1\n",
                None,
                ValueColumn::Default,
                &["f.csv line 3", "1 cells, the header has 2"],
            ),
            (
                "x\n0\n1\n",
                None,
                ValueColumn::Default,
                &["only one column"],
            ),
            (
                "x,v\n0,1\n1,2\n0,3\n",
                None,
                ValueColumn::Default,
                &["'x' = 0 appears twice (lines 2 and 4)"],
            ),
        ];
        for (text, coordinate, value, needles) in cases {
            let e = err(Profile::parse_csv(text, "f.csv", coordinate, value));
            assert_eq!(e.lines().count(), 1, "{e}");
            for needle in needles {
                assert!(e.contains(needle), "`{needle}` missing from: {e}");
            }
        }
        let e = err(Profile::parse_csv("", "f.csv", None, ValueColumn::Default));
        assert!(e.contains("f.csv: empty"), "{e}");
        let e = err(Profile::parse_csv(
            "x,v\n0,1\n1,2\n",
            "f.csv",
            Some("x"),
            ValueColumn::Named("x"),
        ));
        assert!(e.contains("both the coordinate and the value"), "{e}");
    }

    #[test]
    fn csv_round_trip_is_exact() {
        let p = Profile::new(
            "p",
            "x",
            "bubble_probability",
            vec![(0.1 + 0.2, 1.0 / 3.0), (1e-20, 2.5e10)],
        )
        .unwrap();
        let q = Profile::parse_csv(&p.to_csv(), "p", None, ValueColumn::Default).unwrap();
        assert_eq!(p, q);
    }
}
