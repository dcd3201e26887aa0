//! `sort_parcels`: ordered by cell, no result changed.

use super::*;

/// The device counting sort orders the parcels by the cell of their CIC base node (dead ones
/// last), keeps every parcel exactly, and changes no scatter sum; the CPU sort gives the same
/// key sequence.
#[test]
fn sort_parcels_orders_by_cell_and_changes_no_result() {
    use fluidbed::cpu::sort::parcel_sort_key;
    let (_, params, mut parcels, fields) = mid_run_state(150);
    fluidbed::bench::throughput::shuffle(&mut parcels, 7);
    // A few dead parcels, which must end up last.
    for k in (0..parcels.len()).step_by(997) {
        parcels.alive[k] = 0;
    }
    let Some((mut cpu, mut gpu)) = both("sort_parcels", &params, &parcels, &fields) else {
        return;
    };
    cpu.scatter();
    let (_, before) = download(&mut cpu);
    cpu.upload(&parcels, &fields).unwrap();
    cpu.sort_parcels();
    gpu.sort_parcels();
    let (pc, _) = download(&mut cpu);
    let (pg, _) = download(&mut gpu);
    let keys = |p: &Parcels| -> Vec<usize> {
        (0..p.len())
            .map(|k| parcel_sort_key(&params, p.pos[k], p.alive[k]))
            .collect()
    };
    let (kc, kg) = (keys(&pc), keys(&pg));
    assert!(
        kg.windows(2).all(|w| w[0] <= w[1]),
        "GPU order is not sorted by key"
    );
    assert_eq!(kc, kg, "CPU and GPU sorts give different key sequences");
    // Same parcels, bit for bit: compare as sorted lists of their bit patterns.
    let bits = |p: &Parcels| -> Vec<[u32; 6]> {
        let mut v: Vec<[u32; 6]> = (0..p.len())
            .map(|k| {
                [
                    p.pos[k][0].to_bits(),
                    p.pos[k][1].to_bits(),
                    p.vel[k][0].to_bits(),
                    p.vel[k][1].to_bits(),
                    p.drag[k].to_bits(),
                    p.alive[k],
                ]
            })
            .collect();
        v.sort_unstable();
        v
    };
    assert_eq!(
        bits(&parcels),
        bits(&pg),
        "the GPU sort lost or changed a parcel"
    );
    gpu.scatter();
    let (_, after) = download(&mut gpu);
    assert_eq!(
        before.accumulators, after.accumulators,
        "sums after the GPU sort differ from the unsorted CPU sums"
    );
}
