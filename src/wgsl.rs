//! The Rust side of the Rust ↔ WGSL interface, written once: structs the shaders read are
//! declared with [`shared_struct!`], which also records each field's name, WGSL type and
//! offset, so the WGSL declaration is generated from the Rust one (`crate::gpu::interface`
//! puts it in front of every shader) instead of being mirrored by hand.
//!
//! Only types whose WGSL layout equals their Rust `#[repr(C)]` layout implement [`WgslType`]
//! (4-byte scalars), so a generated struct has the same offsets on both sides by construction;
//! `tests/shader_interface.rs` checks that claim with naga's own layout of the generated text.

/// A Rust type with a WGSL twin of the same size and alignment.
pub trait WgslType {
    /// The WGSL spelling.
    const WGSL: &'static str;
}
impl WgslType for u32 {
    const WGSL: &'static str = "u32";
}
impl WgslType for i32 {
    const WGSL: &'static str = "i32";
}
impl WgslType for f32 {
    const WGSL: &'static str = "f32";
}

/// One field of a [`SharedStruct`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Field {
    pub name: &'static str,
    pub wgsl_type: &'static str,
    /// Byte offset in the Rust struct.
    pub offset: usize,
    pub size: usize,
}

/// A `#[repr(C)]` struct whose WGSL declaration is generated ([`declaration`]).
pub trait SharedStruct: bytemuck::Pod {
    const NAME: &'static str;
    /// Every field in declaration order.
    const FIELDS: &'static [Field];
}

/// `struct Name { field: type, ... }` for WGSL.
pub fn declaration<S: SharedStruct>() -> String {
    let mut s = format!("struct {} {{\n", S::NAME);
    for f in S::FIELDS {
        s.push_str(&format!("    {}: {},\n", f.name, f.wgsl_type));
    }
    s.push_str("}\n");
    s
}

/// Declares a `#[repr(C)]` struct shared with the shaders and implements [`SharedStruct`] for
/// it. Attributes and doc comments pass through; every field must be `pub` and of a
/// [`WgslType`] (a field of another type does not compile).
#[macro_export]
macro_rules! shared_struct {
    (
        $(#[$meta:meta])*
        pub struct $name:ident {
            $( $(#[$fmeta:meta])* pub $field:ident : $ty:ty ),* $(,)?
        }
    ) => {
        $(#[$meta])*
        #[repr(C)]
        pub struct $name {
            $( $(#[$fmeta])* pub $field: $ty, )*
        }
        impl $crate::wgsl::SharedStruct for $name {
            const NAME: &'static str = stringify!($name);
            const FIELDS: &'static [$crate::wgsl::Field] = &[$(
                $crate::wgsl::Field {
                    name: stringify!($field),
                    wgsl_type: <$ty as $crate::wgsl::WgslType>::WGSL,
                    offset: ::std::mem::offset_of!($name, $field),
                    size: ::std::mem::size_of::<$ty>(),
                },
            )*];
        }
    };
}

/// A WGSL constant declaration from a Rust value: `const NAME: u32 = 7u;`.
pub trait WgslConst {
    fn wgsl_const(&self, name: &str) -> String;
}
impl WgslConst for u32 {
    fn wgsl_const(&self, name: &str) -> String {
        format!("const {name}: u32 = {self}u;\n")
    }
}
impl WgslConst for i32 {
    fn wgsl_const(&self, name: &str) -> String {
        format!("const {name}: i32 = {self};\n")
    }
}
impl WgslConst for f32 {
    fn wgsl_const(&self, name: &str) -> String {
        // {:?} always prints a decimal point or an exponent, which WGSL needs for an f32.
        format!("const {name}: f32 = {self:?};\n")
    }
}

/// WGSL `const` declarations of Rust constants, each under its own Rust name (or `NAME =
/// expression`): `wgsl_consts![CIC_BITS, CIC_ONE, WG = WORKGROUP_SIZE]`.
#[macro_export]
macro_rules! wgsl_consts {
    ($($name:ident $(= $value:expr)?),* $(,)?) => {{
        let mut s = String::new();
        $( s.push_str(&$crate::wgsl_consts!(@one $name $(= $value)?)); )*
        s
    }};
    (@one $name:ident) => { $crate::wgsl::WgslConst::wgsl_const(&$name, stringify!($name)) };
    (@one $name:ident = $value:expr) => {
        $crate::wgsl::WgslConst::wgsl_const(&$value, stringify!($name))
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    crate::shared_struct! {
        #[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
        pub struct Sample {
            /// a doc comment passes through
            pub count: u32,
            pub value: f32,
            pub delta: i32,
        }
    }

    #[test]
    fn declaration_lists_the_fields_in_order_with_offsets() {
        assert_eq!(
            declaration::<Sample>(),
            "struct Sample {\n    count: u32,\n    value: f32,\n    delta: i32,\n}\n"
        );
        let offsets: Vec<usize> = Sample::FIELDS.iter().map(|f| f.offset).collect();
        assert_eq!(offsets, [0, 4, 8]);
    }

    #[test]
    fn constants_print_as_wgsl() {
        const SEVEN: u32 = 7;
        const MINUS: i32 = -3;
        const HALF: f32 = 0.5;
        const ONE: f32 = 1.0;
        assert_eq!(
            crate::wgsl_consts![SEVEN, MINUS, HALF, ONE, TWICE = 2 * SEVEN],
            "const SEVEN: u32 = 7u;\nconst MINUS: i32 = -3;\nconst HALF: f32 = 0.5;\n\
             const ONE: f32 = 1.0;\nconst TWICE: u32 = 14u;\n"
        );
    }
}
