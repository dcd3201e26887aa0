//! `sort_parcels` (CPU twin of `sort.wgsl`): a counting sort of the parcels by the cell
//! of their CIC base node, the lower-left of the four cells a parcel deposits into, dead parcels
//! last. The CPU sort is stable; the GPU's order within one cell depends on atomic order. Neither
//! changes a result: the scatter sums integers and every parcel moves independently.

use crate::grid::{cic_weights, CENTRE_OFFSET};
use crate::params::Params;
use crate::state::Parcels;

/// Sort key of a parcel: cell index of its CIC base node, or n_cells for a dead parcel.
#[inline]
pub fn parcel_sort_key(p: &Params, pos: [f32; 2], alive: u32) -> usize {
    let (nx, ny) = (p.nx as usize, p.ny as usize);
    if alive == 0 {
        return nx * ny;
    }
    let (i0, _, _, _) = cic_weights(pos[0], p.inv_dx_fixed, CENTRE_OFFSET, nx);
    let (j0, _, _, _) = cic_weights(pos[1], p.inv_dy_fixed, CENTRE_OFFSET, ny);
    i0 + j0 * nx
}

/// Stable counting sort of every parcel array by [`parcel_sort_key`].
pub fn sort_parcels(p: &Params, parcels: &mut Parcels) {
    let bins = (p.nx * p.ny) as usize + 1;
    let keys: Vec<usize> = (0..parcels.len())
        .map(|k| parcel_sort_key(p, parcels.pos[k], parcels.alive[k]))
        .collect();
    let mut start = vec![0usize; bins + 1];
    for &k in &keys {
        start[k + 1] += 1;
    }
    for b in 0..bins {
        start[b + 1] += start[b];
    }
    let mut order = vec![0usize; keys.len()];
    for (i, &k) in keys.iter().enumerate() {
        order[start[k]] = i;
        start[k] += 1;
    }
    fn permute<T: Copy>(v: &mut Vec<T>, order: &[usize]) {
        *v = order.iter().map(|&i| v[i]).collect();
    }
    permute(&mut parcels.pos, &order);
    permute(&mut parcels.vel, &order);
    permute(&mut parcels.drag, &order);
    permute(&mut parcels.alive, &order);
}
