//! The stress scenarios of `fluidbed bench stability` (issue 12): each is a reduced shipped case
//! plus `--set` overrides, so every run can be reproduced with `fluidbed run CASE --set ...`.

/// The reduced case a scenario starts from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Base {
    /// `hernandez_bubbling.toml` at 30 × 42 cells and 20 000 parcels (the README's reduced bed).
    Bubbling,
    /// `kuipers_single_bubble.toml` at 38 × 66 cells and 40 000 parcels (a third of its cells in
    /// x and y, a tenth of its parcels), its jet opening with the background at t = 0: the
    /// suite's runs are shorter than the shipped case's fluidizing first (0.4 s), and its jet
    /// scenarios are about the jet.
    Jet,
}

impl Base {
    /// The case file, relative to the cases folder.
    pub fn file(self) -> &'static str {
        match self {
            Base::Bubbling => "hernandez_bubbling.toml",
            Base::Jet => "kuipers_single_bubble.toml",
        }
    }

    /// The overrides that reduce the shipped case (applied before the scenario's own).
    pub fn reduction(self) -> &'static [&'static str] {
        match self {
            Base::Bubbling => &["domain.nx=30", "domain.ny=42", "bed.parcels=20000"],
            Base::Jet => &[
                "domain.nx=38",
                "domain.ny=66",
                "bed.parcels=40000",
                "gas.jet_start_time=0",
                "gas.jet_ramp_time=0.2",
            ],
        }
    }
}

/// One stress case: a name, the reduced case it starts from and what it changes.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    pub name: &'static str,
    pub base: Base,
    /// `key=value` overrides on top of the base's reduction (the stress model is added per run).
    pub overrides: &'static [&'static str],
    /// Simulated time of its runs (s) unless the suite is given one for all.
    pub end_time: f64,
}

/// Simulated time of a scenario's runs (s): the issue's own trials ran 0.3 s.
pub const DEFAULT_END_TIME: f64 = 0.3;

/// Simulated time of the blown-out beds (s): long enough for the column to empty through the
/// outlet (the run ends when the last parcel has left). At 1.2 × the terminal velocity the
/// last parcels leave slowly from wall clusters in slower gas; the suite's slowest bed empties
/// in under 17 s (docs/stability.md).
pub const ELUTRIATION_END_TIME: f64 = 20.0;

/// Simulated time of the no-inflow bed (s): the seeded bed (a uniform 0.58) is no model's
/// equilibrium, so it settles first, and is held still over the last [`STILL_WINDOW`] of the run.
/// The MP-PIC bed rearranges in bursts before it is still, later than the KTGF models; the
/// seeds measured are all still over the last 0.4 s (docs/decisions/0014).
pub const NO_INFLOW_END_TIME: f64 = 5.0;

/// When the kinetic-theory models' no-inflow bed has settled (s): they compact onto the limiter
/// and are as still over 2.0–2.4 s as over 4.6–5.0 s, while the MP-PIC bed may rearrange in
/// bursts until 3.8 s (docs/decisions/0014). The tests judge a KTGF bed over the
/// [`STILL_WINDOW`] from here, the suite every model at [`NO_INFLOW_END_TIME`].
pub const KTGF_SETTLED_BY: f64 = 2.0;

/// Simulated time of a no-inflow run of `model` that is judged once settled (s): the window
/// after [`KTGF_SETTLED_BY`] for the kinetic-theory models, the suite's 5 s for MP-PIC.
pub fn no_inflow_settled_end_time(model: &str) -> f64 {
    if model.starts_with("ktgf") {
        KTGF_SETTLED_BY + STILL_WINDOW
    } else {
        NO_INFLOW_END_TIME
    }
}

/// The span at the end of a run over which the parcels' displacement is also measured (s):
/// the no-inflow bed must be still over it once settled.
pub const STILL_WINDOW: f64 = 0.4;

impl Scenario {
    /// Every override of a run of this scenario with `model`, in the order applied.
    pub fn all_overrides(&self, model: &str) -> Vec<String> {
        self.base
            .reduction()
            .iter()
            .chain(self.overrides)
            .map(|s| s.to_string())
            .chain(std::iter::once(format!("model.stress={model}")))
            .collect()
    }
}

/// The reduced bubbling bed shrunk to a 0.042 × 0.0588 m column so that its 30 × 42 cells are
/// 1.4 mm, two 700 µm diameters (the full column would need 357 × 500 cells); 8 000 parcels keep
/// at least two real particles per parcel. The shipped probes lie outside it, so they go.
const CELLS_OF_2_DIAMETERS: &[&str] = &[
    "domain.width=0.042",
    "domain.height=0.0588",
    "bed.height=0.0252",
    "bed.parcels=8000",
    "probe=[]",
];

/// Every scenario, in table order. Inflows of the particle changes keep the base's
/// U/Umf = 1.88 (Umf from Wen–Yu, as `fluidbed check` prints it), so each is a bubbling bed.
pub fn all() -> Vec<Scenario> {
    use Base::{Bubbling, Jet};
    let s = |name, base, overrides| Scenario {
        name,
        base,
        overrides,
        end_time: DEFAULT_END_TIME,
    };
    let elutriation = |name, overrides| Scenario {
        end_time: ELUTRIATION_END_TIME,
        ..s(name, Bubbling, overrides)
    };
    vec![
        s("jet-10", Jet, &["gas.jet_velocity=10"]),
        s("jet-30", Jet, &["gas.jet_velocity=30"]),
        s("jet-50", Jet, &["gas.jet_velocity=50"]),
        // Above the 700 µm terminal velocity (5.0 m/s): the bed is blown out of the column.
        elutriation("inflow-6", &["gas.inlet_velocity=6"]),
        elutriation("inflow-8", &["gas.inlet_velocity=8"]),
        s("seeded-at-emax", Bubbling, &["bed.solids_fraction=0.6"]),
        s("restitution-0.5", Bubbling, &["particles.restitution=0.5"]),
        // The shipped value: this is also the plain reduced bubbling bed.
        s("restitution-0.9", Bubbling, &["particles.restitution=0.9"]),
        s(
            "restitution-0.99",
            Bubbling,
            &["particles.restitution=0.99"],
        ),
        // Nearly elastic: little collisional dissipation is left to balance the compression
        // work, which the bounded Θ must hold (SPEC §2.4).
        s(
            "restitution-0.995",
            Bubbling,
            &["particles.restitution=0.995"],
        ),
        s(
            "restitution-0.999",
            Bubbling,
            &["particles.restitution=0.999"],
        ),
        s("restitution-1.0", Bubbling, &["particles.restitution=1.0"]),
        s("specularity-0", Bubbling, &["particles.specularity=0"]),
        s("specularity-1", Bubbling, &["particles.specularity=1"]),
        s("cells-2-diameters", Bubbling, CELLS_OF_2_DIAMETERS),
        // 0.5 / 14 = 0.7 / 20 = 35 mm cells.
        s(
            "cells-50-diameters",
            Bubbling,
            &["domain.nx=14", "domain.ny=20"],
        ),
        // The 0.3 m bed fills 30 × 18 cells of the 30 × 42 grid: 540 parcels.
        s("parcels-1-per-cell", Bubbling, &["bed.parcels=540"]),
        // A 15 × 21 grid keeps the run small: the bed fills 15 × 9 cells, 27 000 parcels.
        s(
            "parcels-200-per-cell",
            Bubbling,
            &["domain.nx=15", "domain.ny=21", "bed.parcels=27000"],
        ),
        // Umf 0.0083 m/s (terminal velocity 0.55 m/s).
        s(
            "particles-100um",
            Bubbling,
            &["particles.diameter=100e-6", "gas.inlet_velocity=0.0156"],
        ),
        // Umf 1.41 m/s.
        s(
            "particles-3mm",
            Bubbling,
            &["particles.diameter=3e-3", "gas.inlet_velocity=2.65"],
        ),
        // Umf 0.81 m/s.
        s(
            "density-7800",
            Bubbling,
            &["particles.density=7800", "gas.inlet_velocity=1.52"],
        ),
        s("bed-fills-column", Bubbling, &["bed.height=0.7"]),
        // The bed must settle and then stay where it settled. No sort (it changes no result):
        // each parcel keeps its index, so the suite measures how far it moved.
        Scenario {
            end_time: NO_INFLOW_END_TIME,
            ..s(
                "no-inflow",
                Bubbling,
                &["gas.inlet_velocity=0", "numerics.sort_interval=0"],
            )
        },
        s("dt-max-1e-3", Bubbling, &["numerics.dt_max=1e-3"]),
    ]
}

/// The three stress models, in table order.
pub const MODELS: [&str; 3] = ["mppic", "ktgf-pressure", "ktgf-stress"];
