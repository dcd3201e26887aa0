//! Post-processing of a run: time averages, probes, bubbles and the comparison with measured
//! profiles (SPEC §6).

pub mod averages;
