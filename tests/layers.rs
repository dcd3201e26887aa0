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
    let all: Vec<PathBuf> = modules.iter().flat_map(|m| files(m)).collect();
    violations_in(&all, forbidden, exempt)
}

/// [`violations`] over the given files.
fn violations_in(files: &[PathBuf], forbidden: &[&str], exempt: &[&str]) -> Vec<String> {
    let mut out = Vec::new();
    for f in files {
        let name = f.file_name().unwrap().to_string_lossy().to_string();
        if exempt.contains(&name.as_str()) {
            continue;
        }
        let text = std::fs::read_to_string(f).unwrap();
        for (k, line) in text.lines().enumerate() {
            if forbidden.iter().any(|path| names(line, path)) {
                out.push(format!("{}:{}: {}", f.display(), k + 1, line.trim()));
            }
        }
        // A grouped import (`use crate::{io::case, run};`, over one line or several) names its
        // paths only once expanded.
        for (k, statement) in grouped_uses(&text) {
            for path in expand(&statement) {
                if forbidden.iter().any(|f| names(&path, f)) {
                    out.push(format!(
                        "{}:{}: {path} (in {statement})",
                        f.display(),
                        k + 1
                    ));
                }
            }
        }
    }
    out
}

/// The pass folders `src/step/<pass>/`, each with the stems of its `.rs` files (`cpu`, `gpu`,
/// `mod`, `multigrid_cpu`, ...), sorted.
fn pass_folders() -> Vec<(String, Vec<String>)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/step");
    let mut out = Vec::new();
    for e in std::fs::read_dir(&root).unwrap_or_else(|e| panic!("{}: {e}", root.display())) {
        let d = e.unwrap().path();
        if !d.is_dir() {
            continue;
        }
        let mut stems: Vec<String> = std::fs::read_dir(&d)
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "rs"))
            .map(|p| p.file_stem().unwrap().to_string_lossy().to_string())
            .collect();
        stems.sort();
        out.push((d.file_name().unwrap().to_string_lossy().to_string(), stems));
    }
    out.sort();
    out
}

/// A pass folder's GPU halves (`gpu.rs`, `*_gpu.rs`) and CPU twins (`cpu.rs`, `*_cpu.rs`).
fn is_gpu_half(stem: &str) -> bool {
    stem == "gpu" || stem.ends_with("_gpu")
}
fn is_cpu_twin(stem: &str) -> bool {
    stem == "cpu" || stem.ends_with("_cpu")
}

/// Every `use crate::{...};` statement of `text` with the line it starts on, comments stripped
/// and its lines joined.
fn grouped_uses(text: &str) -> Vec<(usize, String)> {
    let lines: Vec<&str> = text
        .lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect();
    let mut out = Vec::new();
    let mut k = 0;
    while k < lines.len() {
        let code = lines[k].trim_start();
        let code = code.strip_prefix("pub ").unwrap_or(code);
        if code.starts_with("use crate::{") {
            let start = k;
            let mut statement = lines[k].trim().to_string();
            while !statement.contains(';') && k + 1 < lines.len() {
                k += 1;
                statement.push_str(lines[k].trim());
            }
            out.push((start, statement));
        }
        k += 1;
    }
    out
}

/// The paths a `use` statement imports, braces expanded: `use crate::{a::{b, c}, d};` gives
/// `crate::a::b`, `crate::a::c` and `crate::d`.
fn expand(statement: &str) -> Vec<String> {
    let body = statement
        .trim()
        .trim_start_matches("pub ")
        .trim_start_matches("use ")
        .trim_end_matches(';');
    expand_tree(body)
}

fn expand_tree(tree: &str) -> Vec<String> {
    let Some(open) = tree.find('{') else {
        return vec![tree.to_string()];
    };
    let prefix = tree[..open].trim();
    let inner = &tree[open + 1..tree.rfind('}').unwrap_or(tree.len())];
    let (mut depth, mut from, mut out) = (0, 0, Vec::new());
    for (i, c) in inner.char_indices().chain([(inner.len(), ',')]) {
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => {
                let item = inner[from..i].trim();
                if !item.is_empty() {
                    out.extend(
                        expand_tree(item)
                            .into_iter()
                            .map(|p| format!("{prefix}{p}")),
                    );
                }
                from = i + 1;
            }
            _ => {}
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

/// The step and the passes and physics it drives: the solver, the bed seeding, the passes
/// (`step/`), both backends, the pass interface, closures, the packing rules, the CG, the grid,
/// the state and the parameters.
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
    "step",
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
    let v = violations(STEP, &["crate::io::case"], &[]);
    assert!(
        v.is_empty(),
        "the step imports the case format:\n{}",
        v.join("\n")
    );
}

#[test]
fn the_error_type_names_no_layer() {
    // Every module returns `crate::Error`, so an import here would tie them all to it; the case
    // module converts its own `CaseError` into it instead.
    let v = violations(&["error"], &["crate::io", "crate::run", "crate::cli"], &[]);
    assert!(
        v.is_empty(),
        "the error type imports a layer:\n{}",
        v.join("\n")
    );
}

#[test]
fn the_gpu_side_imports_nothing_from_the_cpu_backend() {
    // The GPU side: `src/gpu/` and the GPU halves of the passes (`src/step/<pass>/gpu.rs`,
    // `*_gpu.rs`). The CPU side: `crate::cpu` (the backend and its re-exports of the twins) and
    // the twins themselves, by their `crate::step` path or, beside a GPU half, by `super::`.
    let folders = pass_folders();
    let mut gpu_files = files("gpu");
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/step");
    let mut forbidden = vec!["crate::cpu".to_string()];
    for (pass, stems) in &folders {
        assert!(
            stems.iter().any(|s| is_gpu_half(s)) && stems.iter().any(|s| is_cpu_twin(s)),
            "src/step/{pass}/ has no gpu.rs or no cpu.rs: {stems:?}"
        );
        for s in stems {
            if is_gpu_half(s) {
                gpu_files.push(root.join(pass).join(format!("{s}.rs")));
            } else if is_cpu_twin(s) {
                forbidden.push(format!("crate::step::{pass}::{s}"));
                forbidden.push(format!("super::{s}"));
            }
        }
    }
    forbidden.sort();
    forbidden.dedup();
    let forbidden: Vec<&str> = forbidden.iter().map(String::as_str).collect();
    let v = violations_in(&gpu_files, &forbidden, &[]);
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
    // A grouped import, on one line or over several, is expanded before the check.
    let text =
        "use crate::{\n    grid::Grid, // the grid\n    io::{case::Case, output},\n};\nfn f() {}\n";
    let uses = grouped_uses(text);
    assert_eq!(uses.len(), 1);
    assert_eq!(
        expand(&uses[0].1),
        [
            "crate::grid::Grid",
            "crate::io::case::Case",
            "crate::io::output"
        ]
    );
    let dir = std::env::temp_dir().join(format!("fluidbed_layers_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("wrong.rs");
    std::fs::write(&file, text).unwrap();
    let v = violations_in(&[file], &["crate::io::case"], &[]);
    assert_eq!(v.len(), 1, "{v:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}
