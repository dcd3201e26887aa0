//! The case key reference: one row per key a case file accepts (the `[[probe]]` members as
//! `probe.<key>`), with its type, SI unit, valid range and what it does. `docs/cases.md`'s key
//! tables and the `fluidbed new` template (`src/new_case.toml`) are rendered from it
//! ([`render_reference`], [`render_template`]), defaults are read from serde
//! ([`default_text`]), and `validate` reads every simple numeric range from [`bounds`], so each
//! fact is written once. `tests/case_reference.rs` holds the committed files to the rendering
//! and this table to the keys serde accepts.
//!
//! Here: the row and table types and the lookups; `keys.rs`: the rows ([`KEYS`]);
//! `render.rs`: the page and template renderers.

use super::validate::bound_text;

mod keys;
mod render;

pub use keys::KEYS;
pub use render::{
    default_text, range_text, render_reference, render_template, splice_reference, toml_text,
    REFERENCE_BEGIN, REFERENCE_END,
};

/// What a key holds, as a case file writes it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// A real number (a float; an integer is taken as the same number).
    Real,
    /// A non-negative whole number.
    Integer,
    /// `true` or `false`.
    Bool,
    /// Free text in quotes.
    Text,
    /// One of the listed words, in quotes.
    Choice(&'static [&'static str]),
    /// A point `[x, y]` (m).
    Point,
}

impl Kind {
    /// The type as the reference page names it.
    pub fn name(&self) -> &'static str {
        match self {
            Kind::Real => "number",
            Kind::Integer => "integer",
            Kind::Bool => "true/false",
            Kind::Text => "text",
            Kind::Choice(_) => "choice",
            Kind::Point => "[x, y]",
        }
    }
}

/// A simple numeric range `[lo, hi]`, or `(lo, hi]` when `lo_open`: what validation enforces
/// for the key (and its error message prints).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bounds {
    pub lo: f64,
    pub hi: f64,
    pub lo_open: bool,
}

impl Bounds {
    pub fn contains(&self, v: f64) -> bool {
        v.is_finite()
            && (if self.lo_open {
                v > self.lo
            } else {
                v >= self.lo
            })
            && v <= self.hi
    }
    /// `[lo, hi]` or `(lo, hi]`, the bounds as the error messages print them.
    pub fn text(&self) -> String {
        let open = if self.lo_open { "(" } else { "[" };
        format!("{open}{}, {}]", bound_text(self.lo), bound_text(self.hi))
    }
    /// `[lo, hi]` of a count, every digit kept (`bed.parcels`' 16609443 is not 1.66094e7).
    pub fn count_text(&self) -> String {
        format!("[{}, {}]", self.lo as u64, self.hi as u64)
    }
}

const fn closed((lo, hi): (f64, f64)) -> Bounds {
    Bounds {
        lo,
        hi,
        lo_open: false,
    }
}
const fn above((lo, hi): (f64, f64)) -> Bounds {
    Bounds {
        lo,
        hi,
        lo_open: true,
    }
}

/// What `fluidbed new` writes for a key.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Example {
    /// The serde default.
    Default,
    /// This TOML value: the template's working bed differs from the default (or the key has
    /// none).
    Value(&'static str),
    /// A commented-out line with this value: the key defaults to unset.
    Commented(&'static str),
}

/// One case key.
#[derive(Clone, Copy, Debug)]
pub struct Key {
    /// Dotted name as `--set` takes it (`gas.density`); `probe.<key>` for a `[[probe]]` member.
    pub key: &'static str,
    pub kind: Kind,
    /// SI unit, `–` for none.
    pub unit: &'static str,
    /// The simple numeric range validation enforces, read from here by `validate`.
    pub bounds: Option<Bounds>,
    /// What else validation asks of the value, in words (after the bounds, or on its own).
    pub rule: &'static str,
    /// What the key does, in one line (the template's comment and the page's first words).
    pub what: &'static str,
    /// More for the reference page, appended to `what` as written (starts with its own `;`,
    /// `:` or ` (`).
    pub more: &'static str,
    /// What an unset optional key means (the reference's default column).
    pub unset: &'static str,
    pub example: Example,
}

const fn key(key: &'static str, kind: Kind, unit: &'static str, what: &'static str) -> Key {
    Key {
        key,
        kind,
        unit,
        bounds: None,
        rule: "",
        what,
        more: "",
        unset: "",
        example: Example::Default,
    }
}

impl Key {
    const fn bounds(self, bounds: Bounds) -> Key {
        Key {
            bounds: Some(bounds),
            ..self
        }
    }
    const fn rule(self, rule: &'static str) -> Key {
        Key { rule, ..self }
    }
    const fn more(self, more: &'static str) -> Key {
        Key { more, ..self }
    }
    const fn unset(self, unset: &'static str) -> Key {
        Key { unset, ..self }
    }
    const fn example(self, value: &'static str) -> Key {
        Key {
            example: Example::Value(value),
            ..self
        }
    }
    const fn commented(self, value: &'static str) -> Key {
        Key {
            example: Example::Commented(value),
            ..self
        }
    }
    /// The table (`gas`, `probe`; "" at the top level) and the key within it.
    pub fn section_and_leaf(&self) -> (&'static str, &'static str) {
        self.key.rsplit_once('.').unwrap_or(("", self.key))
    }
}

/// One table of a case file.
#[derive(Clone, Copy, Debug)]
pub struct Section {
    /// The table's name ("" for the top level).
    pub name: &'static str,
    /// The reference page's heading.
    pub heading: &'static str,
    /// A paragraph under the heading ("" for none).
    pub intro: &'static str,
    /// The template's comment on the table's header line.
    pub template_comment: &'static str,
    /// Comment lines the template writes before the table's keys.
    pub template_note: &'static str,
}

const fn section(name: &'static str, heading: &'static str) -> Section {
    Section {
        name,
        heading,
        intro: "",
        template_comment: "",
        template_note: "",
    }
}

/// The tables in the order of the page and the template.
pub const SECTIONS: &[Section] = &[
    section("", "Top level"),
    Section {
        template_comment: "required: the column and its grid",
        ..section("domain", "`[domain]`: column and grid")
    },
    section("gas", "`[gas]`: gas properties and inflow"),
    Section {
        template_comment: "diameter and density are required",
        ..section("particles", "`[particles]`: particle properties and walls")
    },
    Section {
        template_comment: "required: the initial load, a region filled uniformly",
        ..section("bed", "`[bed]`: the initial particle load")
    },
    Section {
        template_note: "The packing limiter (all models) and the MP-PIC stress: Ps = 100 Pa and \
        eps_s = 0.01, as the\nshipped cases (the defaults, 10 Pa and 1e-7, make \
        the time step collapse in a packed bed).",
        ..section("model", "`[model]`: solid stress model")
    },
    section(
        "numerics",
        "`[numerics]`: time stepping and the pressure solve",
    ),
    section("output", "`[output]`: what to write and how long to run"),
    Section {
        template_comment: "time averages (paper eq. 13-15)",
        ..section(
            "statistics",
            "`[statistics]`: time averages (paper eq. 13–15)",
        )
    },
    Section {
        intro: "Each `[[probe]]` table is one probe: a point (`at`) or a line (`from`, `to`, \
        `points`). Each\nwrites `probes/<name>.csv` at every output and \
        `probes/<name>_profile.csv` (the time-averaged\nprofile) at the end.",
        ..section("probe", "`[[probe]]`: points and lines (any number)")
    },
];

/// Points of a line probe without `points` (`Probe::sampler`).
pub const DEFAULT_LINE_POINTS: usize = 50;

/// The row of `key`. Panics on a key the table does not have: a call with a misspelt key fails
/// the first test that validates a case.
pub fn spec(key: &str) -> &'static Key {
    KEYS.iter().find(|k| k.key == key).unwrap_or_else(|| {
        panic!("{key} is not in the case key table (src/io/case/schema/keys.rs)")
    })
}

/// The simple range validation enforces for `key`. Panics where the table gives none.
pub fn bounds(key: &str) -> Bounds {
    spec(key)
        .bounds
        .unwrap_or_else(|| panic!("{key} has no simple range in src/io/case/schema/keys.rs"))
}

/// The value at a dotted key of a TOML document.
fn lookup<'a>(v: &'a toml::Value, key: &str) -> Option<&'a toml::Value> {
    key.split('.').try_fold(v, |v, part| v.get(part))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_are_unique_and_in_a_section() {
        for (i, k) in KEYS.iter().enumerate() {
            assert!(KEYS[..i].iter().all(|o| o.key != k.key), "{} twice", k.key);
            let section = k.section_and_leaf().0;
            assert!(SECTIONS.iter().any(|s| s.name == section), "{}", k.key);
        }
    }

    #[test]
    fn defaults_read_from_serde() {
        assert_eq!(default_text(spec("gas.density")), "`1.225`");
        assert_eq!(default_text(spec("numerics.dt_max")), "`2e-4`");
        assert_eq!(default_text(spec("domain.nx")), "required");
        assert_eq!(default_text(spec("model.stress")), "`\"ktgf-stress\"`");
        assert_eq!(
            default_text(spec("gas.jet_center")),
            "unset: the middle of the column"
        );
    }

    #[test]
    fn ranges_print_as_the_errors_do() {
        assert_eq!(range_text(spec("model.g0_max")), "`(1, 1e7]`");
        assert_eq!(range_text(spec("particles.diameter")), "`[1e-6, 0.1]`");
        assert_eq!(
            range_text(spec("numerics.convection")),
            "`\"upwind\"`, `\"van-leer\"`"
        );
    }
}
