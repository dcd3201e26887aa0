//! Checkpoints: the whole state of a run — parcels, fields (statistics sums included), the
//! solver's time, Δt, step count and counters, the statistics scalars, where the run loop
//! stands and what it has recorded, and the case — in one file, so a stopped or killed run can
//! continue (`fluidbed run CASE --restart CHECKPOINT`). A restarted CPU run is bit for bit the
//! uninterrupted one.
//!
//! Layout: the line `FLUIDBED CHECKPOINT 3` (format 2 added `Fields::pressure_previous`, 3 the
//! parcel operator's `projection_stencil` and `projection_first_potential`), a
//! little-endian u64 byte count and that many bytes of JSON (everything but the arrays), then
//! per `Parcels` and `Fields` member (their `MEMBERS` order) a u64 byte count and the raw
//! little-endian bytes, then an FNV-1a 64 checksum of all that precedes it. Written with
//! `output::write_atomic`, so a killed write leaves the previous checkpoint whole; a truncated
//! or altered file fails the checksum and is refused.

use crate::io::output::write_atomic;
use crate::record::RunRecord;
use crate::solver::SolverState;
use crate::state::{Fields, Parcels, Statistics};
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

const MAGIC: &[u8] = b"FLUIDBED CHECKPOINT 3\n";
/// The first lines of the formats before `Fields::pressure_previous` and before the parcel
/// operator's fields: refused by name.
const MAGIC_1: &[u8] = b"FLUIDBED CHECKPOINT 1\n";
const MAGIC_2: &[u8] = b"FLUIDBED CHECKPOINT 2\n";

/// Where the run loop (`run::simulate`) stands.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct LoopState {
    pub out_index: usize,
    pub next_out: f64,
    pub next_sample: f64,
    pub next_checkpoint: f64,
    pub cg_since: u64,
    pub capped: u64,
    pub unconverged: u64,
    pub last_dt: f64,
    pub last_dt_limit: crate::state::DtLimit,
    /// Wall time the run had taken when the checkpoint was written (s).
    pub wall_time: f64,
    pub record: RunRecord,
}

/// Everything but the arrays.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Header {
    /// The case as run (`run::case_toml`).
    pub case_toml: String,
    pub solver: SolverState,
    pub statistics: Statistics,
    pub run: LoopState,
}

/// A whole run state.
#[derive(Clone, Debug)]
pub struct Checkpoint {
    pub header: Header,
    pub parcels: Parcels,
    pub fields: Fields,
}

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0100_0000_01b3)
    })
}

impl Checkpoint {
    /// The file's bytes.
    pub fn to_bytes(&self) -> Result<Vec<u8>> {
        let json = serde_json::to_vec(&self.header)
            .map_err(|e| Error::Output(format!("cannot encode the checkpoint: {e}")))?;
        let mut out = MAGIC.to_vec();
        out.extend_from_slice(&(json.len() as u64).to_le_bytes());
        out.extend_from_slice(&json);
        let members = self.parcels.member_bytes().into_iter();
        for bytes in members.chain(self.fields.member_bytes()) {
            out.extend_from_slice(&(bytes.len() as u64).to_le_bytes());
            out.extend_from_slice(bytes);
        }
        let sum = fnv1a(&out);
        out.extend_from_slice(&sum.to_le_bytes());
        Ok(out)
    }

    /// Write to `path` atomically.
    pub fn write(&self, path: &Path) -> Result<()> {
        write_atomic(path, &self.to_bytes()?)
    }

    /// Parse a checkpoint file's bytes; `source` names it in errors.
    pub fn from_bytes(bytes: &[u8], source: &str) -> Result<Checkpoint> {
        let bad = |why: &str| Error::Input(format!("{source} is not a usable checkpoint: {why}"));
        if bytes.starts_with(MAGIC_1) {
            return Err(bad(
                "it is in format 1, from an older fluidbed, which lacks the previous pressure \
                 the solver now starts each pressure solve from; rerun the case from the start",
            ));
        }
        if bytes.starts_with(MAGIC_2) {
            return Err(bad(
                "it is in format 2, from an older fluidbed, which lacks the fields of the \
                 projection's parcel operator; rerun the case from the start",
            ));
        }
        if !bytes.starts_with(MAGIC) {
            return Err(bad("it does not start with `FLUIDBED CHECKPOINT 3`"));
        }
        if bytes.len() < MAGIC.len() + 16 {
            return Err(bad("it is truncated"));
        }
        let (body, sum) = bytes.split_at(bytes.len() - 8);
        if fnv1a(body).to_le_bytes() != sum {
            return Err(bad(
                "its checksum does not match (a truncated or altered file)",
            ));
        }
        let mut at = MAGIC.len();
        let mut next = |what: &str| -> Result<&[u8]> {
            let len_bytes: [u8; 8] = body
                .get(at..at + 8)
                .and_then(|s| s.try_into().ok())
                .ok_or_else(|| bad(&format!("it ends before {what}")))?;
            let len = u64::from_le_bytes(len_bytes) as usize;
            let part = body
                .get(at + 8..at + 8 + len)
                .ok_or_else(|| bad(&format!("it ends inside {what}")))?;
            at += 8 + len;
            Ok(part)
        };
        let header: Header = serde_json::from_slice(next("the header")?)
            .map_err(|e| bad(&format!("its header does not parse ({e})")))?;
        let mut parts = Vec::new();
        for m in Parcels::MEMBERS.iter().chain(Fields::MEMBERS) {
            let part = next(m.name)?;
            if part.len() % m.element_bytes != 0 {
                return Err(bad(&format!("{} has a partial element", m.name)));
            }
            parts.push(part.to_vec());
        }
        if at != body.len() {
            return Err(bad("it has bytes after the last array"));
        }
        let fields_parts = parts.split_off(Parcels::MEMBERS.len());
        Ok(Checkpoint {
            header,
            parcels: Parcels::from_member_bytes(&parts),
            fields: Fields::from_member_bytes(&fields_parts),
        })
    }

    /// Read and check a checkpoint file.
    pub fn read(path: &Path) -> Result<Checkpoint> {
        let bytes = std::fs::read(path)
            .map_err(|e| Error::Input(format!("cannot read checkpoint {}: {e}", path.display())))?;
        Checkpoint::from_bytes(&bytes, &path.display().to_string())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::Grid;
    use crate::params::Params;
    use crate::state::StepStats;

    fn sample() -> Checkpoint {
        let g = Grid::new(3, 2, 0.3, 0.2, 0.01);
        let mut fields = Fields::new(&g);
        fields.pressure = vec![1.0, 2.0, 3.0, 4.0, 5.0, 6.5];
        fields.accumulators[7] = -42;
        let parcels = Parcels {
            pos: vec![[0.1, 0.05], [0.2, 0.15]],
            vel: vec![[0.0, -1.5], [2.0, 0.25]],
            drag: vec![10.0, 20.0],
            alive: vec![1, 0],
        };
        let header = Header {
            case_toml: "name = \"x\"\n".into(),
            solver: SolverState {
                time: 0.125,
                steps: 42,
                parcels_removed: 1,
                cg_iterations_total: 99,
                last: StepStats::default(),
                params: Params {
                    dt: 1e-4,
                    dt_prev: 9e-5,
                    ..bytemuck::Zeroable::zeroed()
                },
            },
            statistics: Statistics {
                samples: 3,
                pressure_drop_mean: 4400.0,
                ..Default::default()
            },
            run: LoopState {
                out_index: 5,
                next_out: 0.15,
                ..Default::default()
            },
        };
        Checkpoint {
            header,
            parcels,
            fields,
        }
    }

    #[test]
    fn round_trip_is_exact() {
        let c = sample();
        let bytes = c.to_bytes().unwrap();
        let back = Checkpoint::from_bytes(&bytes, "test").unwrap();
        assert_eq!(back.parcels, c.parcels);
        assert_eq!(back.fields, c.fields);
        assert_eq!(back.header.solver, c.header.solver);
        assert_eq!(back.header.statistics, c.header.statistics);
        assert_eq!(back.header.case_toml, c.header.case_toml);
        assert_eq!(back.header.run.out_index, 5);
    }

    #[test]
    fn truncated_altered_or_foreign_files_are_refused_in_one_line() {
        let bytes = sample().to_bytes().unwrap();
        let one_line = |r: Result<Checkpoint>| {
            let e = r.unwrap_err().to_string();
            assert!(
                !e.contains('\n') && e.contains("not a usable checkpoint"),
                "{e}"
            );
            e
        };
        let e = one_line(Checkpoint::from_bytes(&bytes[..bytes.len() - 100], "t"));
        assert!(e.contains("checksum"), "{e}");
        let mut altered = bytes.clone();
        altered[MAGIC.len() + 20] ^= 1;
        assert!(one_line(Checkpoint::from_bytes(&altered, "t")).contains("checksum"));
        assert!(one_line(Checkpoint::from_bytes(b"name = 1\n", "t")).contains("FLUIDBED"));
        let mut format_1 = MAGIC_1.to_vec();
        format_1.extend_from_slice(&bytes[MAGIC.len()..]);
        assert!(one_line(Checkpoint::from_bytes(&format_1, "t")).contains("format 1"));
        let mut format_2 = MAGIC_2.to_vec();
        format_2.extend_from_slice(&bytes[MAGIC.len()..]);
        assert!(one_line(Checkpoint::from_bytes(&format_2, "t")).contains("format 2"));
    }
}
