//! The layers of the crate, as rules on its imports (issue 28). One crate, not a workspace
//! (docs/decisions/0021): these rules are what a workspace would make the compiler keep, so a
//! test keeps them instead. Each rule names the modules it binds and the paths they may not use;
//! doc comments (`//`) may name anything.

use std::path::{Path, PathBuf};

/// The `.rs` files under `src/<dir>` (a directory) or `src/<dir>.rs`.
fn files(dir: &str) -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let file = root.join(format!("{dir}.rs"));
    if file.is_file() {
        return vec![file];
    }
    let mut out = Vec::new();
    let mut stack = vec![root.join(dir)];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap_or_else(|e| panic!("{}: {e}", d.display())) {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                out.push(p);
            }
        }
    }
    out
}

/// Every (file, line number, line) of `modules` whose code (comments stripped) names one of
/// `forbidden` (e.g. `crate::run`), except the files named in `exempt`.
fn violations(modules: &[&str], forbidden: &[&str], exempt: &[&str]) -> Vec<String> {
    let mut out = Vec::new();
    for m in modules {
        for f in files(m) {
            let name = f.file_name().unwrap().to_string_lossy().to_string();
            if exempt.contains(&name.as_str()) {
                continue;
            }
            let text = std::fs::read_to_string(&f).unwrap();
            for (k, line) in text.lines().enumerate() {
                if forbidden.iter().any(|path| names(line, path)) {
                    out.push(format!("{}:{}: {}", f.display(), k + 1, line.trim()));
                }
            }
        }
    }
    out
}

/// Whether the code of `line` (before any `//`) names `path` (e.g. `crate::run`): followed by
/// `::`, `;`, a space or the end, not by more of an identifier (`crate::runner`).
fn names(line: &str, path: &str) -> bool {
    let code = line.split("//").next().unwrap_or("");
    code.match_indices(path).any(|(i, _)| {
        code[i + path.len()..]
            .chars()
            .next()
            .is_none_or(|c| !(c.is_alphanumeric() || c == '_'))
    })
}

/// The step and the passes and physics it drives: the solver, the bed seeding, both backends,
/// the pass interface, closures, the packing rules, the CG, the grid, the state and the
/// parameters.
const STEP: &[&str] = &[
    "solver",
    "init",
    "cpu",
    "gpu",
    "backend",
    "physics",
    "cg",
    "grid",
    "state",
    "params",
    "numerics",
    "multigrid",
];

#[test]
fn the_passes_know_no_run_loop_files_or_analysis() {
    let v = violations(
        STEP,
        &[
            "crate::run",
            "crate::cli",
            "crate::io::output",
            "crate::io::checkpoint",
            "crate::bench",
            "crate::analysis",
        ],
        &[],
    );
    assert!(
        v.is_empty(),
        "the step imports the application:\n{}",
        v.join("\n")
    );
}

#[test]
fn the_passes_know_no_case_format() {
    // The kernel benchmark loads a case to time the kernels on it: it is a benchmark, not a
    // pass (issue 28 moves benchmarks apart).
    let v = violations(STEP, &["crate::io::case"], &["kernel_bench.rs"]);
    assert!(
        v.is_empty(),
        "the step imports the case format:\n{}",
        v.join("\n")
    );
}

#[test]
fn the_gpu_side_imports_nothing_from_the_cpu_backend() {
    let v = violations(&["gpu"], &["crate::cpu"], &[]);
    assert!(
        v.is_empty(),
        "the GPU backend imports the CPU one:\n{}",
        v.join("\n")
    );
}

#[test]
fn the_rules_see_a_wrong_import() {
    // The scanner itself: an import of a forbidden path is found; a comment naming it and a
    // longer identifier sharing its prefix are not.
    assert!(names("use crate::run::PACKING_TOLERANCE;", "crate::run"));
    assert!(names(
        "    let t = crate::run::PACKING_TOLERANCE; // why",
        "crate::run"
    ));
    assert!(!names("// crate::run in a comment", "crate::run"));
    assert!(!names("/// see `crate::run`", "crate::run"));
    assert!(!names("use crate::runner;", "crate::run"));
}
