//! The constants the shaders and the host share, defined once here. The
//! crate uses them as `caustics::abi::*`; build.rs includes this file too
//! and writes them as `#define`s into the `abi.glsl` that glsl/common.glsl
//! includes, so the two sides cannot drift. This file must stay free of
//! dependencies: build.rs compiles it on its own.

/// A shared constant's GLSL spelling.
pub trait GlslValue {
    fn glsl(&self) -> String;
}

impl GlslValue for u32 {
    fn glsl(&self) -> String {
        format!("{self}u")
    }
}

impl GlslValue for i32 {
    fn glsl(&self) -> String {
        format!("{self}")
    }
}

impl GlslValue for f32 {
    fn glsl(&self) -> String {
        // `{:e}` keeps every digit f32 needs and always reads as a float.
        format!("{self:e}")
    }
}

macro_rules! shared_constants {
    ($($(#[doc = $doc:literal])* $name:ident: $ty:ty = $value:expr;)*) => {
        $($(#[doc = $doc])* pub const $name: $ty = $value;)*

        /// Every constant as a GLSL `#define`, its doc as a comment.
        pub fn glsl_defines() -> String {
            let mut out = String::new();
            $(
                $(out.push_str(&format!("//{}\n", $doc));)*
                out.push_str(&format!(
                    "#define {} {}\n",
                    stringify!($name),
                    GlslValue::glsl(&$name)
                ));
            )*
            out
        }
    };
}

shared_constants! {
    /// Photon fates (`photon::PhotonFate`): 0 is a stored caustic photon;
    /// the rest leave sentinels.
    PHOTON_STORED: u32 = 0;
    PHOTON_ESCAPED: u32 = 1;
    PHOTON_DIRECT: u32 = 2;
    PHOTON_EXHAUSTED: u32 = 3;
    /// Sentinel coordinate: far outside any scene, so it sorts last on every
    /// axis and no gather point is ever within the radius of it.
    SENTINEL_COORD: f32 = 1.0e30;

    LIGHT_POINT: u32 = 0;
    LIGHT_RECT: u32 = 1;
    CAMERA_PINHOLE: u32 = 0;
    CAMERA_ORTHOGRAPHIC: u32 = 1;
    MATERIAL_DIFFUSE: u32 = 0;
    MATERIAL_MIRROR: u32 = 1;
    MATERIAL_DIELECTRIC: u32 = 2;
    SHAPE_RECT: u32 = 0;
    SHAPE_PLANE: u32 = 1;
    SHAPE_BOX: u32 = 2;
    SHAPE_SPHERE: u32 = 3;

    /// The scene's fixed-size arrays.
    MAX_LIGHTS: u32 = 8;
    MAX_MATERIALS: u32 = 16;
    MAX_PRIMITIVES: u32 = 64;
    MAX_WAVES: u32 = 16;

    /// Scene features (`GpuScene::features`): a bit per shape from
    /// FEATURE_SHAPE_BASE, per light kind from FEATURE_LIGHT_BASE, per
    /// material kind from FEATURE_MATERIAL_BASE (the water counts as a
    /// dielectric), and these.
    FEATURE_SHAPE_BASE: u32 = 1;
    FEATURE_LIGHT_BASE: u32 = 16;
    FEATURE_MATERIAL_BASE: u32 = 256;
    FEATURE_WATER: u32 = 4096;
    FEATURE_TILES: u32 = 8192;
    FEATURE_AIMED: u32 = 16384;

    /// Aimed emission's projection map: equal-area cells in z = cos(theta)
    /// and phi.
    EMIT_Z_CELLS: u32 = 128;
    EMIT_PHI_CELLS: u32 = 256;
    /// Mixed into the seed of each light's emission points, so that their
    /// scramble is not a photon's stream.
    EMISSION_SALT: u32 = 0x9E37_79B9;

    /// The modes (`render::GatherMode`, `Kernel`, `Output`; the GPU sort's
    /// keys), as their enums' discriminants.
    GATHER_NAIVE: u32 = 0;
    GATHER_SORTED: u32 = 1;
    GATHER_GRID: u32 = 2;
    KERNEL_BOX: u32 = 0;
    KERNEL_CONE: u32 = 1;
    OUTPUT_RADIANCE: u32 = 0;
    OUTPUT_IRRADIANCE: u32 = 1;
    SORT_KEY_COORD: u32 = 0;
    SORT_KEY_CELL: u32 = 1;

    /// The last word of a pixel's gather counts: written by the pass that
    /// finished it, and whether the loop limit cut its work short (0: never
    /// written).
    PIXEL_DONE: u32 = 1;
    PIXEL_CUT_SHORT: u32 = 2;

    /// How far a ray leaves a surface it starts on, m.
    SURFACE_EPSILON: f32 = 1.0e-4;
    /// The water's root finder: march steps, the least step (m), the
    /// refinement's steps and its tolerance (m).
    MARCH_STEPS: i32 = 160;
    MARCH_MIN_STEP: f32 = 1.0e-3;
    REFINE_STEPS: i32 = 12;
    ROOT_TOLERANCE: f32 = 1.0e-6;
    /// The GPU radix sort: bits a pass, buckets, and entries a block.
    RADIX_BITS: u32 = 4;
    RADIX_BUCKETS: u32 = 16;
    RADIX_BLOCK: u32 = 64;
    /// A rect light's shadow rays: a grid of this many strata per edge.
    RECT_LIGHT_SAMPLES: i32 = 4;
}
