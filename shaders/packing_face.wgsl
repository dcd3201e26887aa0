// packing_face.wgsl — the face velocities the packing passes move the parcels by (the
// correction's u_c in packing_move.wgsl, the projection's w in packing_projection.wgsl), per face
// in .x of the packing_face_* textures, and their value at a parcel, interpolated as the gather
// interpolates the face values. Textures, not the buffers: gather_advect.wgsl says why.
// Composed before packing_move.wgsl and packing_projection.wgsl.

@group(0) @binding(13) var packing_face_x: texture_2d<f32>;
@group(0) @binding(14) var packing_face_y: texture_2d<f32>;

// The face velocity at `pos` (m/s): x-faces at texel (i, j) of (nx + 1) × ny, y-faces of
// nx × (ny + 1).
fn packing_face_velocity_at(pos: vec2<f32>) -> vec2<f32> {
    let nx = params.nx;
    let ny = params.ny;
    let x_face = cic_weights(pos.x, params.inv_dx_fixed, FACE_OFFSET, nx + 1u);
    let x_centre = cic_weights(pos.x, params.inv_dx_fixed, CENTRE_OFFSET, nx);
    let y_face = cic_weights(pos.y, params.inv_dy_fixed, FACE_OFFSET, ny + 1u);
    let y_centre = cic_weights(pos.y, params.inv_dy_fixed, CENTRE_OFFSET, ny);
    let lx = lattice(x_face, y_centre);
    let ly = lattice(x_centre, y_face);
    let ux = bilinear(lx, textureLoad(packing_face_x, vec2<u32>(lx.i0, lx.j0), 0).x,
                      textureLoad(packing_face_x, vec2<u32>(lx.i1, lx.j0), 0).x,
                      textureLoad(packing_face_x, vec2<u32>(lx.i0, lx.j1), 0).x,
                      textureLoad(packing_face_x, vec2<u32>(lx.i1, lx.j1), 0).x);
    let uy = bilinear(ly, textureLoad(packing_face_y, vec2<u32>(ly.i0, ly.j0), 0).x,
                      textureLoad(packing_face_y, vec2<u32>(ly.i1, ly.j0), 0).x,
                      textureLoad(packing_face_y, vec2<u32>(ly.i0, ly.j1), 0).x,
                      textureLoad(packing_face_y, vec2<u32>(ly.i1, ly.j1), 0).x);
    return vec2<f32>(ux, uy);
}
