//! The case key reference: one row per key a case file accepts (the `[[probe]]` members as
//! `probe.<key>`), with its type, SI unit, valid range and what it does. `docs/cases.md`'s key
//! tables and the `fluidbed new` template (`src/new_case.toml`) are rendered from it
//! ([`render_reference`], [`render_template`]), defaults are read from serde
//! ([`default_text`]), and `validate` reads every simple numeric range from [`bounds`], so each
//! fact is written once. `tests/case_reference.rs` holds the committed files to the rendering
//! and this table to the keys serde accepts.

use super::validate::{
    bound_text, physical_ranges as pr, MAX_PACKING_REPEATS, MAX_PROJECTION_PASSES,
};
use crate::params::MAX_PARCELS;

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

const STRESS_MODELS: &[&str] = &["mppic", "ktgf-pressure", "ktgf-stress"];
const PRECONDITIONERS: &[&str] = &["multigrid", "jacobi"];
const PACKINGS: &[&str] = &["explicit", "implicit"];
const CONVECTIONS: &[&str] = &["upwind", "van-leer"];
// Bounds shared by several keys.
/// Cells of the grid in each direction.
const GRID_CELLS: (f64, f64) = (2.0, 8192.0);
/// Output and statistics times (s).
const TIMES: (f64, f64) = (0.0, 1e6);
/// Inflow and jet ramp and start times (s).
const RAMP_TIMES: (f64, f64) = (0.0, 1e3);
/// A share, coefficient or volume fraction.
const FRACTION: (f64, f64) = (0.0, 1.0);
/// A relative residual of a solve.
const TOLERANCE: (f64, f64) = (0.0, 0.1);

use Kind::{Bool, Choice, Integer, Point, Real, Text};

/// Every case key, in the order of the page and the template.
pub const KEYS: &[Key] = &[
    key(
        "name",
        Text,
        "–",
        "names the case; the default output folder is `out/<name>/`",
    )
    .rule("non-empty")
    .example("\"my_bed\""),
    key(
        "description",
        Text,
        "–",
        "free text, kept in the run's `case.toml`",
    )
    .rule("any text")
    .example("\"Freely bubbling pseudo-2D bed (edit me)\""),
    // [domain]
    key("domain.width", Real, "m", "column width (x)")
        .bounds(closed(pr::EXTENT))
        .example("0.5"),
    key(
        "domain.height",
        Real,
        "m",
        "column height (y); the top is a pressure outlet",
    )
    .bounds(closed(pr::EXTENT))
    .example("0.7"),
    key("domain.depth", Real, "m", "depth of the pseudo-2D bed")
        .bounds(closed(pr::DEPTH))
        .rule("at least `particles.diameter`")
        .more(" (sets cell volumes and the bed mass)")
        .example("0.005"),
    key("domain.nx", Integer, "cells", "cells across")
        .bounds(closed(GRID_CELLS))
        .example("30"),
    key("domain.ny", Integer, "cells", "cells up")
        .bounds(closed(GRID_CELLS))
        .example("42"),
    // [gas]
    key("gas.density", Real, "kg/m³", "gas density")
        .bounds(closed(pr::GAS_DENSITY))
        .more(" (the default: the paper's air)"),
    key("gas.viscosity", Real, "Pa s", "gas dynamic viscosity").bounds(closed(pr::GAS_VISCOSITY)),
    key(
        "gas.inlet_velocity",
        Real,
        "m/s",
        "uniform superficial inflow through the bottom",
    )
    .bounds(closed((0.0, 100.0)))
    .more("; 0 makes the bottom a closed wall")
    .example("0.62"),
    key(
        "gas.jet_velocity",
        Real,
        "m/s",
        "superficial velocity of a central jet; 0: no jet",
    )
    .bounds(closed((0.0, 500.0))),
    key("gas.jet_width", Real, "m", "jet width")
        .rule("0 … `domain.width`; > 0 when there is a jet"),
    key(
        "gas.jet_center",
        Real,
        "m",
        "jet centre, from the left wall",
    )
    .rule("the jet must lie inside [0, `domain.width`]")
    .unset("the middle of the column")
    .commented("0.25"),
    key(
        "gas.inflow_ramp_time",
        Real,
        "s",
        "the inflow ramps linearly from zero over this time",
    )
    .bounds(closed(RAMP_TIMES))
    .more(
        ", so a packed bed is not hit by twice its weight in drag at once (the jet with it, \
        unless `jet_start_time` / `jet_ramp_time` are set); 0 switches the ramp off",
    ),
    key(
        "gas.jet_start_time",
        Real,
        "s",
        "the jet opens at this time (background flow before)",
    )
    .bounds(closed(RAMP_TIMES))
    .more(
        ": until then its faces carry the background inflow, so the bed is fluidized first \
        (Kuipers' experiment); 0: the jet starts with the background",
    ),
    key(
        "gas.jet_ramp_time",
        Real,
        "s",
        "the opened jet ramps linearly to `jet_velocity` over this time",
    )
    .bounds(closed(RAMP_TIMES))
    .more(" (from the background); 0 switches it on at once")
    .unset("`gas.inflow_ramp_time`")
    .commented("0.02"),
    // [particles]
    key(
        "particles.diameter",
        Real,
        "m",
        "particle diameter (one size)",
    )
    .bounds(closed(pr::DIAMETER))
    .example("700e-6"),
    key(
        "particles.density",
        Real,
        "kg/m³",
        "particle material density",
    )
    .bounds(closed(pr::PARTICLE_DENSITY))
    .rule("above `gas.density`")
    .example("2500.0"),
    key(
        "particles.restitution",
        Real,
        "–",
        "particle–particle restitution coefficient e",
    )
    .bounds(closed(FRACTION))
    .rule("below 1 with the KTGF models")
    .more(" (paper: 0.9–0.99)"),
    key(
        "particles.wall_restitution",
        Real,
        "–",
        "normal restitution of parcels bouncing off walls",
    )
    .bounds(closed(FRACTION)),
    key(
        "particles.wall_tangential",
        Real,
        "–",
        "share of the tangential velocity kept in a wall bounce",
    )
    .bounds(closed(FRACTION))
    .more(" (1 = frictionless)"),
    key(
        "particles.specularity",
        Real,
        "–",
        "Johnson–Jackson specularity coefficient φ at the side walls",
    )
    .bounds(closed(FRACTION)),
    key("particles.packing_limit", Real, "–", "packing limit εmax").bounds(above(FRACTION)),
    // [bed]
    key(
        "bed.height",
        Real,
        "m",
        "height of the region filled with parcels, from `bottom`",
    )
    .rule("above 0, up to `domain.height` − `bed.bottom`")
    .example("0.3"),
    key(
        "bed.bottom",
        Real,
        "m",
        "lower edge of the filled region; 0 fills from the distributor",
    )
    .rule("0 up to (not at) `domain.height`; `bed.bottom` + `bed.height` at most `domain.height`"),
    key(
        "bed.solids_fraction",
        Real,
        "–",
        "solids volume fraction of the filled region",
    )
    .bounds(above(FRACTION))
    .rule("at most `particles.packing_limit`")
    .example("0.58"),
    key("bed.parcels", Integer, "–", "number of parcels")
        .bounds(closed((1.0, MAX_PARCELS as f64)))
        .rule("and at least one real particle per parcel")
        .more("; real particles per parcel follow from the bed mass")
        .example("20000"),
    key("bed.seed", Integer, "–", "seed of the placement jitter")
        .rule("any non-negative integer")
        .more(" (the same seed places the parcels the same way)"),
    // [model]
    key(
        "model.stress",
        Choice(STRESS_MODELS),
        "–",
        "the solid stress model",
    )
    .more(
        ": MP-PIC (Snider) isotropic stress, the KTGF solid pressure only, or the full KTGF \
        stress (pressure, shear and bulk viscosity; the paper's model)",
    ),
    key(
        "model.mppic_pressure",
        Real,
        "Pa",
        "MP-PIC stress constant Ps",
    )
    .bounds(closed((0.0, 1e6)))
    .example("100.0"),
    key(
        "model.mppic_exponent",
        Real,
        "–",
        "MP-PIC exponent (the paper's β in eq. 1)",
    )
    .bounds(closed((1.0, 10.0))),
    key(
        "model.mppic_epsilon",
        Real,
        "–",
        "MP-PIC denominator floor ε_s",
    )
    .bounds(above(TOLERANCE))
    .example("0.01"),
    key(
        "model.limiter_threshold",
        Real,
        "–",
        "the packing limiter switches on above this fraction of εmax",
    )
    .bounds(closed((0.5, 1.0)))
    .more(" (all models)"),
    key(
        "model.theta_min",
        Real,
        "m²/s²",
        "floor of the algebraic granular temperature",
    )
    .bounds(closed(FRACTION)),
    key(
        "model.theta_max",
        Real,
        "m²/s²",
        "cap of the algebraic granular temperature",
    )
    .rule("above `model.theta_min`, up to 10 000"),
    key(
        "model.g0_max",
        Real,
        "–",
        "cap of the radial distribution function g0",
    )
    .bounds(above((1.0, 1e7))),
    key(
        "model.free_path_limit",
        Bool,
        "–",
        "bound the kinetic viscosity's mean free path by the cell size",
    )
    .more(
        ": the KTGF mean free path dp/(6√2 εp), so nearly empty cells do not set Δt (false: \
        the paper's closure unbounded)",
    ),
    // [numerics]
    key("numerics.dt_max", Real, "s", "largest time step").bounds(closed(pr::DT_MAX)),
    key("numerics.cfl_gas", Real, "–", "gas Courant number bound").bounds(above(FRACTION)),
    key(
        "numerics.cfl_parcel",
        Real,
        "–",
        "parcel Courant number bound (cells per step)",
    )
    .bounds(above(FRACTION)),
    key(
        "numerics.cfl_stress",
        Real,
        "–",
        "Courant number bound on the solid-stress wave speed",
    )
    .bounds(above((0.0, 2.0))),
    key(
        "numerics.cg_tolerance",
        Real,
        "–",
        "relative residual at which the pressure solve stops",
    )
    .bounds(above(TOLERANCE)),
    key(
        "numerics.cg_max_iterations",
        Integer,
        "–",
        "iteration cap of the pressure solve",
    )
    .rule("at least 1")
    .more(" (a solve that hits it is counted in the warnings)"),
    key(
        "numerics.cg_check_interval",
        Integer,
        "–",
        "GPU: iterations between reads of the residual",
    )
    .rule("at least 1"),
    key(
        "numerics.cg_preconditioner",
        Choice(PRECONDITIONERS),
        "–",
        "preconditioner of the pressure solve",
    )
    .more(
        ": one multigrid V-cycle (about 8 iterations a step on the bubbling bed) or diagonal \
        scaling (about 350)",
    ),
    key(
        "numerics.sort_interval",
        Integer,
        "steps",
        "steps between parcel sorts by cell; 0: never",
    )
    .rule("any")
    .more(" (changes no result; speeds up the GPU scatter)"),
    key(
        "numerics.max_parcel_speed",
        Real,
        "m/s",
        "parcel speeds are capped here",
    )
    .bounds(above((0.0, 1e3)))
    .rule("at least the fastest inflow")
    .more(" (keeps the fixed-point momentum sums in range)"),
    key(
        "numerics.stress_min_solids_fraction",
        Real,
        "–",
        "below this solids fraction a cell exerts no solid stress",
    )
    .bounds(above(TOLERANCE)),
    key(
        "numerics.max_stress_acceleration",
        Real,
        "m/s²",
        "bound on |a_int| (explicit packing only)",
    )
    .rule("not range-checked")
    .more(
        ": turns the spike of a cell overshooting εmax into a steady push that relieves it \
        over a few steps",
    ),
    key(
        "numerics.packing",
        Choice(PACKINGS),
        "–",
        "how over-packing is prevented",
    )
    .more(
        ": the packing stress differentiated explicitly (bounded by the stress-wave and \
        packing-approach Δt limits), or the implicit packing correction (an SPD solve after \
        the scatter that moves parcels out of over-filled cells; no Δt limit of its own; the \
        shipped bubbling and jet beds use it; with `model.mppic_epsilon` near 0 it can \
        diverge at a few tens of parcels per cell)",
    ),
    key(
        "numerics.packing_tolerance",
        Real,
        "–",
        "relative residual at which the packing solve stops",
    )
    .bounds(above(TOLERANCE))
    .more(" (implicit packing)"),
    key(
        "numerics.packing_repeats",
        Integer,
        "–",
        "further corrections in a step leaving a cell past εmax + 0.005",
    )
    .bounds(closed((0.0, MAX_PACKING_REPEATS as f64)))
    .more(
        ": implicit packing, at most this many (solve, move, scatter); 0 corrects once a step. \
        Steps that need none cost nothing (summary.json `packing_correction.repeated`)",
    )
    .example("16"),
    key(
        "numerics.packing_repeat_velocity",
        Real,
        "–",
        "share of a repeat's correction velocity the parcels keep",
    )
    .bounds(closed(FRACTION))
    .more(
        ": implicit packing; the parcels move by all of it. 0 makes a repeat a correction of \
        positions only (the step's first correction already set the velocity), 1 treats a \
        repeat as the first correction, which kicks parcels to the Courant speed and sets \
        the short steps of the bubbling bed's start-up (docs/benchmarks.md, \"What sets the \
        steps that are not at `dt_max`\")",
    ),
    key(
        "numerics.packing_projection",
        Bool,
        "–",
        "guard at εmax by projecting the parcel velocities",
    )
    .rule("`true` needs `numerics.packing = \"implicit\"`")
    .more(
        ": before the parcels move, their new velocities are projected so that the move packs \
        no cell past εmax (the parcels moved and scattered give εp*; a solve for a potential \
        over the cells within 0.01 of εmax and those εp* puts past it pushes them apart), \
        and the implicit correction keeps none of its u_c as velocity (it fixes positions \
        only). With `model.limiter_threshold = 1` the KTGF models have no stress below εmax \
        but their own, as SPEC §2.4 asks (docs/decisions/0020). Ignored by `mppic`, whose \
        own stress is its guard",
    ),
    key(
        "numerics.packing_projection_passes",
        Integer,
        "–",
        "most passes of that projection in a step",
    )
    .bounds(closed((1.0, MAX_PROJECTION_PASSES as f64)))
    .more(
        ": the first removes every excess past εmax; a later one runs only while a cell is \
        still more than 0.005 past it, adding the last pass's push to the velocities and \
        predicting εp* again (one linearised solve removes about half of a compression a \
        cell or two wide, because the move interpolates the push and the scatter deposits \
        with CIC weights; less at large Courant numbers)",
    ),
    key(
        "numerics.convection",
        Choice(CONVECTIONS),
        "–",
        "gas momentum convection scheme",
    )
    .more(
        ": first-order upwind (numerical viscosity ~|u| h / 2, 0.025 m²/s at 10 m/s on 5 mm \
        cells), or second-order TVD (MUSCL reconstruction with the van Leer limiter, \
        upwind-biased; first order at extrema and at the half-node next to a wall or the \
        inlet where the second upwind neighbour is missing; in 1-D advection no new extremum \
        at Courant numbers up to ½, the default `cfl_gas`)",
    ),
    // [output]
    key(
        "output.end_time",
        Real,
        "s",
        "simulated end time (`--end-time` overrides it)",
    )
    .bounds(closed(TIMES))
    .example("2.0"),
    key(
        "output.interval",
        Real,
        "s",
        "time between outputs: probe rows, snapshots, ParaView files",
    )
    .bounds(above(TIMES)),
    key(
        "output.snapshots",
        Bool,
        "–",
        "write a PNG of the solids fraction at each output",
    )
    .more(" (`snapshots/`)"),
    key(
        "output.snapshot_csv",
        Bool,
        "–",
        "with each snapshot also its solids fraction as CSV",
    )
    .more(" (x, y, value)"),
    key(
        "output.checkpoint_interval",
        Real,
        "s",
        "time between checkpoints for `--restart`; 0: none",
    )
    .bounds(closed(TIMES))
    .more(" (`checkpoint.bin`, also written at the end)"),
    key(
        "output.vtk_fields",
        Bool,
        "–",
        "write the cell fields of each output as a ParaView series",
    )
    .more(" (`fields.pvd`, `vtk/fields_NNNNNN.vti`)"),
    key(
        "output.vtk_parcels",
        Bool,
        "–",
        "also write the alive parcels as a ParaView series",
    )
    .more(
        " (`parcels.pvd`, `vtk/parcels_NNNNNN.vtp`): position, velocity and diameter, about 36 \
        bytes a parcel a file",
    ),
    key(
        "output.vtk_interval",
        Real,
        "s",
        "time between ParaView files; 0: every output",
    )
    .bounds(closed(TIMES))
    .more(" (the first output at or after each multiple gets them)"),
    // [statistics]
    key(
        "statistics.start",
        Real,
        "s",
        "first sample; before it the bed is still starting up",
    )
    .bounds(closed(TIMES)),
    key("statistics.interval", Real, "s", "time between samples")
        .bounds(above(TIMES))
        .more(" (the paper: 10 a second)"),
    key(
        "statistics.bubble_threshold",
        Real,
        "–",
        "solids fraction below which a cell is inside a bubble",
    )
    .bounds(above(FRACTION))
    .unset("the mean of the sample's largest and smallest cell εp")
    .commented("0.2"),
    key(
        "statistics.min_bubble_cells",
        Integer,
        "–",
        "fewest cells of a bubble",
    )
    .bounds(closed((1.0, 1e6)))
    .more(
        "; a smaller void is left out of the detection and the bubble probability alike (a \
        2 × 2 block: a single cell a few parcels short of the threshold is parcel noise)",
    ),
    key(
        "statistics.min_bubble_diameter",
        Real,
        "m",
        "smallest equivalent diameter √(4A/π) of a bubble",
    )
    .bounds(closed(FRACTION))
    .more(
        ", also applied to both (about four 5 mm cells, 30–40 particle diameters on the \
        shipped beds)",
    ),
    // [[probe]]
    key("probe.name", Text, "–", "names the probe's files")
        .rule("letters, digits, `_`, `-`, `.`; not starting with `.`; unique"),
    key("probe.at", Point, "m", "a point probe").rule("`[x, y]` inside the domain"),
    key("probe.from", Point, "m", "start of a line probe")
        .rule("`[x, y]` inside the domain, with `to`"),
    key("probe.to", Point, "m", "end of a line probe")
        .rule("`[x, y]` inside the domain, not `from`"),
    key(
        "probe.points",
        Integer,
        "–",
        "points sampled along a line, equally spaced",
    )
    .bounds(closed((2.0, 1e5)))
    .rule("lines only"),
];

/// The row of `key`. Panics on a key the table does not have: a call with a misspelt key fails
/// the first test that validates a case.
pub fn spec(key: &str) -> &'static Key {
    KEYS.iter()
        .find(|k| k.key == key)
        .unwrap_or_else(|| panic!("{key} is not in the case key table (src/case/schema.rs)"))
}

/// The simple range validation enforces for `key`. Panics where the table gives none.
pub fn bounds(key: &str) -> Bounds {
    spec(key)
        .bounds
        .unwrap_or_else(|| panic!("{key} has no simple range in src/case/schema.rs"))
}

/// The value at a dotted key of a TOML document.
fn lookup<'a>(v: &'a toml::Value, key: &str) -> Option<&'a toml::Value> {
    key.split('.').try_fold(v, |v, part| v.get(part))
}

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
    let (required, defaults) = super::overrides::required_and_defaults();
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
    "<!-- generated from src/case/schema.rs: FLUIDBED_BLESS=1 cargo test --release --test case_reference -->";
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
    let (_, defaults) = super::overrides::required_and_defaults();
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
