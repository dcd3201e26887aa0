//! Pass 5b, `correct`.

use super::*;

#[test]
fn correct_matches_cpu() {
    let (_, params, parcels, fields) = mid_run_state(150);
    let Some((mut cpu, mut gpu)) = both("correct", &params, &parcels, &fields) else {
        return;
    };
    cpu.correct();
    gpu.correct();
    let (sc, sg) = (cpu.step_stats().unwrap(), gpu.step_stats().unwrap());
    let (_, fc) = download(&mut cpu);
    let (_, fg) = download(&mut gpu);
    assert_close(
        "gas_velocity_x",
        &fc.gas_velocity_x,
        &fg.gas_velocity_x,
        1e-5,
    );
    assert_close(
        "gas_velocity_y",
        &fc.gas_velocity_y,
        &fg.gas_velocity_y,
        1e-5,
    );
    assert_stat("max_gas_speed", sc.max_gas_speed, sg.max_gas_speed, 1e-5);
}
