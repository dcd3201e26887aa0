//! The renderers of the key table: `docs/cases.md`'s key tables and the `fluidbed new` template
//! (`src/new_case.toml`), with the default and range texts they share.

use super::{lookup, Example, Key, Kind, DEFAULT_LINE_POINTS, KEYS, SECTIONS};

/// A TOML value as the page and the template write it: small reals in exponent form (`2e-4`),
/// other reals with their decimal point (`1.0`), so the text reads back as the same type.
pub fn toml_text(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(f) if *f != 0.0 && f.abs() < 1e-3 => format!("{f:e}"),
        toml::Value::Float(f) => format!("{f:?}"),
        other => other.to_string(),
    }
}

/// A key's default as the page writes it: `required`, the serde default as TOML, or what unset
/// means. Read from serde (the defaulted case), so it cannot drift from the schema.
pub fn default_text(key: &Key) -> String {
    let (required, defaults) = crate::io::case::overrides::required_and_defaults();
    let unset = |k: &Key| match k.unset {
        "" => "unset".to_string(),
        means => format!("unset: {means}"),
    };
    match key.section_and_leaf() {
        // No probe exists by default; a probe's only default is its line's point count.
        ("probe", "name") => "required".into(),
        ("probe", "points") => format!("`{DEFAULT_LINE_POINTS}`"),
        ("probe", _) => unset(key),
        _ if lookup(&required, key.key).is_some() => "required".into(),
        _ => match lookup(&defaults, key.key) {
            Some(v) => format!("`{}`", toml_text(v)),
            None => unset(key),
        },
    }
}

/// A key's valid range as the page writes it: its bounds, choices and the rule in words.
pub fn range_text(key: &Key) -> String {
    let values = match (key.kind, key.bounds) {
        (Kind::Integer, Some(b)) => format!("`{}`", b.count_text()),
        (_, Some(b)) => format!("`{}`", b.text()),
        (Kind::Choice(choices), None) => {
            let quoted: Vec<String> = choices.iter().map(|c| format!("`\"{c}\"`")).collect();
            quoted.join(", ")
        }
        (Kind::Bool, None) => "`true`, `false`".into(),
        _ => String::new(),
    };
    // A list of words takes its rule after a semicolon, so the rule does not read as a word.
    let separator = if matches!(key.kind, Kind::Choice(_) | Kind::Bool) {
        "; "
    } else {
        ", "
    };
    match (values.is_empty(), key.rule.is_empty()) {
        (_, true) => values,
        (true, false) => key.rule.to_string(),
        (false, false) => format!("{values}{separator}{}", key.rule),
    }
}

/// The line that marks the start of the generated key tables in `docs/cases.md`.
pub const REFERENCE_BEGIN: &str =
    "<!-- generated from src/io/case/schema/keys.rs: FLUIDBED_BLESS=1 cargo test --release --test case_reference -->";
/// The line after them.
pub const REFERENCE_END: &str = "<!-- end generated -->";

/// The key tables of `docs/cases.md`, between (and with) the two marker lines.
pub fn render_reference() -> String {
    let cell = |s: &str| s.replace('|', "\\|");
    let mut out = format!("{REFERENCE_BEGIN}\n");
    for section in SECTIONS {
        out.push_str(&format!("\n## {}\n\n", section.heading));
        if !section.intro.is_empty() {
            out.push_str(&format!("{}\n\n", section.intro));
        }
        out.push_str("| key | type | unit | default | valid range | what it does |\n");
        out.push_str("|---|---|---|---|---|---|\n");
        for key in KEYS
            .iter()
            .filter(|k| k.section_and_leaf().0 == section.name)
        {
            out.push_str(&format!(
                "| `{}` | {} | {} | {} | {} | {} |\n",
                key.key,
                cell(key.kind.name()),
                key.unit,
                cell(&default_text(key)),
                cell(&range_text(key)),
                cell(&format!("{}{}", key.what, key.more))
            ));
        }
    }
    out.push('\n');
    out.push_str(REFERENCE_END);
    out.push('\n');
    out
}

/// `page` with its generated part replaced by [`render_reference`]; None without the markers.
pub fn splice_reference(page: &str) -> Option<String> {
    let start = page.find(REFERENCE_BEGIN)?;
    let end = page[start..].find(REFERENCE_END)? + start + REFERENCE_END.len();
    let end = end + usize::from(page[end..].starts_with('\n'));
    Some(format!(
        "{}{}{}",
        &page[..start],
        render_reference(),
        &page[end..]
    ))
}

const TEMPLATE_HEAD: &str = "\
# A fluidbed case, written by `fluidbed new`: every key with its default (or a working value)
# and what it does. SI units throughout. The full reference, with every valid range, is
# docs/cases.md. Check it with `fluidbed check FILE`, run it with `fluidbed run FILE`.
#
# As written: a freely bubbling bed of 700 um glass at 0.62 m/s (the shipped
# cases/hernandez_bubbling.toml at a third of its cells and 8 % of its parcels).
";

/// The template's probes: a lateral line and a point, inside its 0.5 m × 0.7 m column.
const TEMPLATE_PROBES: &str = "
# Probes, any number: a point (`at`) or a line (`from`, `to`, `points`, default 50), in m.
[[probe]]
name = \"lateral_0.25m\"            # names probes/<name>.csv and probes/<name>_profile.csv
from = [0.0, 0.25]
to = [0.5, 0.25]
points = 30

[[probe]]
name = \"centre\"
at = [0.25, 0.1]
";

/// `text` padded to the template's comment column, then `# comment`, the comment wrapped onto
/// further lines at that column to keep lines readable in an 100-column editor.
fn commented_line(text: &str, comment: &str) -> String {
    const COLUMN: usize = 34;
    const WIDTH: usize = 100;
    let pad = COLUMN.saturating_sub(text.chars().count()).max(2);
    let mut out = format!("{text}{}#", " ".repeat(pad));
    let mut width = out.chars().count();
    for word in comment.split(' ') {
        let first = out.ends_with('#');
        if !first && width + 1 + word.chars().count() > WIDTH {
            out.push_str(&format!("\n{}#", " ".repeat(COLUMN)));
            width = COLUMN + 1;
        }
        out.push(' ');
        out.push_str(word);
        width += 1 + word.chars().count();
    }
    out.push('\n');
    out
}

/// The case `fluidbed new` writes (`src/new_case.toml`): every key outside `[[probe]]` with its
/// example or default and its unit and one line on what it does, then two probes.
pub fn render_template() -> String {
    let (_, defaults) = crate::io::case::overrides::required_and_defaults();
    let mut out = TEMPLATE_HEAD.to_string();
    for section in SECTIONS.iter().filter(|s| s.name != "probe") {
        out.push('\n');
        if !section.name.is_empty() {
            let header = format!("[{}]", section.name);
            match section.template_comment {
                "" => out.push_str(&format!("{header}\n")),
                c => out.push_str(&commented_line(&header, c)),
            }
        }
        for line in section.template_note.lines() {
            out.push_str(&format!("# {line}\n"));
        }
        for key in KEYS
            .iter()
            .filter(|k| k.section_and_leaf().0 == section.name)
        {
            let leaf = key.section_and_leaf().1;
            // Counts need no unit in the comment: `what` names them.
            let comment = match key.unit {
                "–" | "cells" | "steps" => key.what.to_string(),
                unit => format!("{unit}, {}", key.what),
            };
            let line = match key.example {
                Example::Value(v) => format!("{leaf} = {v}"),
                Example::Commented(v) => format!("# {leaf} = {v}"),
                Example::Default => {
                    let v = lookup(&defaults, key.key)
                        .unwrap_or_else(|| panic!("{}: no default for the template", key.key));
                    format!("{leaf} = {}", toml_text(v))
                }
            };
            let comment = match key.kind {
                Kind::Choice(choices) => {
                    let quoted: Vec<String> = choices.iter().map(|c| format!("\"{c}\"")).collect();
                    let (last, rest) = quoted.split_last().expect("a choice of at least one");
                    format!("{comment}: {} or {last}", rest.join(", "))
                }
                _ => comment,
            };
            let comment = match (key.example, key.unset) {
                (Example::Commented(_), means) if !means.is_empty() => {
                    format!("{comment}; unset: {}", means.replace('`', ""))
                }
                _ => comment,
            };
            out.push_str(&commented_line(&line, &comment));
        }
    }
    out.push_str(TEMPLATE_PROBES);
    out
}
