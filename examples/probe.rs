use fluidbed::case::Case;
use fluidbed::cpu::CpuBackend;
use fluidbed::init::seed_parcels;
use fluidbed::params::Params;
use fluidbed::solver::{case_grid, Solver};
use fluidbed::state::{Fields, Parcels};
use fluidbed::probes;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let text = std::fs::read_to_string(&args[1]).unwrap();
    let mut case = Case::from_toml_str(&text).unwrap();
    if args.len() > 2 { case.output.end_time = args[2].parse().unwrap(); }
    if args.len() > 3 { case.bed.parcels = args[3].parse().unwrap(); }
    if args.len() > 5 { case.domain.nx = args[4].parse().unwrap(); case.domain.ny = args[5].parse().unwrap(); }
    if let Ok(m) = std::env::var("STRESS") { case.model.stress = match m.as_str() { "mppic" => fluidbed::case::StressModel::Mppic, "p" => fluidbed::case::StressModel::KtgfPressure, _ => fluidbed::case::StressModel::KtgfStress }; }
    if let Ok(v) = std::env::var("PS") { case.model.mppic_pressure = v.parse().unwrap(); }
    if let Ok(v) = std::env::var("ES") { case.model.mppic_epsilon = v.parse().unwrap(); }
    case.validate().unwrap();
    let grid = case_grid(&case);
    let parcels = seed_parcels(&case);
    let be = CpuBackend::new(Params::from_case(&case, &grid));
    let mut s = Solver::new(&case, be, &parcels);
    let mut next_out = 0.0;
    let mut pc = Parcels::default();
    let mut f = Fields::new(&grid);
    let t0 = std::time::Instant::now();
    let mut cgit = 0u64;
    while s.time < case.output.end_time {
        let r = s.step();
        cgit += r.cg.iterations as u64;
        if s.time >= next_out {
            next_out += if let Ok(e) = std::env::var("EVERY") { e.parse::<f64>().unwrap() } else { case.output.interval };
            s.download(&mut pc, &mut f);
            let v = if pc.len() > 0 { pc.vel[0][1] } else { 0.0 };
            println!("t={:.3} dt={:.2e} dp={:.1} H95={:.4} maxeps={:.4} alive={} v0={:.4} cg={} rel={:.1e} maxvg={:.2} maxvp={:.2} c={:.2} nu={:.2e} capped={} wall={:.1}s",
                s.time, r.dt, probes::pressure_drop(&grid, &f), probes::bed_height(&grid, &f, 0.95), probes::max_solids_fraction(&f),
                pc.alive_count(), v, cgit, r.cg.relative_residual, r.stats.max_gas_speed, r.stats.max_parcel_speed, r.stats.max_stress_wave_speed, r.stats.max_solids_viscosity, r.stats.parcels_speed_capped, t0.elapsed().as_secs_f64());
            cgit = 0;
            if std::env::var("WHERE").is_ok() {
                let (mut bk, mut bv) = (0, 0.0f32);
                for k in 0..pc.len() { if pc.alive[k]==0 {continue;} let v = (pc.vel[k][0].powi(2)+pc.vel[k][1].powi(2)).sqrt(); if v > bv { bv = v; bk = k; } }
                let (mut bc, mut be) = (0, 0.0f32);
                for c in 0..f.solids_fraction.len() { if f.solids_fraction[c] > be { be = f.solids_fraction[c]; bc = c; } }
                println!("   fastest parcel {} at {:?} v={:?} | densest cell i={} j={} eps={:.5} vp={:?} tau={:.1} theta={:.2e} ax={:.1}", bk, pc.pos[bk], pc.vel[bk], bc % grid.nx, bc / grid.nx, be, f.solids_velocity[bc], f.solid_pressure[bc], f.granular_temperature[bc], f.stress_accel_y[grid.yface(bc % grid.nx, bc / grid.nx)]);
            }
        }
    }
    if std::env::var("ROWS").is_ok() {
        s.download(&mut pc, &mut f);
        for j in 0..grid.ny { let e = probes::row_solids_fraction(&grid, &f, j); let pr = probes::row_pressure(&grid, &f, j);
            let vg: f32 = (0..grid.nx).map(|i| f.gas_velocity_y[grid.yface(i,j)]).sum::<f32>()/grid.nx as f32;
            let beta: f32 = (0..grid.nx).map(|i| f.drag_coefficient[grid.cell(i,j)]).sum::<f32>()/grid.nx as f32;
            let vp: f32 = (0..grid.nx).map(|i| f.solids_velocity[grid.cell(i,j)][1]).sum::<f32>()/grid.nx as f32;
            println!("j={j} eps={e:.4} p={pr:.1} vg={vg:.4} flux={:.4} beta={beta:.1} vp={vp:.4}", vg*(1.0-e as f32)); }
    }
    println!("bed weight pressure {:.1} Pa, steps {}", case.bed_weight_pressure(), s.steps);
}
