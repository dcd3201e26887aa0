//! Loading a case file with command-line overrides (`--set section.key=value`): the key list
//! comes from the schema itself, so a new field is settable without touching this file, and
//! every failure is one line that names the file or the override and the nearest valid key.

use super::{one_line, Case, CaseError};
use std::path::Path;

/// Keys the schema accepts that a defaulted case does not serialize: `Option` fields default to
/// `None`, and TOML has no null, so they are missing from [`schema`]'s template. Each comes with a
/// sample value of its type. Add a new optional field here, or `--set` will reject it.
fn optional_keys() -> Vec<(&'static str, toml::Value)> {
    vec![
        ("gas.jet_center", toml::Value::Float(0.0)),
        ("gas.jet_ramp_time", toml::Value::Float(0.0)),
        ("statistics.bubble_threshold", toml::Value::Float(0.0)),
    ]
}

/// The smallest case text that deserializes: only the required fields, all zero. Everything else
/// comes from the serde defaults, so a newly added defaulted field joins the key list by itself.
const TEMPLATE_CASE: &str = "
name = \"\"
[domain]
width = 0.0
height = 0.0
depth = 0.0
nx = 0
ny = 0
[particles]
diameter = 0.0
density = 0.0
[bed]
height = 0.0
solids_fraction = 0.0
parcels = 0
";

/// The required keys (as written in [`TEMPLATE_CASE`]) and every key's serde default (the
/// defaulted case serialized), for the key reference (`schema::default_text`): read from serde, a
/// documented default cannot drift from the one a case gets.
pub(super) fn required_and_defaults() -> (toml::Value, toml::Value) {
    let required = toml::from_str(TEMPLATE_CASE).expect("TEMPLATE_CASE is TOML");
    let template = Case::from_toml_str(TEMPLATE_CASE).expect("TEMPLATE_CASE must deserialize");
    let defaults = toml::Value::try_from(&template).expect("a Case serializes to TOML");
    (required, defaults)
}

/// Every valid dotted key with a sample value of its type (the type an override must have).
fn schema() -> Vec<(String, toml::Value)> {
    let template = Case::from_toml_str(TEMPLATE_CASE).expect("TEMPLATE_CASE must deserialize");
    let value = toml::Value::try_from(&template).expect("a Case serializes to TOML");
    let mut keys = Vec::new();
    flatten("", &value, &mut keys);
    for (k, v) in optional_keys() {
        if !keys.iter().any(|(known, _)| known == k) {
            keys.push((k.to_string(), v));
        }
    }
    keys
}

/// Depth-first list of the leaves of a TOML table as (dotted key, value).
fn flatten(prefix: &str, value: &toml::Value, out: &mut Vec<(String, toml::Value)>) {
    match value {
        toml::Value::Table(t) => {
            for (k, v) in t {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&key, v, out);
            }
        }
        leaf => out.push((prefix.to_string(), leaf.clone())),
    }
}

/// All keys a case file or `--set` accepts, dotted (`particles.restitution`, `name`, ...).
pub fn valid_keys() -> Vec<String> {
    schema().into_iter().map(|(k, _)| k).collect()
}

/// The valid key closest to `query`. Distance is the edit distance (Levenshtein, over chars) of
/// the whole dotted key, or, if smaller, that of the last segment plus 2: a right key in the
/// wrong (or no) section, like `bed.restitution` or `restitution`, still finds
/// `particles.restitution`. Ties go to the first key in `keys`.
pub fn nearest_key<'a>(query: &str, keys: &'a [String]) -> Option<&'a str> {
    let leaf = |s: &str| s.rsplit('.').next().unwrap_or(s).to_string();
    let q_leaf = leaf(query);
    keys.iter()
        .min_by_key(|k| {
            strsim::levenshtein(query, k).min(strsim::levenshtein(&q_leaf, &leaf(k)) + 2)
        })
        .map(String::as_str)
}

/// Parse the text after `=` of an override as a TOML value of the type `expected` has. Bare
/// words (`ktgf-pressure`) are strings; an integer is accepted where a float is expected.
fn parse_override_value(
    key: &str,
    raw: &str,
    expected: &toml::Value,
) -> Result<toml::Value, String> {
    use toml::Value as V;
    let raw = raw.trim();
    let parsed = format!("v = {raw}")
        .parse::<toml::Table>()
        .ok()
        .filter(|t| t.len() == 1)
        .and_then(|mut t| t.remove("v"))
        .unwrap_or_else(|| V::String(raw.to_string()));
    match (expected, parsed) {
        (V::String(_), V::String(s)) => Ok(V::String(s)),
        // A string key takes the text as written: `--set name=2024-01-01` is a name, not a date.
        (V::String(_), _) => Ok(V::String(raw.to_string())),
        (V::Float(_), V::Float(f)) => Ok(V::Float(f)),
        (V::Float(_), V::Integer(i)) => Ok(V::Float(i as f64)),
        (V::Float(_), _) => Err(format!("{key} expects a number")),
        (V::Integer(_), V::Integer(i)) => Ok(V::Integer(i)),
        (V::Integer(_), _) => Err(format!("{key} expects an integer")),
        (V::Boolean(_), V::Boolean(b)) => Ok(V::Boolean(b)),
        (V::Boolean(_), _) => Err(format!("{key} expects true or false")),
        (_, other) => Ok(other),
    }
}

/// The key of a `KEY=VALUE` override, trimmed (None without `=`).
fn override_key(spec: &str) -> Option<&str> {
    spec.split_once('=').map(|(k, _)| k.trim())
}

/// Apply one `section.key=value` override to a parsed case file.
fn apply_override(
    root: &mut toml::Value,
    spec: &str,
    schema: &[(String, toml::Value)],
) -> Result<(), CaseError> {
    let err = |why: String| CaseError(format!("--set {spec}: {why}"));
    let Some((key, raw)) = spec.split_once('=') else {
        return Err(err(
            "expected KEY=VALUE, e.g. particles.restitution=0.99".into()
        ));
    };
    let key = key.trim();
    let Some((_, expected)) = schema.iter().find(|(k, _)| k == key) else {
        let keys: Vec<String> = schema.iter().map(|(k, _)| k.clone()).collect();
        let near = nearest_key(key, &keys).unwrap_or("?");
        return Err(err(format!(
            "unknown key `{key}` (nearest valid key: `{near}`)"
        )));
    };
    let value = parse_override_value(key, raw, expected).map_err(err)?;
    let mut table = root.as_table_mut().expect("a case file parses to a table");
    let mut parts: Vec<&str> = key.split('.').collect();
    let leaf = parts.pop().expect("split yields at least one part");
    for part in parts {
        let entry = table
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(Default::default()));
        table = entry.as_table_mut().ok_or_else(|| {
            err(format!(
                "`{part}` in the case file is not a table, so `{key}` cannot be set"
            ))
        })?;
    }
    table.insert(leaf.to_string(), value);
    Ok(())
}

/// Turn integers into floats wherever the schema expects a float (`restitution = 1`), so the
/// deserialized case does not depend on serde's integer-to-float leniency.
fn normalize_floats(root: &mut toml::Value, schema: &[(String, toml::Value)]) {
    for (key, sample) in schema {
        if !matches!(sample, toml::Value::Float(_)) {
            continue;
        }
        let mut node = Some(&mut *root);
        for part in key.split('.') {
            node = node
                .and_then(|n| n.as_table_mut())
                .and_then(|t| t.get_mut(part));
        }
        if let Some(v) = node {
            if let toml::Value::Integer(i) = *v {
                *v = toml::Value::Float(i as f64);
            }
        }
    }
}

/// A TOML error as "line L, column C: message" on one line.
fn toml_error_line(text: &str, e: &toml::de::Error) -> String {
    let msg = one_line(e.message());
    match e.span() {
        Some(span) => {
            let before = &text[..span.start.min(text.len())];
            let line = before.matches('\n').count() + 1;
            let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
            format!("line {line}, column {column}: {msg}")
        }
        None => msg,
    }
}

/// For serde's "unknown field `x`": the nearest valid key (or section, when `x` is a section
/// name) to the offending dotted key of the file.
fn unknown_field_hint(
    msg: &str,
    file: &toml::Value,
    schema: &[(String, toml::Value)],
) -> Option<String> {
    let field = msg.strip_prefix("unknown field `")?.split('`').next()?;
    let mut present = Vec::new();
    flatten("", file, &mut present);
    // The offending key, cut after the unknown segment: `partcles`, or `particles.diamter`.
    let culprit = present.into_iter().find_map(|(k, _)| {
        if schema.iter().any(|(s, _)| *s == k) {
            return None;
        }
        let parts: Vec<&str> = k.split('.').collect();
        let depth = parts.iter().position(|p| *p == field)? + 1;
        Some((parts[..depth].join("."), depth))
    })?;
    let (culprit, depth) = culprit;
    // Compare against valid keys cut to the same depth (sections for a misspelt section).
    let mut candidates: Vec<String> = Vec::new();
    for (k, _) in schema {
        let cut: Vec<&str> = k.split('.').take(depth).collect();
        if cut.len() == depth && !candidates.contains(&cut.join(".")) {
            candidates.push(cut.join("."));
        }
    }
    Some(format!(
        " (`{culprit}`: did you mean `{}`?)",
        nearest_key(&culprit, &candidates)?
    ))
}

/// Name the override behind an error about one of the overridden keys, as the user wrote it
/// (`shown`: the `--set` text, or the flag that stands for it, e.g. `--end-time 2`).
fn blame_override(msg: String, overrides: &[(String, String)]) -> String {
    match overrides
        .iter()
        .rev()
        .find(|(o, _)| override_key(o).is_some_and(|k| !k.is_empty() && msg.contains(k)))
    {
        Some((_, shown)) => format!("{msg} (set on the command line: {})", shown.trim()),
        None => msg,
    }
}

/// Read a case file, apply `section.key=value` overrides in order, deserialize and validate.
///
/// Every error is one line that names the file (or the override) and the key: a read failure
/// gives the OS error, a TOML error its line and column, an unknown key the nearest valid key.
pub fn load_case(path: &Path, overrides: &[String]) -> Result<Case, CaseError> {
    let shown: Vec<(String, String)> = overrides.iter().map(|o| (o.clone(), o.clone())).collect();
    load_case_shown(path, &shown)
}

/// [`load_case`] with each override paired with how the user gave it, so an error about a value
/// that came from a flag (`--end-time`) names the flag, not a `--set` the user never wrote.
pub fn load_case_shown(path: &Path, overrides: &[(String, String)]) -> Result<Case, CaseError> {
    let text = match std::fs::read_to_string(path) {
        Ok(text) => text,
        // `cases/NAME.toml` or `NAME` where there is no such file: the copy the binary ships.
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            match super::shipped::for_path(path) {
                Some((file, text)) => {
                    return load_case_text(text, &format!("{file} (shipped)"), overrides);
                }
                None => {
                    return Err(CaseError(format!(
                        "cannot read case file {}: {e}",
                        path.display()
                    )))
                }
            }
        }
        Err(e) => {
            return Err(CaseError(format!(
                "cannot read case file {}: {e}",
                path.display()
            )))
        }
    };
    load_case_text(&text, &path.display().to_string(), overrides)
}

/// [`load_case_shown`] for a case's text, named `shown` in errors (a file, or a shipped case).
pub fn load_case_text(
    text: &str,
    shown: &str,
    overrides: &[(String, String)],
) -> Result<Case, CaseError> {
    let file = toml::from_str::<toml::Table>(text)
        .map(toml::Value::Table)
        .map_err(|e| CaseError(format!("{shown}: {}", toml_error_line(text, &e))))?;
    let schema = schema();
    let mut merged = file.clone();
    for (spec, _) in overrides {
        apply_override(&mut merged, spec, &schema)?;
    }
    normalize_floats(&mut merged, &schema);
    let case: Case = match merged.try_into() {
        Ok(case) => case,
        Err(merged_err) => {
            // If the file alone is wrong, report it with its line number; otherwise an override
            // broke it (e.g. a negative integer for an unsigned key), so name the override.
            if let Err(e) = toml::from_str::<Case>(text) {
                let hint = unknown_field_hint(e.message(), &file, &schema).unwrap_or_default();
                return Err(CaseError(format!(
                    "{shown}: {}{hint}",
                    toml_error_line(text, &e)
                )));
            }
            let msg = format!("{shown}: {}", one_line(&merged_err.to_string()));
            return Err(CaseError(blame_override(msg, overrides)));
        }
    };
    case.validate()
        .map_err(|e| CaseError(blame_override(format!("{shown}: {e}"), overrides)))?;
    Ok(case)
}

#[cfg(test)]
mod tests {
    use super::super::test_support::{base_text, load};
    use super::*;
    use crate::io::case::StressModel;

    #[test]
    fn template_covers_every_section() {
        let keys = valid_keys();
        for k in [
            "name",
            "domain.nx",
            "gas.jet_center",
            "particles.restitution",
            "bed.seed",
            "model.stress",
            "numerics.cg_tolerance",
            "output.snapshots",
        ] {
            assert!(keys.iter().any(|x| x == k), "{k} missing from {keys:?}");
        }
        assert_eq!(keys.iter().filter(|k| *k == "gas.jet_center").count(), 1);
    }

    #[test]
    fn nearest_key_ranks_by_edit_distance() {
        let keys = |k: &[&str]| k.iter().map(|s| s.to_string()).collect::<Vec<_>>();
        // kitten: mitten 1 edit, kitchen 2, sitting 3.
        let words = keys(&["sitting", "kitchen", "mitten"]);
        assert_eq!(nearest_key("kitten", &words), Some("mitten"));
        assert_eq!(nearest_key("kitchen", &words), Some("kitchen"));
        // Distance counts chars, not bytes: `µ` is one char (two bytes) from `m`.
        assert_eq!(nearest_key("µ", &keys(&["ab", "m"])), Some("m"));
        // Ties go to the first key; no keys, no suggestion.
        assert_eq!(nearest_key("ab", &keys(&["ax", "ay"])), Some("ax"));
        assert_eq!(nearest_key("", &keys(&["abc"])), Some("abc"));
        assert_eq!(nearest_key("x", &[]), None);
        // The right leaf under another section costs 2, less than rewriting the section.
        let dotted = keys(&["abc.kex", "q.key"]);
        assert_eq!(nearest_key("xyz.key", &dotted), Some("q.key"));
    }

    #[test]
    fn nearest_key_suggestions() {
        let keys = valid_keys();
        assert_eq!(
            nearest_key("particles.diamter", &keys),
            Some("particles.diameter")
        );
        assert_eq!(
            nearest_key("partcles.restitution", &keys),
            Some("particles.restitution")
        );
        assert_eq!(
            nearest_key("restitution", &keys),
            Some("particles.restitution")
        );
        assert_eq!(
            nearest_key("bed.restitution", &keys),
            Some("particles.restitution")
        );
        assert_eq!(nearest_key("model.stres", &keys), Some("model.stress"));
        assert_eq!(
            nearest_key("output.endtime", &keys),
            Some("output.end_time")
        );
    }

    #[test]
    fn override_values_parse_by_expected_type() {
        use toml::Value as V;
        let f = V::Float(0.0);
        assert_eq!(parse_override_value("k", "1", &f), Ok(V::Float(1.0)));
        assert_eq!(parse_override_value("k", " 0.99 ", &f), Ok(V::Float(0.99)));
        assert_eq!(parse_override_value("k", "1e-3", &f), Ok(V::Float(1e-3)));
        assert!(parse_override_value("k", "abc", &f)
            .unwrap_err()
            .contains("expects a number"));
        let s = V::String(String::new());
        assert_eq!(
            parse_override_value("k", "ktgf-pressure", &s),
            Ok(V::String("ktgf-pressure".into()))
        );
        assert_eq!(
            parse_override_value("k", "\"quoted text\"", &s),
            Ok(V::String("quoted text".into()))
        );
        assert_eq!(
            parse_override_value("k", "42", &s),
            Ok(V::String("42".into()))
        );
        let i = V::Integer(0);
        assert_eq!(parse_override_value("k", "7", &i), Ok(V::Integer(7)));
        assert!(parse_override_value("k", "7.5", &i)
            .unwrap_err()
            .contains("expects an integer"));
        let b = V::Boolean(true);
        assert_eq!(
            parse_override_value("k", "false", &b),
            Ok(V::Boolean(false))
        );
        assert!(parse_override_value("k", "no", &b).is_err());
    }

    #[test]
    fn load_case_applies_overrides() {
        let c = load(
            base_text(),
            &[
                "particles.wall_restitution=1",
                "model.stress=ktgf-pressure",
                "output.end_time=2",
                "gas.jet_center=0.03",
                "output.snapshots=false",
                "bed.parcels=1000",
                "name=renamed",
            ],
        )
        .unwrap();
        assert_eq!(c.particles.wall_restitution, 1.0);
        assert_eq!(c.model.stress, StressModel::KtgfPressure);
        assert_eq!(c.output.end_time, 2.0);
        assert_eq!(c.gas.jet_center, Some(0.03));
        assert!(!c.output.snapshots);
        assert_eq!(c.bed.parcels, 1000);
        assert_eq!(c.name, "renamed");
        // Integers in the file where floats are expected load as floats.
        let c = load(
            &base_text().replace("density = 2660.0", "density = 2660"),
            &[],
        )
        .unwrap();
        assert_eq!(c.particles.density, 2660.0);
    }

    #[test]
    fn load_case_errors_are_one_line_and_name_the_problem() {
        let one = |r: Result<Case, CaseError>| {
            let e = r.unwrap_err().0;
            assert!(!e.contains('\n'), "{e}");
            e
        };
        let e = one(load(base_text(), &["particles.diamter=1e-3"]));
        assert!(
            e.contains("particles.diamter") && e.contains("`particles.diameter`"),
            "{e}"
        );
        let e = one(load(base_text(), &["particles.restitution=1.5"]));
        assert!(
            e.contains("particles.restitution")
                && e.contains("[0, 1]")
                && e.contains("command line"),
            "{e}"
        );
        let e = one(load(base_text(), &["model.stress=bogus"]));
        assert!(e.contains("model.stress") && e.contains("bogus"), "{e}");
        let e = one(load(base_text(), &["bed.parcels=-5"]));
        assert!(e.contains("bed.parcels"), "{e}");
        let e = one(load(base_text(), &["bed.parcels=20000000"]));
        assert!(
            e.contains("bed.parcels") && e.contains("16609443") && e.contains("fixed-point"),
            "{e}"
        );
        let e = one(load(base_text(), &["noequals"]));
        assert!(e.contains("KEY=VALUE"), "{e}");
        let e = one(load(&base_text().replace("diameter", "diamter"), &[]));
        assert!(
            e.contains("diamter")
                && e.contains("line 9")
                && e.contains("did you mean `particles.diameter`"),
            "{e}"
        );
        let e = one(load(&base_text().replace("[particles]", "[partcles]"), &[]));
        assert!(e.contains("`partcles`: did you mean `particles`?"), "{e}");
        let e = one(load("name = \"x\"\n[domain\n", &[]));
        assert!(e.contains("line 2"), "{e}");
        let e = one(load_case(Path::new("/nonexistent/case.toml"), &[]));
        assert!(e.contains("/nonexistent/case.toml"), "{e}");
    }
}
