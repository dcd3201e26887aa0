//! `docs/cases.md` against the schema: every key the case files accept is documented, the page
//! names no key that does not exist, each documented default is the schema's, and each simple
//! numeric range written `[a, b]` or `(a, b]` is the one validation enforces (a value just
//! outside it is refused naming the key, the bound itself accepted).

use fluidbed::case::{load_case, valid_keys, Case, Probe};
use std::collections::BTreeMap;
use std::path::Path;

/// The required keys only, at valid values: what every other key's default is read from. A new
/// required key makes this fail to parse, and so this test asks for it to be documented.
const MINIMAL: &str = "name = \"x\"\n[domain]\nwidth = 0.5\nheight = 0.7\ndepth = 0.01\n\
    nx = 10\nny = 14\n[particles]\ndiameter = 5e-4\ndensity = 2500.0\n\
    [bed]\nheight = 0.2\nsolids_fraction = 0.5\nparcels = 1000\n";

/// One documented row: key → (default cell, range cell), backticks stripped.
fn documented() -> BTreeMap<String, (String, String)> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/cases.md");
    let text = std::fs::read_to_string(&path).expect("docs/cases.md");
    let mut rows = BTreeMap::new();
    for line in text.lines().filter(|l| l.starts_with("| `")) {
        let cells: Vec<String> = line
            .trim_matches('|')
            .split(" | ")
            .map(|c| c.trim().replace('`', ""))
            .collect();
        assert!(cells.len() == 5, "a row of 5 cells: {line}");
        let previous = rows.insert(cells[0].clone(), (cells[2].clone(), cells[3].clone()));
        assert!(previous.is_none(), "{} documented twice", cells[0]);
    }
    rows
}

/// Every key a case accepts: the schema's (`--set`'s list) and a `[[probe]]` table's.
fn schema_keys() -> Vec<String> {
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
    // `probe` itself is the array of tables, documented by its members.
    let keys = valid_keys().into_iter().filter(|k| k != "probe");
    keys.chain(probe_keys).collect()
}

/// The value at a dotted key of a TOML document.
fn lookup<'a>(v: &'a toml::Value, key: &str) -> Option<&'a toml::Value> {
    key.split('.').try_fold(v, |v, part| v.get(part))
}

#[test]
fn every_key_is_documented_and_every_documented_key_exists() {
    let doc = documented();
    let keys = schema_keys();
    let missing: Vec<_> = keys.iter().filter(|k| !doc.contains_key(*k)).collect();
    assert!(missing.is_empty(), "not in docs/cases.md: {missing:?}");
    let unknown: Vec<_> = doc.keys().filter(|k| !keys.contains(k)).collect();
    assert!(
        unknown.is_empty(),
        "docs/cases.md names unknown keys: {unknown:?}"
    );
}

#[test]
fn documented_defaults_are_the_schema_defaults() {
    let required = toml::from_str::<toml::Value>(MINIMAL).unwrap();
    let case = Case::from_toml_str(MINIMAL).expect("MINIMAL is a whole case");
    let defaults = toml::Value::try_from(&case).unwrap();
    for (key, (default, _)) in documented() {
        if key.starts_with("probe.") {
            continue; // no probe exists by default; its `points` default is in Probe::sampler
        }
        let is_required = lookup(&required, &key).is_some();
        assert_eq!(
            default == "required",
            is_required,
            "{key}: default `{default}`"
        );
        match lookup(&defaults, &key) {
            _ if is_required => {}
            None => assert!(default.starts_with("unset"), "{key} has no default value"),
            Some(actual) => {
                let doc = toml::from_str::<toml::Value>(&format!("v = {default}"))
                    .unwrap_or_else(|e| panic!("{key}: default `{default}` is not TOML: {e}"));
                let doc = &doc["v"];
                // An integer written for a float key is the same number (as --set takes it).
                let same = match (doc, actual) {
                    (toml::Value::Integer(i), toml::Value::Float(f)) => *i as f64 == *f,
                    _ => doc == actual,
                };
                assert!(same, "{key}: docs say {default}, the schema {actual}");
            }
        }
    }
}

/// `[a, b]` or `(a, b]` with numeric ends: (lower, lower is open, upper).
fn simple_range(cell: &str) -> Option<(f64, bool, f64)> {
    let open = cell.starts_with('(');
    let inner = cell.strip_prefix(['[', '('])?.strip_suffix(']')?;
    let (a, b) = inner.split_once(", ")?;
    Some((a.parse().ok()?, open, b.parse().ok()?))
}

#[test]
fn documented_simple_ranges_are_enforced() {
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/hernandez_bubbling.toml");
    let is_int = |key: &str| {
        let c = load_case(&case, &[]).unwrap();
        let v = toml::Value::try_from(&c).unwrap();
        matches!(lookup(&v, key), Some(toml::Value::Integer(_)))
    };
    let load = |key: &str, value: f64, int: bool| {
        let v = if int {
            format!("{}", value as i64)
        } else {
            format!("{value:?}")
        };
        load_case(&case, &[format!("{key}={v}")]).map_err(|e| e.to_string())
    };
    let mut checked = 0;
    for (key, (_, range)) in documented() {
        let Some((lo, lo_open, hi)) = simple_range(&range) else {
            continue;
        };
        let int = is_int(&key);
        let step = if int { 1.0 } else { 1e-6 * hi.abs().max(1.0) };
        let below = if lo_open { lo } else { lo - step };
        for outside in [below, hi + step] {
            let e = load(&key, outside, int).expect_err(&format!("{key} = {outside} accepted"));
            assert!(
                e.contains(&key),
                "{key} = {outside}: `{e}` does not name the key"
            );
        }
        // The closed bounds are inside the key's range (another check may still refuse them
        // with the rest of the shipped case: theta_min = 1 leaves theta_max = 1 out of range).
        let bounds = if lo_open { vec![hi] } else { vec![lo, hi] };
        for bound in bounds {
            let r = load(&key, bound, int);
            let refused_by_name =
                |e: &String| e.contains(&format!("{key} = ")) && e.contains("out of range");
            let in_range = r.as_ref().map_or_else(|e| !refused_by_name(e), |_| true);
            assert!(in_range, "{key} = {bound}: {r:?}");
        }
        checked += 1;
    }
    assert!(
        checked >= 30,
        "only {checked} ranges parsed from docs/cases.md"
    );
}
