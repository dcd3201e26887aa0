//! The shipped cases (`cases/*.toml`) travel with the binary (issue 30): embedded at build
//! time, so `fluidbed report` and the benchmarks run from any folder and after
//! `cargo install`. `fluidbed cases` lists them, `fluidbed new --from NAME FILE` writes a copy,
//! and `--cases DIR` reads a folder instead ([`CaseSet`]). A case argument of `run`, `check`
//! or a benchmark that names no file but a shipped case (`hernandez_bubbling`,
//! `hernandez_bubbling.toml`, `cases/hernandez_bubbling.toml`) is the embedded copy.

use super::{load_case_text, Case, CaseError};
use std::path::{Path, PathBuf};

/// Every shipped case: (file name, text). `tests/shipped_cases.rs` checks this is the whole of
/// `cases/`, byte for byte.
pub const SHIPPED: &[(&str, &str)] = &[
    (
        "hernandez_bubbling.toml",
        include_str!("../../../cases/hernandez_bubbling.toml"),
    ),
    (
        "hernandez_bubbling_4m.toml",
        include_str!("../../../cases/hernandez_bubbling_4m.toml"),
    ),
    (
        "kuipers_single_bubble.toml",
        include_str!("../../../cases/kuipers_single_bubble.toml"),
    ),
    (
        "single_parcel.toml",
        include_str!("../../../cases/single_parcel.toml"),
    ),
    (
        "fixed_bed.toml",
        include_str!("../../../cases/fixed_bed.toml"),
    ),
    (
        "settling_column.toml",
        include_str!("../../../cases/settling_column.toml"),
    ),
];

/// The shipped case `name` (`NAME` or `NAME.toml`): (file name, text).
pub fn find(name: &str) -> Option<(&'static str, &'static str)> {
    let file = name.strip_suffix(".toml").unwrap_or(name);
    SHIPPED
        .iter()
        .find(|(f, _)| f.strip_suffix(".toml") == Some(file))
        .copied()
}

/// The names of the shipped cases, for messages.
pub fn names() -> String {
    SHIPPED
        .iter()
        .map(|(f, _)| f.trim_end_matches(".toml"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The shipped case a missing path stands for: `NAME`, `NAME.toml` or `cases/NAME.toml`
/// (relative, as the README and the defaults write them).
pub fn for_path(path: &Path) -> Option<(&'static str, &'static str)> {
    let parent = path
        .parent()
        .map(|p| p.as_os_str().to_str())
        .unwrap_or(Some(""))?;
    if !(parent.is_empty() || parent == "cases" || parent == "./cases") {
        return None;
    }
    find(path.file_name()?.to_str()?)
}

/// The `description` of a shipped case's text (its first line), for `fluidbed cases`.
pub fn description(text: &str) -> String {
    toml::from_str::<toml::Table>(text)
        .ok()
        .and_then(|t| t.get("description")?.as_str().map(str::to_string))
        .unwrap_or_default()
}

/// Where the shipped cases of `report` and the benchmarks come from: the copies in the binary,
/// or a folder (`--cases DIR`).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub enum CaseSet {
    #[default]
    Shipped,
    Dir(PathBuf),
}

impl CaseSet {
    /// `--cases DIR`, or the shipped set without it.
    pub fn from_option(dir: Option<PathBuf>) -> CaseSet {
        dir.map_or(CaseSet::Shipped, CaseSet::Dir)
    }

    /// Case `file` of the set with `--set`-style overrides.
    pub fn load(&self, file: &str, overrides: &[String]) -> Result<Case, CaseError> {
        match self {
            CaseSet::Dir(dir) => super::load_case(&dir.join(file), overrides),
            CaseSet::Shipped => {
                let (file, text) = find(file).ok_or_else(|| {
                    CaseError(format!("no shipped case {file} (shipped: {})", names()))
                })?;
                let shown: Vec<(String, String)> =
                    overrides.iter().map(|o| (o.clone(), o.clone())).collect();
                load_case_text(text, &format!("{file} (shipped)"), &shown)
            }
        }
    }

    /// How `fluidbed run` names case `file` of the set (what a printed command repeats).
    pub fn path(&self, file: &str) -> PathBuf {
        match self {
            CaseSet::Dir(dir) => dir.join(file),
            CaseSet::Shipped => Path::new("cases").join(file),
        }
    }

    /// Refuse a folder without one of `files` before any work.
    pub fn require(&self, files: &[&str]) -> Result<(), CaseError> {
        match self {
            CaseSet::Shipped => Ok(()),
            CaseSet::Dir(dir) => match files.iter().find(|f| !dir.join(f).is_file()) {
                Some(f) => Err(CaseError(format!(
                    "--cases {}: no {f} there",
                    dir.display()
                ))),
                None => Ok(()),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_find_the_shipped_cases() {
        assert_eq!(find("fixed_bed").unwrap().0, "fixed_bed.toml");
        assert_eq!(find("fixed_bed.toml").unwrap().0, "fixed_bed.toml");
        assert!(find("fixed").is_none());
        for p in ["hernandez_bubbling", "cases/hernandez_bubbling.toml"] {
            assert_eq!(for_path(Path::new(p)).unwrap().0, "hernandez_bubbling.toml");
        }
        assert!(for_path(Path::new("/elsewhere/hernandez_bubbling.toml")).is_none());
        assert!(description(find("single_parcel").unwrap().1).contains("settling"));
        let c = CaseSet::Shipped.load("kuipers_single_bubble.toml", &["domain.nx=20".into()]);
        assert_eq!(c.unwrap().domain.nx, 20);
        let e = CaseSet::Shipped.load("nope.toml", &[]).unwrap_err().0;
        assert!(e.contains("hernandez_bubbling, "), "{e}");
    }
}
