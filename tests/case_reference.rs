//! The case key reference is one table, `src/io/case/schema/keys.rs`: the committed
//! `docs/cases.md` (its key tables) and `src/new_case.toml` (the `fluidbed new` template) are its
//! rendering byte for byte, the table names every key serde accepts and no other, each simple
//! range in it is the one validation enforces, each choice the one serde takes, and the template
//! is a valid case.
//!
//! After a change to the table, regenerate both files with [`REGENERATE`].

use fluidbed::io::case::schema::{self, Kind, KEYS};
use fluidbed::io::case::{load_case, valid_keys, Probe};
use std::path::{Path, PathBuf};

/// The command that rewrites the generated files from the table.
const REGENERATE: &str = "FLUIDBED_BLESS=1 cargo test --release --test case_reference";

fn repo_file(relative: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(relative)
}

/// `relative` must hold `expected`; with `FLUIDBED_BLESS=1` it is rewritten to hold it.
fn check_generated(relative: &str, expected: &str) {
    let path = repo_file(relative);
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    if std::env::var("FLUIDBED_BLESS").as_deref() == Ok("1") {
        if committed != expected {
            std::fs::write(&path, expected).unwrap();
        }
        return;
    }
    if committed == expected {
        return;
    }
    let line = committed
        .lines()
        .zip(expected.lines())
        .position(|(a, b)| a != b)
        .unwrap_or_else(|| committed.lines().count().min(expected.lines().count()));
    panic!(
        "{relative} is not the rendering of src/io/case/schema/ (first difference at line {}: \
         committed {:?}, rendered {:?}); edit the table, not the file, and regenerate it with \
         `{REGENERATE}`",
        line + 1,
        committed.lines().nth(line).unwrap_or(""),
        expected.lines().nth(line).unwrap_or("")
    );
}

/// Breaks when the page's key tables or the key table are edited without the other.
#[test]
fn reference_page_is_the_tables_rendering() {
    let page = std::fs::read_to_string(repo_file("docs/cases.md")).expect("docs/cases.md");
    let expected = schema::splice_reference(&page).unwrap_or_else(|| {
        panic!(
            "docs/cases.md lacks the lines `{}` and `{}` around its key tables",
            schema::REFERENCE_BEGIN,
            schema::REFERENCE_END
        )
    });
    check_generated("docs/cases.md", &expected);
}

/// Breaks when `src/new_case.toml` or the key table is edited without the other.
#[test]
fn template_is_the_tables_rendering() {
    check_generated("src/new_case.toml", &schema::render_template());
}

/// Every key a case accepts: the schema's (`--set`'s list) and a `[[probe]]` table's.
fn serde_keys() -> Vec<String> {
    let probe = Probe {
        name: "p".into(),
        at: Some([0.0; 2]),
        from: Some([0.0; 2]),
        to: Some([0.0; 2]),
        points: Some(2),
    };
    let table = toml::Value::try_from(&probe).unwrap();
    let probe_keys = table
        .as_table()
        .unwrap()
        .keys()
        .map(|k| format!("probe.{k}"));
    // `probe` itself is the array of tables, named by its members.
    let keys = valid_keys().into_iter().filter(|k| k != "probe");
    keys.chain(probe_keys).collect()
}

/// Breaks when a field is added to (or removed from) the serde structs without its row.
#[test]
fn the_table_names_every_key_serde_accepts_and_no_other() {
    let accepted = serde_keys();
    let missing: Vec<_> = accepted
        .iter()
        .filter(|k| !KEYS.iter().any(|row| row.key == k.as_str()))
        .collect();
    assert!(
        missing.is_empty(),
        "not in src/io/case/schema/keys.rs: {missing:?}"
    );
    let unknown: Vec<_> = KEYS
        .iter()
        .map(|row| row.key)
        .filter(|k| !accepted.iter().any(|a| a == k))
        .collect();
    assert!(
        unknown.is_empty(),
        "src/io/case/schema/keys.rs names keys serde does not accept: {unknown:?}"
    );
}

/// Breaks when the template's example values no longer make a valid case (or its probes go).
#[test]
fn template_is_a_valid_case() {
    let dir = std::env::temp_dir().join(format!("fluidbed-template-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("template.toml");
    std::fs::write(&path, schema::render_template()).unwrap();
    let case = load_case(&path, &[]);
    std::fs::remove_dir_all(&dir).ok();
    let case = case.unwrap_or_else(|e| panic!("the template is refused: {e}"));
    assert_eq!(
        case.probes.len(),
        2,
        "the template shows a line and a point"
    );
}

fn shipped_case() -> PathBuf {
    repo_file("cases/hernandez_bubbling.toml")
}

/// Breaks when a key's bounds in the table are not the ones validation enforces (its check
/// dropped from `validate`, or a check there with bounds of its own): a value just outside is
/// refused naming the key, the closed bounds themselves are not refused as out of range. The
/// `[[probe]]` members cannot be `--set` and are left out.
#[test]
fn table_ranges_are_enforced() {
    let load = |key: &str, value: f64, int: bool| {
        let v = if int {
            format!("{}", value as i64)
        } else {
            format!("{value:?}")
        };
        load_case(&shipped_case(), &[format!("{key}={v}")]).map_err(|e| e.to_string())
    };
    let mut checked = 0;
    for row in KEYS.iter().filter(|k| !k.key.starts_with("probe.")) {
        let Some(b) = row.bounds else {
            continue;
        };
        let key = row.key;
        let int = row.kind == Kind::Integer;
        let step = if int { 1.0 } else { 1e-6 * b.hi.abs().max(1.0) };
        let below = if b.lo_open { b.lo } else { b.lo - step };
        let mut outside = vec![b.hi + step];
        // A count's -1 is refused by serde as not a count, before any range.
        if !(int && below < 0.0) {
            outside.push(below);
        }
        for v in outside {
            let e = load(key, v, int).expect_err(&format!("{key} = {v} accepted"));
            assert!(e.contains(key), "{key} = {v}: `{e}` does not name the key");
        }
        // The closed bounds are inside the key's range (another check may still refuse them
        // with the rest of the shipped case: theta_min = 1 leaves theta_max = 1 out of range).
        let closed = if b.lo_open {
            vec![b.hi]
        } else {
            vec![b.lo, b.hi]
        };
        for bound in closed {
            let r = load(key, bound, int);
            let refused_by_name = |e: &String| {
                e.contains(&format!("{key} = "))
                    && (e.contains("out of range") || e.contains("above") || e.contains("outside"))
            };
            let in_range = r.as_ref().map_or_else(|e| !refused_by_name(e), |_| true);
            assert!(in_range, "{key} = {bound}: {r:?}");
        }
        checked += 1;
    }
    assert!(
        checked >= 30,
        "only {checked} ranges in src/io/case/schema/keys.rs"
    );
}

/// Breaks when a word is added to or dropped from a choice key's enum without its row: each
/// listed word loads, and serde's refusal of an unknown one lists exactly the table's words.
#[test]
fn table_choices_are_the_ones_serde_takes() {
    for row in KEYS {
        let Kind::Choice(choices) = row.kind else {
            continue;
        };
        for choice in choices {
            let set = format!("{}={choice}", row.key);
            // Another check may refuse the choice with the rest of the shipped case; serde may not.
            if let Err(e) = load_case(&shipped_case(), &[set]) {
                assert!(!e.to_string().contains("variant"), "{}: {e}", row.key);
            }
        }
        let e = load_case(&shipped_case(), &[format!("{}=no-such-choice", row.key)])
            .expect_err("an unknown word is refused")
            .to_string();
        // serde: "unknown variant `x`, expected `a` or `b`" (or "expected one of `a`, `b`, `c`"),
        // in the enum's order, then the key (" in `model.stress`").
        let expected = e
            .split_once("`, expected ")
            .unwrap_or_else(|| panic!("{}: `{e}` lists no choices", row.key))
            .1;
        let expected = expected.split(" in `").next().unwrap_or(expected);
        let mut listed: Vec<&str> = expected.split('`').skip(1).step_by(2).collect();
        let mut choices = choices.to_vec();
        listed.sort_unstable();
        choices.sort_unstable();
        assert_eq!(listed, choices, "{}: serde says `{e}`", row.key);
    }
}
