//! The ParaView time series of a run: at each output (or every `output.vtk_interval`) the cell
//! fields as `vtk/fields_NNNNNN.vti` and, with `output.vtk_parcels`, the alive parcels as
//! `vtk/parcels_NNNNNN.vtp`, each series listed with its times in `fields.pvd` / `parcels.pvd`
//! (NNNNNN is the output number, as for the snapshots).

use super::pvd::Collection;
use super::{vtk_xml, write_atomic};
use crate::grid::Grid;
use crate::state::{Fields, Parcels};
use crate::{Error, Result};
use std::path::{Path, PathBuf};

/// Subfolder of the output folder holding the `.vti` and `.vtp` files.
pub const VTK_DIR: &str = "vtk";

/// What to write (from the case's `[output]`).
#[derive(Clone, Copy, Debug)]
pub struct VtkSettings {
    pub fields: bool,
    pub parcels: bool,
    /// Simulated time between files (s); 0: every output.
    pub interval: f64,
    /// Particle diameter (m), the parcels' `diameter` array.
    pub diameter: f64,
}

/// The series being written, with the time of its last files.
pub struct VtkSeries {
    out: PathBuf,
    settings: VtkSettings,
    fields: Option<Collection>,
    parcels: Option<Collection>,
    last: Option<f64>,
    /// The run id comment of every file (`output::run_id_comment`).
    comment: Option<String>,
}

impl VtkSeries {
    /// A new series in the output folder `out` (creates `vtk/` if anything is written); every
    /// file names the run `run_id`.
    pub fn create(out: &Path, settings: VtkSettings, run_id: &str) -> Result<VtkSeries> {
        Self::open(out, settings, run_id, None)
    }

    /// The series of a restarted run: the collections keep their entries up to `until` (the
    /// checkpoint's time, s) and the continued run adds the rest, none twice.
    pub fn resume(
        out: &Path,
        settings: VtkSettings,
        run_id: &str,
        until: f64,
    ) -> Result<VtkSeries> {
        Self::open(out, settings, run_id, Some(until))
    }

    fn open(
        out: &Path,
        settings: VtkSettings,
        run_id: &str,
        until: Option<f64>,
    ) -> Result<VtkSeries> {
        let comment = super::run_id_comment(run_id);
        let collection = |on: bool, name: &str| -> Result<Option<Collection>> {
            let path = out.join(name);
            Ok(match (on, until) {
                (false, _) => None,
                (true, None) => Some(Collection::create(&path, Some(&comment))),
                (true, Some(t)) => Some(Collection::resume(&path, Some(&comment), t)?),
            })
        };
        let fields = collection(settings.fields, "fields.pvd")?;
        let parcels = collection(settings.parcels, "parcels.pvd")?;
        let last = [&fields, &parcels]
            .into_iter()
            .filter_map(|c| c.as_ref()?.last_time())
            .reduce(f64::max);
        Ok(VtkSeries {
            out: out.to_path_buf(),
            settings,
            fields,
            parcels,
            last,
            comment: Some(comment),
        })
    }

    /// Whether output time `time` (s) gets files: the first output, and then the first at or
    /// after each multiple of the interval. Decided from the last written time alone, so a
    /// restart (which reads it back from the `.pvd`) picks the same outputs as the whole run.
    fn due(&self, time: f64) -> bool {
        let i = self.settings.interval;
        // 1e-9 s absorbs the rounding of output times that land on a multiple.
        let slot = |t: f64| ((t + 1e-9) / i).floor();
        match self.last {
            None => true,
            Some(last) => i <= 0.0 || slot(time) > slot(last),
        }
    }

    /// Write output number `k` at simulated time `time` (s), if due.
    pub fn write(&mut self, k: usize, time: f64, g: &Grid, f: &Fields, p: &Parcels) -> Result<()> {
        if (self.fields.is_none() && self.parcels.is_none()) || !self.due(time) {
            return Ok(());
        }
        // Created at the first file, not at setup: a run refused before its first output
        // leaves no folder behind.
        let dir = self.out.join(VTK_DIR);
        std::fs::create_dir_all(&dir)
            .map_err(|e| Error::Output(format!("cannot create '{}': {e}", dir.display())))?;
        if let Some(c) = &mut self.fields {
            let file = format!("{VTK_DIR}/fields_{k:06}.vti");
            write_atomic(
                &self.out.join(&file),
                &fields_vti(self.comment.as_deref(), g, f, time),
            )?;
            c.push(time, &file)?;
        }
        if let Some(c) = &mut self.parcels {
            let file = format!("{VTK_DIR}/parcels_{k:06}.vtp");
            let d = self.settings.diameter as f32;
            let bytes = parcels_vtp(self.comment.as_deref(), p, d, time);
            write_atomic(&self.out.join(&file), &bytes)?;
            c.push(time, &file)?;
        }
        self.last = Some(time);
        Ok(())
    }
}

/// The cell fields of one output as `.vti` bytes, headed by the XML comment `comment`.
pub fn fields_vti(comment: Option<&str>, g: &Grid, f: &Fields, time: f64) -> Vec<u8> {
    vtk_xml::image_data(
        comment,
        g.nx,
        g.ny,
        [g.dx, g.dy],
        time,
        &[
            ("solids_fraction", &f.solids_fraction),
            ("pressure", &f.pressure),
            ("granular_temperature", &f.granular_temperature),
            ("isotropic_solid_stress", &f.isotropic_solid_stress),
            ("solids_shear_viscosity", &f.solids_shear_viscosity),
            ("solids_bulk_viscosity", &f.solids_bulk_viscosity),
            ("drag_coefficient", &f.drag_coefficient),
        ],
        &[
            ("gas_velocity", &gas_velocity_at_cells(g, f)),
            ("solids_velocity", &f.solids_velocity),
        ],
    )
}

/// The alive parcels of one output as `.vtp` bytes: position (m), velocity (m/s), diameter (m).
pub fn parcels_vtp(comment: Option<&str>, p: &Parcels, diameter: f32, time: f64) -> Vec<u8> {
    let alive = |k: &usize| p.alive[*k] != 0;
    let pos: Vec<[f32; 2]> = (0..p.len()).filter(alive).map(|k| p.pos[k]).collect();
    let vel: Vec<[f32; 2]> = (0..p.len()).filter(alive).map(|k| p.vel[k]).collect();
    let d = vec![diameter; pos.len()];
    vtk_xml::poly_data(
        comment,
        time,
        &pos,
        &[("diameter", &d)],
        &[("velocity", &vel)],
    )
}

/// The gas velocity at cell centres (m/s): the mean of the two faces normal to each component
/// (the staggered grid keeps u on x-faces and v on y-faces).
pub fn gas_velocity_at_cells(g: &Grid, f: &Fields) -> Vec<[f32; 2]> {
    (0..g.n_cells())
        .map(|c| {
            let (i, j) = g.cell_ij(c);
            let u = 0.5 * (f.gas_velocity_x[g.xface(i, j)] + f.gas_velocity_x[g.xface(i + 1, j)]);
            let v = 0.5 * (f.gas_velocity_y[g.yface(i, j)] + f.gas_velocity_y[g.yface(i, j + 1)]);
            [u, v]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_output_or_each_interval() {
        let s = |interval| VtkSettings {
            fields: true,
            parcels: false,
            interval,
            diameter: 1e-3,
        };
        let dir = super::super::temp_dir("vtk_series");
        let mut every = VtkSeries::create(&dir, s(0.0), "id").unwrap();
        assert!(every.due(0.0));
        every.last = Some(0.0);
        assert!(every.due(0.05));
        let mut tenth = VtkSeries::create(&dir, s(0.1), "id").unwrap();
        tenth.last = Some(0.0);
        // Outputs every 0.05 s land a little past their times; files at 0.1003 and 0.2001.
        assert!(!tenth.due(0.0502));
        assert!(tenth.due(0.1003));
        tenth.last = Some(0.1003);
        assert!(!tenth.due(0.1501) && tenth.due(0.2001));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn gas_velocity_is_the_face_mean() {
        let g = Grid::new(2, 1, 0.2, 0.1, 0.01);
        let mut f = Fields::new(&g);
        f.gas_velocity_x = vec![0.0, 1.0, 3.0];
        f.gas_velocity_y = vec![2.0, 4.0, 6.0, 10.0];
        // x-faces 0|1|2; y-faces: south (0, 1), north (2, 3).
        assert_eq!(gas_velocity_at_cells(&g, &f), [[0.5, 4.0], [2.0, 7.0]]);
    }
}
