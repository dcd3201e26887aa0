//! The case key table: one row per key a case file accepts, in the order of the page and the
//! template.

use super::{above, closed, key, Key, Kind};
use crate::io::case::validate::{
    physical_ranges as pr, MAX_PACKING_REPEATS, MAX_PROJECTION_PASSES,
};
use crate::params::MAX_PARCELS;

const STRESS_MODELS: &[&str] = &["mppic", "ktgf-pressure", "ktgf-stress"];
const PRECONDITIONERS: &[&str] = &["multigrid", "jacobi"];
const PACKINGS: &[&str] = &["explicit", "implicit"];
const CONVECTIONS: &[&str] = &["upwind", "van-leer"];
const PROJECTION_OPERATORS: &[&str] = &["faces", "parcels"];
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
        "model.friction",
        Bool,
        "–",
        "add a Johnson–Jackson frictional pressure to the solid pressure",
    )
    .more(
        ": p_f = Fr (εp − εmin)^n / (εmax − εp)^p, the same in both KTGF models (`mppic` refuses \
        it); off, as in the paper",
    ),
    key(
        "model.friction_coefficient",
        Real,
        "Pa",
        "Fr of the frictional pressure",
    )
    .bounds(above((0.0, 1e6))),
    key(
        "model.friction_exponent",
        Real,
        "–",
        "n of the frictional pressure, the exponent of εp − εmin",
    )
    .bounds(closed((0.0, 10.0))),
    key(
        "model.friction_gap_exponent",
        Real,
        "–",
        "p of the frictional pressure, the exponent of εmax − εp",
    )
    .bounds(closed((0.0, 10.0))),
    key(
        "model.friction_onset",
        Real,
        "–",
        "εmin, the solids fraction where friction starts",
    )
    .bounds(above((0.0, 1.0)))
    .rule("below `particles.packing_limit`"),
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
        "numerics.viscous_number",
        Real,
        "–",
        "bound on Δt ν/h² of the explicit solids viscosity (ν = μp/ρp; 0.25 is the explicit limit)",
    )
    .bounds(above((0.0, 1.0))),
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
    .rule("with the `\"faces\"` operator `true` needs `numerics.packing = \"implicit\"`")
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
        "numerics.packing_projection_operator",
        Choice(PROJECTION_OPERATORS),
        "–",
        "operator of that projection",
    )
    .rule("`\"parcels\"` needs `numerics.packing_projection = true`")
    .more(
        ": `faces` solves −∇·(εp ∇φ) on the faces and interpolates the push, with the implicit \
        correction beside it; `parcels` assembles the operator from the parcels so that one \
        solve removes the excess as the CIC scatter sees it, supports the parcels along the \
        walls and corrects the positions only, the velocities taking the faces' push first, and \
        needs no correction (docs/decisions/0022)",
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
