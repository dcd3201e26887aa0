//! The Rust ↔ WGSL interface is generated from Rust (`fluidbed::wgsl`, `gpu::interface`); these
//! tests check the generator and everything composed with it, with naga and no adapter:
//! - the generated WGSL structs have, under WGSL's own layout rules (naga's layouter), exactly
//!   the offsets and size of their Rust `#[repr(C)]` twins;
//! - every shader the GPU backend builds parses and validates, so a shader that reads a
//!   `params` field, a constant or a struct member Rust does not define fails here by name;
//! - every binding of every entry point names a buffer or texture of the GPU state table, and
//!   every buffer of the table is bound somewhere, so a renamed buffer fails here by name.

use fluidbed::gpu::buffers::{buffer_sizes, texture_sizes};
use fluidbed::gpu::{entry_bindings, interface, shader_sources, validate_wgsl, BindingKind};
use fluidbed::multigrid::MgLevel;
use fluidbed::params::Params;
use fluidbed::state::StepStats;
use fluidbed::wgsl::SharedStruct;

mod common;

fn params() -> Params {
    let case = common::reduced_bubbling_bed(&[]);
    Params::from_case(&case, &fluidbed::solver::case_grid(&case))
}

/// naga's (name, offset) members and span of the struct `name` in `module`.
fn naga_struct(module: &naga::Module, name: &str) -> (Vec<(String, u32)>, u32) {
    let ty = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("the generated prelude declares no struct {name}"))
        .1;
    match &ty.inner {
        naga::TypeInner::Struct { members, span } => (
            members
                .iter()
                .map(|m| (m.name.clone().unwrap_or_default(), m.offset))
                .collect(),
            *span,
        ),
        other => panic!("{name} is not a struct: {other:?}"),
    }
}

fn assert_same_layout<S: SharedStruct>(module: &naga::Module) {
    let (members, span) = naga_struct(module, S::NAME);
    let rust: Vec<(String, u32)> = S::FIELDS
        .iter()
        .map(|f| (f.name.to_string(), f.offset as u32))
        .collect();
    assert_eq!(
        members,
        rust,
        "WGSL struct {} (left) and its Rust twin (right) differ",
        S::NAME
    );
    assert_eq!(
        span as usize,
        std::mem::size_of::<S>(),
        "WGSL struct {} is {span} bytes, the Rust one {}",
        S::NAME,
        std::mem::size_of::<S>()
    );
}

#[test]
fn generated_structs_have_the_rust_layout() {
    let prelude = interface::prelude();
    let (module, _) = validate_wgsl("prelude", &prelude).unwrap_or_else(|e| panic!("{e}"));
    assert_same_layout::<Params>(&module);
    assert_same_layout::<StepStats>(&module);
    assert_same_layout::<MgLevel>(&module);
    assert_same_layout::<fluidbed::gpu::pressure_solve::CgScalars>(&module);
    assert_same_layout::<fluidbed::state::Statistics>(&module);
    // Uniform buffers are bound in 16-byte units on some backends.
    assert_eq!(std::mem::size_of::<Params>() % 16, 0);
}

/// Every state buffer a shader binds (a `Parcels` or `Fields` member, by name) is an array whose
/// WGSL stride is the member's `element_bytes`, the size the GPU state table allocates and
/// uploads per entry: a vec2 member declared as a scalar array would read half its data.
#[test]
fn every_state_buffer_has_its_element_size_as_its_wgsl_stride() {
    use fluidbed::state::{Fields, Parcels};
    let members: Vec<_> = Parcels::MEMBERS.iter().chain(Fields::MEMBERS).collect();
    let mut checked = std::collections::BTreeSet::new();
    for (label, source) in shader_sources(&params()) {
        let (module, _) = validate_wgsl(label, &source).unwrap_or_else(|e| panic!("{e}"));
        for (_, var) in module.global_variables.iter() {
            let (Some(name), Some(_)) = (&var.name, &var.binding) else {
                continue;
            };
            let Some(m) = members.iter().find(|m| m.name == name) else {
                continue;
            };
            let naga::TypeInner::Array { stride, .. } = module.types[var.ty].inner else {
                panic!("{label}: state buffer {name} is not an array");
            };
            // The i64 scatter packs two i32 planes of the accumulators into each element
            // (`gpu::scatter::pack_accumulators`): twice the stride, half the planes, the same
            // bytes.
            // The CG reads f32 cell members four cells at a time (vec4 blocks), which the table
            // allows by padding every cell member to a multiple of four cells.
            let paired = name == "accumulators" && label.contains("i64") && m.planes % 2 == 0;
            let blocks = m.location == fluidbed::state::Location::Cell && m.element_bytes == 4;
            let ok = stride as usize == m.element_bytes
                || (paired && stride as usize == 2 * m.element_bytes)
                || (blocks && stride == 16);
            assert!(
                ok,
                "{label}: {name} has a WGSL stride of {stride} bytes, the state table {} a {:?} entry",
                m.element_bytes, m.location
            );
            checked.insert(name.clone());
        }
    }
    // Most members are bound by some shader (the rest live in textures or on the host only).
    assert!(
        checked.len() >= members.len() / 2,
        "only {checked:?} checked"
    );
}

#[test]
fn every_shader_validates() {
    for (label, source) in shader_sources(&params()) {
        if let Err(e) = validate_wgsl(label, &source) {
            panic!("{e}");
        }
    }
}

#[test]
fn every_binding_names_a_state_buffer_and_every_buffer_is_bound() {
    let p = params();
    let buffers: Vec<&str> = buffer_sizes(&p).iter().map(|(n, _)| *n).collect();
    let textures: Vec<&str> = texture_sizes(&p).iter().map(|t| t.0).collect();
    let mut bound = std::collections::BTreeSet::new();
    for (label, source) in shader_sources(&p) {
        let (module, info) = validate_wgsl(label, &source).unwrap_or_else(|e| panic!("{e}"));
        for entry in &module.entry_points {
            let bindings = entry_bindings(&module, &info, &entry.name).unwrap();
            for b in bindings {
                let name = b.name.as_str();
                let known = match b.kind {
                    // One uniform: anything else a branch reads is a kernel variant a
                    // dispatch on lavapipe (docs/decisions/0025).
                    BindingKind::Uniform => name == "params",
                    BindingKind::Storage => {
                        buffers.contains(&name) || ["storage_params", "mg_level"].contains(&name)
                    }
                    BindingKind::Texture => {
                        textures.contains(&name.strip_suffix("_out").unwrap_or(name))
                    }
                };
                assert!(
                    known,
                    "{label}: entry point {} binds `{name}` ({:?}, binding {}), which the GPU state (src/gpu/buffers.rs) does not have",
                    entry.name, b.kind, b.binding
                );
                bound.insert(name.strip_suffix("_out").unwrap_or(name).to_string());
            }
        }
    }
    for name in buffers.iter().chain(&textures) {
        assert!(
            bound.contains(*name),
            "GPU buffer or texture {name} is bound by no entry point"
        );
    }
}
