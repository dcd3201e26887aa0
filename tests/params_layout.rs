//! The WGSL `struct Params` in shaders/common.wgsl must mirror the Rust `Params`
//! (src/params.rs) field for field: same names, same order, same scalar types, same offsets and
//! the same total size under WGSL's layout rules (SPEC §3.4). A field added on one side only
//! fails here:
//! - on the WGSL side: the WGSL field list differs from `RUST_FIELDS`;
//! - on the Rust side: `RUST_FIELDS` (which must list every field, each checked with
//!   `offset_of!`) no longer covers `size_of::<Params>()`, and the field list parsed from
//!   src/params.rs differs; renaming or removing a Rust field breaks `offset_of!` at compile time.

use fluidbed::params::Params;
use std::mem::{offset_of, size_of};

const COMMON_WGSL: &str = include_str!("../shaders/common.wgsl");
const PARAMS_RS: &str = include_str!("../src/params.rs");

/// Defines `RUST_FIELDS` (name, type, offset, size) and a function that only compiles when each
/// listed field has the listed type.
macro_rules! rust_fields {
    ($($name:ident: $ty:ident),* $(,)?) => {
        const RUST_FIELDS: &[(&str, &str, usize, usize)] =
            &[$((stringify!($name), stringify!($ty), offset_of!(Params, $name), size_of::<$ty>())),*];
        #[allow(dead_code)]
        fn listed_types_are_the_rust_types(p: &Params) {
            $(let _: $ty = p.$name;)*
        }
    };
}

// Every field of the Rust `Params`, in declaration order.
rust_fields!(
    nx: u32,
    ny: u32,
    n_parcels: u32,
    stress_model: u32,
    dx: f32,
    dy: f32,
    lz: f32,
    dt: f32,
    dt_prev: f32,
    gas_density: f32,
    gas_viscosity: f32,
    gravity_y: f32,
    inlet_velocity: f32,
    jet_velocity: f32,
    jet_left: f32,
    jet_right: f32,
    particle_density: f32,
    particle_diameter: f32,
    parcel_volume: f32,
    restitution: f32,
    wall_restitution: f32,
    wall_tangential: f32,
    specularity: f32,
    packing_limit: f32,
    mppic_pressure: f32,
    mppic_exponent: f32,
    mppic_epsilon: f32,
    limiter_onset: f32,
    theta_min: f32,
    theta_max: f32,
    g0_max: f32,
    stress_min_solids_fraction: f32,
    max_parcel_speed: f32,
    max_drag_over_eps: f32,
    inv_dx_fixed: f32,
    inv_dy_fixed: f32,
    solids_unit: f32,
    momentum_unit: f32,
    drag_unit: f32,
    drag_momentum_unit: f32,
    solids_decode: f32,
    momentum_decode: f32,
    drag_decode: f32,
    drag_momentum_decode: f32,
    max_stress_accel: f32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
);

/// Text between `struct <name> {` and its closing brace, `//` comments removed.
fn struct_body(src: &str, opener: &str) -> String {
    let start = src
        .find(opener)
        .unwrap_or_else(|| panic!("`{opener}` not found"));
    let rest = &src[start + opener.len()..];
    let end = rest
        .find('}')
        .unwrap_or_else(|| panic!("`{opener}` is not closed"));
    rest[..end]
        .lines()
        .map(|l| match l.find("//") {
            Some(k) => &l[..k],
            None => l,
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// (name, type) of each member of the WGSL `struct Params`.
fn wgsl_fields() -> Vec<(String, String)> {
    let body = struct_body(COMMON_WGSL, "struct Params {");
    body.split(',')
        .map(str::trim)
        .filter(|m| !m.is_empty())
        .map(|m| {
            assert!(!m.contains('@'), "WGSL Params member `{m}` has an attribute; this test (and the Rust mirror) assume plain members");
            let (name, ty) = m.split_once(':').unwrap_or_else(|| panic!("cannot parse WGSL member `{m}`"));
            (name.trim().to_string(), ty.trim().to_string())
        })
        .collect()
}

/// (name, type) of each field of the Rust `struct Params`, parsed from src/params.rs.
fn rust_source_fields() -> Vec<(String, String)> {
    let body = struct_body(PARAMS_RS, "pub struct Params {");
    body.lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(|l| {
            let l = l.trim_end_matches(',');
            let l = l.strip_prefix("pub ").unwrap_or(l);
            let (name, ty) = l
                .split_once(':')
                .unwrap_or_else(|| panic!("cannot parse Rust field `{l}`"));
            (name.trim().to_string(), ty.trim().to_string())
        })
        .collect()
}

/// (size, alignment) of a WGSL type as a uniform-buffer struct member.
fn wgsl_size_align(ty: &str) -> (usize, usize) {
    match ty {
        "f32" | "u32" | "i32" => (4, 4),
        "vec2<f32>" | "vec2<u32>" | "vec2<i32>" | "vec2f" | "vec2u" | "vec2i" => (8, 8),
        "vec3<f32>" | "vec3<u32>" | "vec3<i32>" | "vec3f" | "vec3u" | "vec3i" => (12, 16),
        "vec4<f32>" | "vec4<u32>" | "vec4<i32>" | "vec4f" | "vec4u" | "vec4i" => (16, 16),
        other => panic!("WGSL Params member type `{other}` is not handled by this test"),
    }
}

fn round_up(k: usize, n: usize) -> usize {
    n.div_ceil(k) * k
}

/// Offsets and total size by WGSL's layout rules: each member at the next multiple of its
/// alignment; the struct's size rounded up to its alignment (the largest member alignment).
fn wgsl_layout(fields: &[(String, String)]) -> (Vec<usize>, usize) {
    let mut offsets = Vec::new();
    let mut end = 0;
    let mut align = 1;
    for (_, ty) in fields {
        let (size, a) = wgsl_size_align(ty);
        let off = round_up(a, end);
        offsets.push(off);
        end = off + size;
        align = align.max(a);
    }
    (offsets, round_up(align, end))
}

#[test]
fn rust_field_list_covers_the_whole_struct() {
    let covered: usize = RUST_FIELDS.iter().map(|f| f.3).sum();
    assert_eq!(
        covered,
        size_of::<Params>(),
        "RUST_FIELDS in tests/params_layout.rs does not list every field of Params (listed {covered} bytes of {}): \
         a field was added to src/params.rs; add it here and to shaders/common.wgsl",
        size_of::<Params>()
    );
    let mut end = 0;
    for (name, _, off, size) in RUST_FIELDS {
        assert_eq!(
            *off, end,
            "Rust field {name} is not where the listed order puts it (padding or reordering)"
        );
        end = off + size;
    }
}

#[test]
fn rust_source_matches_the_field_list() {
    let parsed = rust_source_fields();
    let listed: Vec<(String, String)> = RUST_FIELDS
        .iter()
        .map(|f| (f.0.to_string(), f.1.to_string()))
        .collect();
    assert_eq!(
        parsed, listed,
        "src/params.rs `struct Params` and RUST_FIELDS differ"
    );
}

#[test]
fn wgsl_params_matches_rust_params() {
    let wgsl = wgsl_fields();
    let wgsl_names: Vec<&str> = wgsl.iter().map(|f| f.0.as_str()).collect();
    let rust_names: Vec<&str> = RUST_FIELDS.iter().map(|f| f.0).collect();
    if wgsl_names != rust_names {
        let first = wgsl_names
            .iter()
            .zip(&rust_names)
            .position(|(a, b)| a != b)
            .unwrap_or(wgsl_names.len().min(rust_names.len()));
        panic!(
            "WGSL Params ({} fields) and Rust Params ({} fields) differ from position {first}: WGSL {:?} vs Rust {:?}",
            wgsl_names.len(),
            rust_names.len(),
            wgsl_names.get(first),
            rust_names.get(first)
        );
    }
    let (offsets, size) = wgsl_layout(&wgsl);
    for (k, ((name, wty), (_, rty, roff, _))) in wgsl.iter().zip(RUST_FIELDS).enumerate() {
        assert_eq!(wty, rty, "field {name}: WGSL type {wty}, Rust type {rty}");
        assert_eq!(
            offsets[k], *roff,
            "field {name}: WGSL offset {}, Rust offset {roff}",
            offsets[k]
        );
    }
    assert_eq!(
        size,
        size_of::<Params>(),
        "WGSL Params is {size} bytes, Rust Params {} bytes",
        size_of::<Params>()
    );
}

#[test]
fn params_size_is_a_multiple_of_16() {
    // Uniform buffers are bound in 16-byte units on some backends; the Rust side pads explicitly.
    assert_eq!(size_of::<Params>() % 16, 0);
}
