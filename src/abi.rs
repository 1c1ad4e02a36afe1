//! The constants the shaders and the host share, defined once here. The
//! crate uses them as `caustics::abi::*`; build.rs includes this file too
//! and writes them as `#define`s into the `abi.glsl` that glsl/common.glsl
//! includes, so the two sides cannot drift. This file must stay free of
//! dependencies: build.rs compiles it on its own.

use bytemuck::{Pod, Zeroable};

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
    /// A distant disc of the sky (the sun): parallel light within a cone.
    LIGHT_SUN: u32 = 2;
    /// The sky: a constant radiance from every direction above the horizon,
    /// or an equirectangular map's over the whole sphere.
    LIGHT_SKY: u32 = 3;
    /// A sky light's `map_texel` when it has no map.
    SKY_MAP_NONE: u32 = 0xffffffff;
    /// A sky map's first texel in the asset texels: width, height, cos and
    /// sin of its rotation (`scene::sky_map`).
    SKY_MAP_HEADER_TEXELS: u32 = 1;
    CAMERA_PINHOLE: u32 = 0;
    CAMERA_ORTHOGRAPHIC: u32 = 1;
    MATERIAL_DIFFUSE: u32 = 0;
    MATERIAL_MIRROR: u32 = 1;
    MATERIAL_DIELECTRIC: u32 = 2;
    SHAPE_RECT: u32 = 0;
    SHAPE_PLANE: u32 = 1;
    SHAPE_BOX: u32 = 2;
    SHAPE_SPHERE: u32 = 3;
    /// A convex polyhedron: the intersection of half-spaces (`GpuPlane`s).
    SHAPE_CONVEX: u32 = 4;
    /// A triangle mesh: its BVH's nodes, triangles and normals in the asset
    /// texels (`GpuBvhNode`, `GpuTriangle`, `GpuTriangleNormals`).
    SHAPE_MESH: u32 = 5;
    /// A mesh's BVH is threaded (no stack to traverse it): every node says
    /// where to go when its box is missed or its leaf is done, the next
    /// node after its subtree, or BVH_END. A node whose `count` has
    /// BVH_INTERIOR is interior: its first child is the next node and
    /// `first` is where to go on a miss. Otherwise it is a leaf of
    /// `count >> BVH_LEAF_SHIFT` triangles from `first`, and
    /// `count & BVH_NEXT_MASK` is where to go after it.
    BVH_INTERIOR: u32 = 0x80000000;
    BVH_LEAF_SHIFT: u32 = 27;
    BVH_NEXT_MASK: u32 = 0x07ffffff;
    BVH_END: u32 = 0x07ffffff;

    /// The scene's fixed-size arrays.
    MAX_LIGHTS: u32 = 8;
    MAX_MATERIALS: u32 = 16;
    MAX_PRIMITIVES: u32 = 64;
    MAX_WAVES: u32 = 16;
    /// Dispersive indices (`GpuDispersion`): the materials' and the water's.
    MAX_DISPERSIONS: u32 = 8;
    /// Bounding planes of all convex polyhedra together.
    MAX_PLANES: u32 = 32;
    /// Planes of one convex polyhedron.
    MAX_CONVEX_PLANES: u32 = 16;

    /// Dispersion: a path that meets a dispersive interface picks a
    /// wavelength uniformly in [SPECTRUM_LAMBDA_MIN, SPECTRUM_LAMBDA_MAX] nm
    /// and takes the linear-sRGB weight of its bin (`spectrum`).
    SPECTRUM_BINS: u32 = 48;
    SPECTRUM_LAMBDA_MIN: f32 = 380.0;
    SPECTRUM_LAMBDA_MAX: f32 = 780.0;

    /// Descriptor slots of the resources the shared GLSL files declare
    /// (scene.glsl, water_grid.glsl, photon_gather.glsl), the same in every
    /// kernel that includes them; a kernel's own resources take BINDING_OWN
    /// + 0, 1, .... The host binds by name (`gpu::reflect`), so only the
    /// shaders read these.
    BINDING_SCENE: u32 = 0;
    BINDING_SCENE_TEXELS: u32 = 1;
    BINDING_WATER_GRID: u32 = 2;
    BINDING_PHOTON_TEXELS: u32 = 3;
    BINDING_CELL_START_TEXELS: u32 = 4;
    /// The meshes (BVH nodes, triangles, normals), then the sky maps.
    BINDING_ASSET_TEXELS: u32 = 5;
    BINDING_OWN: u32 = 6;

    /// Scene features (`GpuScene::features`): a bit per shape from
    /// FEATURE_SHAPE_BASE (8 bits: room for 8 shapes), per light kind from
    /// FEATURE_LIGHT_BASE (4), per material kind from FEATURE_MATERIAL_BASE
    /// (4; the water counts as a dielectric), and these. Every bit is its
    /// own (scene::layout's test): a shared bit compiles a feature's code
    /// into every pipeline of a scene with the other.
    FEATURE_SHAPE_BASE: u32 = 1;
    FEATURE_LIGHT_BASE: u32 = 1 << 8;
    FEATURE_MATERIAL_BASE: u32 = 1 << 12;
    FEATURE_WATER: u32 = 1 << 16;
    FEATURE_TILES: u32 = 1 << 17;
    FEATURE_AIMED: u32 = 1 << 18;
    /// A dispersive material or water: paths carry a wavelength.
    FEATURE_DISPERSION: u32 = 1 << 19;
    /// The water's surface is the simulated grid (glsl/water_grid.glsl).
    FEATURE_WATER_GRID: u32 = 1 << 20;

    /// The simulated grid's buffer: WATER_GRID_HEADER words (max |c|, max
    /// |c[i+1][j] - c[i][j]|, max |c[i][j+1] - c[i][j]|, unused), then the
    /// N x N control points, row-major.
    WATER_GRID_HEADER: u32 = 4;

    /// Aimed emission's projection map: equal-area cells in z = cos(theta)
    /// and phi.
    EMIT_Z_CELLS: u32 = 128;
    EMIT_PHI_CELLS: u32 = 256;
    /// Mixed into the seed of each light's emission points, so that their
    /// scramble is not a photon's stream.
    EMISSION_SALT: u32 = 0x9E37_79B9;
    /// Mixed into the seed of each pixel's wavelength sequence.
    WAVELENGTH_SALT: u32 = 0x85EB_CA6B;

    /// The modes (`render::GatherMode`, `Kernel`, `Output`; the GPU sort's
    /// keys), as their enums' discriminants.
    GATHER_NAIVE: u32 = 0;
    GATHER_SORTED: u32 = 1;
    GATHER_GRID: u32 = 2;
    KERNEL_BOX: u32 = 0;
    KERNEL_CONE: u32 = 1;
    OUTPUT_RADIANCE: u32 = 0;
    OUTPUT_IRRADIANCE: u32 = 1;
    /// `render::Estimator`: progressive (a global radius a pass) or
    /// stochastic progressive photon mapping (a radius a pixel).
    ESTIMATOR_PPPM: u32 = 0;
    ESTIMATOR_SPPM: u32 = 1;
    SORT_KEY_COORD: u32 = 0;
    SORT_KEY_CELL: u32 = 1;

    /// The last word of a pixel's gather counts: written by the pass that
    /// finished it, and whether the loop limit cut its work short (0: never
    /// written).
    PIXEL_DONE: u32 = 1;
    PIXEL_CUT_SHORT: u32 = 2;

    /// Light tracing's per-pass sums, words a pixel: for each half of the
    /// map (`photon_half`), SPLAT_HALF_WORDS: each channel's power in fixed
    /// point as two words (low 0..3, high 4..7, 64 bits: adds in any order
    /// give the same sum), and the photons binned (word 3).
    SPLAT_HALF_WORDS: u32 = 8;
    SPLAT_WORDS: u32 = 16;
    /// A photon is binned into the pixel it projects to when it lies within
    /// this many footprint widths of the plane of the pixel's target.
    SPLAT_PLANE_TOLERANCE: f32 = 1.0;
    /// The combination of light tracing with the gather
    /// (`render::splat::combine`): G's bias counts where G and S lie apart
    /// by more than this many standard deviations of their noise over a
    /// 3×3 neighbourhood, and a pixel takes the largest weight of at least
    /// SPLAT_SPREAD_WEIGHT within SPLAT_REACH_RADII gather radii, at most
    /// SPLAT_MAX_REACH pixels away, if larger than its own.
    SPLAT_BIAS_KAPPA: f32 = 3.0;
    SPLAT_SPREAD_WEIGHT: f32 = 0.5;
    SPLAT_REACH_RADII: f32 = 1.5;
    SPLAT_MAX_REACH: u32 = 8;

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
    /// A rect light's shadow rays: a grid of this many strata per edge (a
    /// sky map's: half the columns for each of its two strategies, so even).
    RECT_LIGHT_SAMPLES: i32 = 4;

    /// Workgroup sizes: the 2D kernels' side (image and photon-map
    /// kernels), the 1D kernels' (the sort's passes, permute, fill), the
    /// one-workgroup scans', and the staged pass 2's hit queues'. The
    /// shaders declare their local size with these; pipelines read it back
    /// from the SPIR-V (`ComputePipeline::local_size`).
    WORKGROUP_SIDE: u32 = 8;
    LINEAR_GROUP: u32 = 64;
    SCAN_GROUP: u32 = 256;
    HIT_GROUP_SIZE: u32 = 64;

    /// SPPM's first radius at a pixel's visible point: one of
    /// SPPM_RADIUS_STEPS radii, ε·2^(-j/2) for j = 0, 1, ..., grown from the
    /// smallest until a ring's photon count differs from its ball's by
    /// more than SPPM_RADIUS_KAPPA standard deviations
    /// (`render::sppm::first_radius`).
    SPPM_RADIUS_KAPPA: f32 = 3.0;
    SPPM_RADIUS_STEPS: u32 = 10;

    /// The grid gather's reach for a radius r: r GATHER_REACH_SCALE +
    /// GATHER_REACH_MARGIN (m), a little over r, so that rounding in the
    /// rows' arithmetic cannot lose a photon at the edge (photons are within
    /// r by the gather's own test).
    GATHER_REACH_SCALE: f32 = 1.0001;
    GATHER_REACH_MARGIN: f32 = 1.0e-6;
}

/// How a field of a shared struct is declared in GLSL.
pub trait GlslField {
    fn declare(name: &str) -> String;
}

/// A shared struct, by its GLSL name.
pub trait GlslStruct {
    const GLSL_NAME: &'static str;
}

macro_rules! glsl_field {
    ($($t:ty => $glsl:literal),* $(,)?) => {
        $(impl GlslField for $t {
            fn declare(name: &str) -> String {
                format!("{} {name}", $glsl)
            }
        })*
    };
}

glsl_field! {
    u32 => "uint", f32 => "float", [f32; 2] => "vec2", [f32; 3] => "vec3", [f32; 4] => "vec4",
    [u32; 3] => "uvec3", [u32; 4] => "uvec4",
}

impl<T: GlslStruct, const N: usize> GlslField for [T; N] {
    fn declare(name: &str) -> String {
        format!("{} {name}[{N}]", T::GLSL_NAME)
    }
}

/// A shared struct's members (name, byte offset) in order, and its size, as
/// Rust lays it out.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct StructLayout {
    pub glsl_name: &'static str,
    pub fields: Vec<(&'static str, u32)>,
    pub size: u32,
}

/// Each shared struct once: its Rust definition (`#[repr(C)]`, `Pod`) and,
/// for build.rs, its GLSL declaration with the fields' docs as comments.
/// Field order and padding follow std430 (and std140 for the scene's uniform
/// block); tests/layout.rs checks the offsets the compiled shaders give
/// against `offset_of!`.
macro_rules! shared_structs {
    ($(
        $glsl:literal =>
        $(#[$meta:meta])*
        pub struct $name:ident {
            $($(#[doc = $doc:literal])* pub $field:ident: $ty:ty,)*
        }
    )*) => {
        $(
            $(#[$meta])*
            #[repr(C)]
            pub struct $name {
                $($(#[doc = $doc])* pub $field: $ty,)*
            }

            impl GlslStruct for $name {
                const GLSL_NAME: &'static str = $glsl;
            }

            impl GlslField for $name {
                fn declare(name: &str) -> String {
                    format!("{} {name}", $glsl)
                }
            }
        )*

        /// Every shared struct's Rust layout, to hold against the compiled
        /// shaders' (tests/layout.rs).
        pub fn struct_layouts() -> Vec<StructLayout> {
            vec![$(
                StructLayout {
                    glsl_name: $glsl,
                    fields: vec![$((stringify!($field), std::mem::offset_of!($name, $field) as u32)),*],
                    size: std::mem::size_of::<$name>() as u32,
                },
            )*]
        }

        /// Every shared struct as a GLSL declaration.
        pub fn glsl_structs() -> String {
            let mut out = String::new();
            $(
                out.push_str(&format!("struct {} {{\n", $glsl));
                $(
                    $(out.push_str(&format!("    //{}\n", $doc));)*
                    out.push_str(&format!("    {};\n", <$ty as GlslField>::declare(stringify!($field))));
                )*
                out.push_str("};\n\n");
            )*
            out
        }
    };
}

shared_structs! {
    "Camera" =>
    /// Rays start at origin + (right, up) * ndc * half extent; a pinhole camera's
    /// half extents are tan(fov / 2) (times the aspect ratio) at unit distance.
    #[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
    pub struct GpuCamera {
        pub origin: [f32; 3],
        pub kind: u32,
        pub forward: [f32; 3],
        pub half_width: f32,
        pub right: [f32; 3],
        pub half_height: f32,
        pub up: [f32; 3],
        pub _pad0: f32,
    }

    "Light" =>
    #[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
    pub struct GpuLight {
        /// point: position; rect: centre; sun: the centre of the disc its
        /// photons leave, upstream of the scene
        pub position: [f32; 3],
        pub kind: u32,
        /// rect: full edge vectors; the rect is centre +- edge / 2; sun: the
        /// disc's radii (the disc is centre + a edge_u + b edge_v, a² + b² <= 1)
        pub edge_u: [f32; 3],
        /// this light emits photons [begin, end) of the map
        pub photon_begin: u32,
        pub edge_v: [f32; 3],
        pub photon_end: u32,
        /// rect: the side it emits into; sun: the direction its light travels
        pub normal: [f32; 3],
        pub area: f32,
        /// point: intensity W/sr; rect, sky: radiance W/(m^2 sr); sun:
        /// irradiance W/m^2 across its rays; per channel
        pub emission: [f32; 3],
        /// aimed emission: this light's cells in the emission table
        pub emit_cell_offset: u32,
        /// W per photon per channel: the light's power / photons emitted
        /// (aimed: times the marked solid angle over 4 pi, or over pi for a
        /// rect, whose photons also take the cosine at emission)
        pub photon_power: [f32; 3],
        /// 0: uniform emission
        pub emit_cell_count: u32,
        /// sun: cos of the cone's half angle, and its solid angle (0: a
        /// directional light, whose direction is -normal)
        pub cone_cos: f32,
        pub cone_solid_angle: f32,
        /// sky: the radius of the ball its photons are aimed at (`position`
        /// its centre)
        pub ball_radius: f32,
        /// sky: where its map starts in the asset texels (SKY_MAP_NONE:
        /// a constant radiance)
        pub map_texel: u32,
    }

    "Material" =>
    #[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
    pub struct GpuMaterial {
        /// diffuse: albedo; mirror: reflectance
        pub color: [f32; 3],
        pub kind: u32,
        /// diffuse tiles: the second albedo of the checker
        pub tile_color: [f32; 3],
        /// 0: no tiles
        pub tile_size: f32,
        pub grout_color: [f32; 3],
        pub grout_width: f32,
        /// dielectric
        pub ior: f32,
        /// dielectric: 1 + the index of its `GpuDispersion`, 0 if it has none
        pub dispersion: u32,
        pub _pad1: u32,
        pub _pad2: u32,
    }

    "Primitive" =>
    /// One surface: rect (a = centre, b, c = the full edges over their squared
    /// lengths, so dot(q, b) is q's coordinate along b in [-1/2, 1/2]; n = unit
    /// normal, b x c), plane (a = point, n = unit normal), box (a = min,
    /// b = max), sphere (a = centre, radius), convex (a = min, b = max of its
    /// bounds, `planes`), mesh (a = min, b = max of its bounds, `planes` =
    /// its BVH's root node, radius 1 if smooth, else 0).
    #[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
    pub struct GpuPrimitive {
        pub a: [f32; 3],
        pub shape: u32,
        pub b: [f32; 3],
        pub material: u32,
        pub c: [f32; 3],
        pub radius: f32,
        pub n: [f32; 3],
        /// convex: its planes, first | count << 16 (`GpuScene::planes`)
        pub planes: u32,
    }

    "Wave" =>
    #[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
    pub struct GpuWave {
        pub amplitude: f32,
        pub kx: f32,
        pub ky: f32,
        /// phase - omega(k) * t, evaluated on the CPU for the frame's time
        pub phase: f32,
    }

    "Dispersion" =>
    /// n^2(lambda) = 1 + sum b_i lambda^2 / (lambda^2 - c_i), lambda in um
    #[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
    pub struct GpuDispersion {
        pub b: [f32; 4],
        pub c: [f32; 4],
    }

    "SpectrumBin" =>
    /// The linear-sRGB weight of a wavelength in this bin
    #[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
    pub struct GpuSpectrumBin {
        pub weight: [f32; 3],
        pub _pad0: f32,
    }

    "Plane" =>
    /// The half-space dot(normal, p) <= offset (normal: unit, outward)
    #[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
    pub struct GpuPlane {
        pub normal: [f32; 3],
        pub offset: f32,
    }

    "Scene" =>
    #[derive(Clone, Copy, Debug, Pod, Zeroable)]
    pub struct GpuScene {
        pub camera: GpuCamera,
        /// where photons can land
        pub bounds_min: [f32; 3],
        pub light_count: u32,
        pub bounds_max: [f32; 3],
        pub primitive_count: u32,
        pub sky_radiance: [f32; 3],
        pub ambient_irradiance: f32,
        /// the water's extent in x, y
        pub water_min: [f32; 2],
        pub water_max: [f32; 2],
        pub water_rest_height: f32,
        pub water_ior: f32,
        /// sum |A|: the surface stays within rest +- this
        pub water_amplitude_sum: f32,
        /// sum |A| |k|: bound on |grad h|
        pub water_slope_bound: f32,
        pub wave_count: u32,
        pub has_water: u32,
        /// 1 + the index of the water's `GpuDispersion`, 0 if it has none
        pub water_dispersion: u32,
        /// nodes per side of the simulated grid (0: the sines)
        pub water_grid_side: u32,
        /// where the meshes' triangles and their normals start in the mesh
        /// texels (the BVH nodes start at 0)
        pub mesh_triangles_texel: u32,
        pub mesh_normals_texel: u32,
        pub _pad_mesh0: u32,
        pub _pad_mesh1: u32,
        pub lights: [GpuLight; MAX_LIGHTS as usize],
        pub materials: [GpuMaterial; MAX_MATERIALS as usize],
        pub primitives: [GpuPrimitive; MAX_PRIMITIVES as usize],
        pub waves: [GpuWave; MAX_WAVES as usize],
        pub dispersions: [GpuDispersion; MAX_DISPERSIONS as usize],
        pub spectrum: [GpuSpectrumBin; SPECTRUM_BINS as usize],
        pub planes: [GpuPlane; MAX_PLANES as usize],
    }

    "Photon" =>
    /// One photon-map slot (`Photon` in abi.glsl, std430, 32 bytes).
    #[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
    pub struct Photon {
        pub position: [f32; 3],
        /// A [`PhotonFate`] as u32.
        pub flags: u32,
        /// W per channel: the emitting light's power over the photons it
        /// emitted, times any mirror reflectance on the way.
        pub power: [f32; 3],
        /// Direction of travel when it landed, octahedral-encoded
        /// ([`encode_direction`]); the gather only needs its side.
        pub direction: u32,
    }

    "PhotonPassParams" =>
    #[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
    pub struct PhotonPassParams {
        pub map_side: u32,
        pub seed: u32,
        pub max_bounces: u32,
        /// 1: photons are stored at direct hits too (the map holds all light).
        pub store_direct: u32,
        /// Iterations of the shader's last loop, which tells whether the
        /// device's limit on loop iterations cut a trace short.
        pub loop_probe: u32,
        pub _pad0: u32,
        pub _pad1: u32,
        pub _pad2: u32,
    }

    "GatherParams" =>
    #[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
    pub struct GatherParams {
        pub width: u32,
        pub height: u32,
        /// Naive: every slot of the map; sorted: the stored count.
        pub photon_count: u32,
        pub sort_axis: u32,
        /// Scene units.
        pub gather_radius: f32,
        /// As in `PhotonPassParams`.
        pub loop_probe: u32,
        /// The band of image rows the stages work on.
        pub band_first_row: u32,
        pub band_rows: u32,
        /// Grid gather: the cell grid (see `photon::Grid`).
        pub grid_min: [f32; 3],
        pub _pad0: u32,
        /// per axis: boxes, long along the rows (see photon/grid.rs)
        pub cell_size: [f32; 3],
        /// Progressive rendering: the pass, from 0 (which samples pixel
        /// centres and the rect lights' cell centres).
        pub pass_index: u32,
        pub inv_cell_size: [f32; 3],
        /// `progressive::pass_seed(seed, pass_index)`.
        pub pass_seed: u32,
        pub grid_dims: [u32; 3],
        /// The render's seed, the same in every pass (each pixel's sequence
        /// of camera samples is keyed by it).
        pub seed: u32,
        /// SPPM: the share of a pass's photons a pixel's count keeps
        /// (`Settings::alpha`).
        pub alpha: f32,
        /// 1 in the first pass of this render (SPPM: the statistics start
        /// over); a part of a render (`--part`) starts past pass 0.
        pub first_pass: u32,
        pub _pad1: u32,
        pub _pad2: u32,
    }

    "AccumulateParams" =>
    /// Push constants of glsl/accumulate.comp.
    #[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
    pub struct AccumulateParams {
        pub width: u32,
        pub height: u32,
        /// 1: the sums are set to this pass, not added to.
        pub first_pass: u32,
        /// 1 (sppm): the largest pixel radius is taken into its buffer.
        pub track_radius: u32,
        /// 1: light tracing's pass sums are added into the splat sums.
        pub splat: u32,
        /// 1 / `SplatParams::quanta_per_watt`
        pub watts_per_quantum: f32,
        pub _pad0: u32,
        pub _pad1: u32,
    }

    "DisplayParams" =>
    /// Push constants of glsl/display.comp: the viewer's frame.
    #[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
    pub struct DisplayParams {
        pub width: u32,
        pub height: u32,
        /// passes in the sums (at least 1)
        pub passes: u32,
        /// 1: add SPPM's photon estimate from the pixel statistics
        pub sppm: u32,
        pub exposure: f32,
        /// 1: pack blue, green, red, alpha (the window's byte order)
        pub blue_first: u32,
        /// 1: combine light tracing's estimate (glsl/splat_combine.glsl)
        pub splat: u32,
        pub _pad1: u32,
    }

    "WaterStepParams" =>
    /// Push constants of glsl/water_step.comp: one leapfrog step of the
    /// damped wave equation, next = c + keep (c - prev) + (cx dxx c + cy
    /// dyy c) scale: (2 c - (1 - h) prev + ...) / (1 + h) with h = damping
    /// dt / 2, written so that a level surface (c = prev, no curvature)
    /// stays exactly level in floating point.
    #[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
    pub struct WaterStepParams {
        pub side: u32,
        /// (speed dt / dx)^2 and (speed dt / dy)^2
        pub cx: f32,
        pub cy: f32,
        /// (1 - h) / (1 + h) and 1 / (1 + h)
        pub keep: f32,
        pub scale: f32,
        pub _pad0: u32,
        pub _pad1: u32,
        pub _pad2: u32,
    }

    "WaterDropParams" =>
    /// Push constants of glsl/water_drop.comp: a Gaussian bump at rest.
    #[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
    pub struct WaterDropParams {
        pub side: u32,
        pub amplitude: f32,
        /// the centre in grid units (node i at i + 0.5)
        pub centre: [f32; 2],
        /// 1 / (2 sigma^2) in grid units along x and y
        pub falloff: [f32; 2],
        pub _pad0: u32,
        pub _pad1: u32,
    }

    "PixelPath" =>
    /// Per pixel of a band: the sky its camera walk saw and its queued hits.
    #[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
    pub struct PixelPath {
        /// radiance of the path's rays that left the scene
        pub sky: [f32; 3],
        /// its diffuse hits are queue slots [first_hit, first_hit + hit_count)
        pub first_hit: u32,
        pub hit_count: u32,
        /// 1: the device's loop limit cut the walk short
        pub loop_limit: u32,
        /// SPPM: which of its hits (from 0) is the pixel's visible point
        pub primary_hit: u32,
        pub _pad0: u32,
    }

    "ShadingPoint" =>
    /// One queued diffuse hit of a camera path.
    #[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
    pub struct ShadingPoint {
        pub position: [f32; 3],
        /// the image's pixel (row-major) whose path ends here
        pub pixel: u32,
        /// facing the path
        pub normal: [f32; 3],
        /// SPPM: the queue slot of that pixel's visible point
        pub primary_slot: u32,
        /// path weight * albedo / pi; 1 for the irradiance output
        pub weight: [f32; 3],
        pub _pad2: u32,
    }

    "DirectResult" =>
    /// Direct irradiance at one queued hit.
    #[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
    pub struct DirectResult {
        pub irradiance: [f32; 3],
        pub loop_limit: u32,
    }

    "GatherResult" =>
    /// What one queued hit sends along its path, and its gather counts.
    #[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
    pub struct GatherResult {
        pub radiance: [f32; 3],
        /// photons tested
        pub visited: u32,
        /// photons within the radius that passed the normal test
        pub contributing: u32,
        /// 1: the device's loop limit cut its shadow rays or gather short
        pub loop_limit: u32,
        /// SPPM: the radius it gathered with (its pixel's)
        pub radius: f32,
        /// SPPM: the photons the pixel's statistics count for it (its
        /// visible point's; see `render::sppm::first_gather` for the first pass)
        pub photons: f32,
        /// SPPM: the photons' share, kernel-weighted power times the path's
        /// weight, apart from `radiance` (which is then the rest)
        pub photon_flux: [f32; 3],
        pub _pad1: u32,
    }

    "PixelStatistics" =>
    /// SPPM's state of one pixel across passes (Hachisuka & Jensen 2009):
    /// its photon count N, its radius R and the flux τ gathered within R,
    /// rescaled to it; the pixel's photon estimate is τ / (passes π R²).
    #[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
    pub struct PixelStatistics {
        pub flux: [f32; 3],
        pub photons: f32,
        /// 0 until the pixel's first visible point sets it
        pub radius: f32,
        pub _pad0: u32,
        pub _pad1: u32,
        pub _pad2: u32,
    }

    "SplatTarget" =>
    /// Per pixel, this pass: the diffuse point its camera ray meets with no
    /// specular vertex before it, where light tracing bins the photons that
    /// land in the pixel (glsl/splat.comp).
    #[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
    pub struct SplatTarget {
        pub position: [f32; 3],
        /// 1: the ray meets a diffuse surface first; 0: no splat this pass
        pub direct: u32,
        /// facing the camera
        pub normal: [f32; 3],
        /// the surface area the pixel sees there, m²
        pub footprint: f32,
        /// the weight the pixel's binned power takes (`photon_weight`)
        pub weight: [f32; 3],
        pub _pad0: u32,
    }

    "SplatParams" =>
    /// Push constants of glsl/splat.comp.
    #[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
    pub struct SplatParams {
        pub camera: GpuCamera,
        pub width: u32,
        pub height: u32,
        /// slots of the map read (sentinels are skipped)
        pub photon_count: u32,
        /// fixed-point quanta a watt (`render::splat::quanta_per_watt`)
        pub quanta_per_watt: f32,
        /// invocations a row of the dispatch
        pub row_invocations: u32,
        pub _pad0: u32,
        pub _pad1: u32,
        pub _pad2: u32,
    }

    "SplatSum" =>
    /// Per pixel, over the passes: the light-tracing estimate's sum (each
    /// pass's binned power times its weight over the footprint) and the
    /// photons binned, for each half of the map, and the passes whose ray
    /// met a diffuse surface first.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
    pub struct SplatSum {
        /// each half of the map's photons (`photon_half`) apart
        pub value: [f32; 3],
        pub photons: f32,
        pub other_value: [f32; 3],
        pub other_photons: f32,
        pub direct_passes: u32,
        /// the last pass's target's footprint, m²
        pub footprint: f32,
        pub _pad1: u32,
        pub _pad2: u32,
    }

    "HitQueue" =>
    /// The hit queue's length and the indirect dispatch over it.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
    pub struct HitQueue {
        pub groups_x: u32,
        pub groups_y: u32,
        pub groups_z: u32,
        pub count: u32,
    }

    "SortParams" =>
    /// Push constants of the GPU sort's passes (`SortParams` in
    /// abi.glsl).
    #[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
    pub struct SortParams {
        pub grid_min: [f32; 3],
        /// Slots of the photon map sorted.
        pub photon_count: u32,
        pub inv_cell_size: [f32; 3],
        /// SORT_KEY_COORD or SORT_KEY_CELL
        pub key_kind: u32,
        pub grid_dims: [u32; 3],
        pub sort_axis: u32,
        /// the digit's lowest bit in this pass
        pub shift: u32,
        /// cell gather: the table holds cells 0 ..= cell_count
        pub cell_count: u32,
        pub _pad0: u32,
        /// The scan pass: the words it scans (0: a radix pass's histogram, as
        /// long as the entries' `SortCount` says).
        pub scan_length: u32,
    }

    "SortCount" =>
    /// How many entries the GPU sort holds, written on the device by its
    /// entries' scan (`SortCount` in abi.glsl), and the indirect
    /// dispatches over their blocks and over the entries.
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
    pub struct SortCount {
        pub entries: u32,
        pub blocks: u32,
        pub block_groups_x: u32,
        pub block_groups_y: u32,
        pub block_groups_z: u32,
        pub entry_groups_x: u32,
        pub entry_groups_y: u32,
        pub entry_groups_z: u32,
    }
}

/// A node of a mesh's bounding volume hierarchy (`BVH_INTERIOR`): two
/// texels of the mesh buffer, which glsl/mesh.glsl reads as `lo`, `first`
/// (texel 0) and `hi`, `count` (texel 1). Read as texels, not declared in
/// GLSL: the assertions below hold the layout it reads.
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
#[repr(C)]
pub struct GpuBvhNode {
    pub lo: [f32; 3],
    pub first: u32,
    pub hi: [f32; 3],
    pub count: u32,
}

/// A mesh triangle's corners in world space: three texels, a corner each.
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
#[repr(C)]
pub struct GpuTriangle {
    pub v0: [f32; 3],
    pub _pad0: u32,
    pub v1: [f32; 3],
    pub _pad1: u32,
    pub v2: [f32; 3],
    pub _pad2: u32,
}

/// A smooth mesh triangle's unit shading normals at its corners: three
/// texels, as `GpuTriangle`'s corners.
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
#[repr(C)]
pub struct GpuTriangleNormals {
    pub n0: [f32; 3],
    pub _pad0: u32,
    pub n1: [f32; 3],
    pub _pad1: u32,
    pub n2: [f32; 3],
    pub _pad2: u32,
}

const _: () = {
    use std::mem::{offset_of, size_of};
    assert!(offset_of!(GpuBvhNode, first) == 12 && offset_of!(GpuBvhNode, hi) == 16);
    assert!(offset_of!(GpuBvhNode, count) == 28 && size_of::<GpuBvhNode>() == 32);
    assert!(offset_of!(GpuTriangle, v1) == 16 && offset_of!(GpuTriangle, v2) == 32);
    assert!(offset_of!(GpuTriangleNormals, n1) == 16 && offset_of!(GpuTriangleNormals, n2) == 32);
    // A sky map's shadow rays split the grid's columns between two strategies.
    assert!(RECT_LIGHT_SAMPLES % 2 == 0);
};

/// The pipelines' specialization constants, written once: field i is
/// `constant_id = i`, its GLSL name after `=>`; build.rs writes
/// `#define SPEC_ID_<NAME> i` for the shaders' `layout(constant_id = …)`.
macro_rules! spec_constants {
    (
        $(#[$meta:meta])*
        pub struct $name:ident {
            $($(#[doc = $doc:literal])* pub $field:ident: u32 => $glsl:ident,)*
        }
    ) => {
        $(#[$meta])*
        #[repr(C)]
        pub struct $name {
            $($(#[doc = $doc])* pub $field: u32,)*
        }

        impl $name {
            /// The constants' GLSL names, in `constant_id` order.
            pub const GLSL_NAMES: &'static [&'static str] = &[$(stringify!($glsl)),*];

            /// The constants as `ComputePipeline::new` takes them.
            pub fn words(&self) -> &[u32] {
                bytemuck::cast_slice(std::slice::from_ref(self))
            }
        }

        /// Every specialization constant's id as a GLSL `#define`.
        pub fn glsl_spec_ids() -> String {
            $name::GLSL_NAMES
                .iter()
                .enumerate()
                .map(|(id, name)| format!("#define SPEC_ID_{name} {id}\n"))
                .collect()
        }
    };
}

spec_constants! {
    /// Fixed when a pipeline is made, so only the chosen paths are compiled.
    /// Pass 2 takes them all; pass 1 the scene's (its features and counts).
    #[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
    pub struct GatherConstants {
        /// `GpuScene::features`: what the scene holds.
        pub scene_features: u32 => SCENE_FEATURES,
        pub gather_mode: u32 => GATHER_MODE,
        pub kernel: u32 => KERNEL,
        pub output_kind: u32 => OUTPUT_KIND,
        /// 1: no shadow rays; the direct light is in the photon map.
        pub direct_from_photons: u32 => DIRECT_FROM_PHOTONS,
        /// Specular bounces followed along a camera path.
        pub trace_depth: u32 => TRACE_DEPTH,
        /// `render::Estimator`: the gather radius global or per pixel.
        pub estimator: u32 => ESTIMATOR,
        /// 1: pass 2 writes each pixel's light-tracing target (`Splat`).
        pub splat: u32 => SPLAT,
        /// The scene's lights, primitives and waves: the loops over them get
        /// constant bounds (glsl/scene.glsl).
        pub light_count: u32 => LIGHT_COUNT,
        pub primitive_count: u32 => PRIMITIVE_COUNT,
        pub wave_count: u32 => WAVE_COUNT,
    }
}

/// Where the scene's arrays start in the scene buffer's texel view (16 bytes
/// a texel; glsl/scene.glsl reads them so), and their elements' sizes in
/// texels, from the structs' own layout.
pub fn glsl_scene_texels() -> String {
    use std::mem::{offset_of, size_of};
    let texel = |bytes: usize| bytes / 16;
    [
        ("SCENE_LIGHTS_TEXEL", texel(offset_of!(GpuScene, lights))),
        (
            "SCENE_MATERIALS_TEXEL",
            texel(offset_of!(GpuScene, materials)),
        ),
        (
            "SCENE_PRIMITIVES_TEXEL",
            texel(offset_of!(GpuScene, primitives)),
        ),
        ("SCENE_WAVES_TEXEL", texel(offset_of!(GpuScene, waves))),
        (
            "SCENE_DISPERSIONS_TEXEL",
            texel(offset_of!(GpuScene, dispersions)),
        ),
        (
            "SCENE_SPECTRUM_TEXEL",
            texel(offset_of!(GpuScene, spectrum)),
        ),
        ("SCENE_PLANES_TEXEL", texel(offset_of!(GpuScene, planes))),
        ("LIGHT_TEXELS", texel(size_of::<GpuLight>())),
        ("MATERIAL_TEXELS", texel(size_of::<GpuMaterial>())),
        ("PRIMITIVE_TEXELS", texel(size_of::<GpuPrimitive>())),
        ("BVH_NODE_TEXELS", texel(size_of::<GpuBvhNode>())),
        ("TRIANGLE_TEXELS", texel(size_of::<GpuTriangle>())),
        ("PHOTON_TEXELS", texel(size_of::<Photon>())),
        ("SPLAT_TARGET_TEXELS", texel(size_of::<SplatTarget>())),
        ("SPLAT_SUM_TEXELS", texel(size_of::<SplatSum>())),
        (
            "TRIANGLE_NORMALS_TEXELS",
            texel(size_of::<GpuTriangleNormals>()),
        ),
    ]
    .iter()
    .map(|(name, value)| format!("#define {name} {value}u\n"))
    .collect()
}
