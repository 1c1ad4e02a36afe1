// Structs shared with Rust (src/scene/layout.rs, src/photon/mod.rs,
// src/render/params.rs), std430: tests/layout.rs checks every offset against
// this file's compiled SPIR-V. The shared constants come from src/abi.rs,
// through the abi.glsl build.rs generates.

#ifndef CAUSTICS_COMMON_GLSL
#define CAUSTICS_COMMON_GLSL

#extension GL_EXT_control_flow_attributes : require

#include "abi.glsl"

#define PI 3.14159265358979
#define INF 1.0e30

// Scene features (src/scene/layout.rs `features`; the bases in abi.glsl).
#define FEATURE_SHAPE(shape) (FEATURE_SHAPE_BASE << (shape))
#define FEATURE_LIGHT(kind) (FEATURE_LIGHT_BASE << (kind))
#define FEATURE_MATERIAL(kind) (FEATURE_MATERIAL_BASE << (kind))

// Rays start at origin + (right, up) * ndc * half extent; a pinhole camera's
// half extents are tan(fov / 2) (times the aspect ratio) at unit distance.
struct Camera {
    vec3 origin;
    uint kind;
    vec3 forward;
    float half_width;
    vec3 right;
    float half_height;
    vec3 up;
    float _pad0;
};

struct Light {
    vec3 position;     // point: position; rect: centre
    uint kind;
    vec3 edge_u;       // rect: full edge vectors; the rect is centre +- edge / 2
    uint photon_begin; // this light emits photons [begin, end) of the map
    vec3 edge_v;
    uint photon_end;
    vec3 normal;       // rect: the side it emits into
    float area;
    vec3 emission;     // point: intensity W/sr; rect: radiance W/(m^2 sr); per channel
    uint emit_cell_offset;  // aimed emission: this light's cells in the emission table
    vec3 photon_power; // W per photon per channel: the light's power / photons emitted
                       // (aimed: times the marked solid angle over 4 pi, or over pi for a
                       // rect, whose photons also take the cosine at emission)
    uint emit_cell_count;   // 0: uniform emission
};

struct Material {
    vec3 color;        // diffuse: albedo; mirror: reflectance
    uint kind;
    vec3 tile_color;   // diffuse tiles: the second albedo of the checker
    float tile_size;   // 0: no tiles
    vec3 grout_color;
    float grout_width;
    float ior;         // dielectric
    uint _pad0;
    uint _pad1;
    uint _pad2;
};

// One surface: rect (a = centre, b, c = the full edges over their squared
// lengths, so dot(q, b) is q's coordinate along b in [-1/2, 1/2]; n = unit
// normal, b x c), plane (a = point, n = unit normal), box (a = min,
// b = max), sphere (a = centre, radius).
struct Primitive {
    vec3 a;
    uint shape;
    vec3 b;
    uint material;
    vec3 c;
    float radius;
    vec3 n;
    uint _pad0;
};

struct Wave {
    float amplitude;
    float kx;
    float ky;
    float phase;    // phase - omega(k) * t, evaluated on the CPU for the frame's time
};

// Where Scene's arrays start in the scene buffer's texel view (16 bytes a
// texel; scene.glsl reads them so), and their elements' sizes in texels.
// tests/layout.rs checks them against the Rust struct.
#define SCENE_LIGHTS_TEXEL 10u
#define SCENE_MATERIALS_TEXEL 58u
#define SCENE_PRIMITIVES_TEXEL 122u
#define SCENE_WAVES_TEXEL 378u
#define LIGHT_TEXELS 6u
#define MATERIAL_TEXELS 4u
#define PRIMITIVE_TEXELS 4u

struct Scene {
    Camera camera;
    vec3 bounds_min;            // where photons can land
    uint light_count;
    vec3 bounds_max;
    uint primitive_count;
    vec3 sky_radiance;
    float ambient_irradiance;
    vec2 water_min;             // the water's extent in x, y
    vec2 water_max;
    float water_rest_height;
    float water_ior;
    float water_amplitude_sum;  // sum |A|: the surface stays within rest +- this
    float water_slope_bound;    // sum |A| |k|: bound on |grad h|
    uint wave_count;
    uint has_water;
    uint _pad0;
    uint _pad1;
    Light lights[MAX_LIGHTS];
    Material materials[MAX_MATERIALS];
    Primitive primitives[MAX_PRIMITIVES];
    Wave waves[MAX_WAVES];
};

struct Photon {
    vec3 position;
    uint flags;
    vec3 power;      // W per channel
    uint direction;  // incident direction of travel, octahedral, packSnorm2x16
};

struct PhotonPassParams {
    uint map_side;
    uint seed;
    uint max_bounces;
    uint store_direct;   // 1: direct hits are stored photons too (no shadow rays)
    uint loop_probe;     // 2: see loop_limit_reached
    uint _pad0;
    uint _pad1;
    uint _pad2;
};

struct GatherParams {
    uint width;
    uint height;
    uint photon_count;   // naive: every slot; sorted: the valid (stored) count
    uint sort_axis;
    float gather_radius;
    uint loop_probe;           // 2: see loop_limit_reached
    uint band_first_row;       // the band of rows the stages work on
    uint band_rows;
    vec3 grid_min;             // grid gather: the cell grid over the scene bounds
    float grid_reach;          // the margin photons are filed in rows with (grid_rows_of)
    vec3 cell_size;            // per axis: boxes, long across the rows (see photon/grid.rs)
    uint pass_index;           // progressive pass, from 0: pass 0 samples pixel centres
    vec3 inv_cell_size;
    uint pass_seed;            // this pass's seed (pass_seed in src/render/progressive.rs)
    uvec3 grid_dims;
    uint seed;                 // the render's seed, the same in every pass
};

// Pass 2 runs as a wavefront of four stages (gather_*.comp): the camera
// walk queues each path's diffuse hits, the shadow rays and the photon
// gather each shade the whole queue, and the resolve sums every pixel's hits.
// A band of rows at a time, so the queue's size is bounded.

// Per pixel of the band: what its walk found.
struct PixelPath {
    vec3 sky;          // radiance of the path's rays that left the scene
    uint first_hit;    // its diffuse hits are queue slots [first_hit, first_hit + hit_count)
    uint hit_count;
    uint loop_limit;   // 1: the device's loop limit cut the walk short
    uint _pad0;
    uint _pad1;
};

// One queued diffuse hit; it sends weight * (its irradiance + ambient) along
// its path.
struct ShadingPoint {
    vec3 position;
    uint _pad0;
    vec3 normal;       // facing the path
    uint _pad1;
    vec3 weight;       // path weight * albedo / pi; 1 for the irradiance output
    uint _pad2;
};

// Direct irradiance from the lights at one queued hit (W/m^2 per channel).
struct DirectResult {
    vec3 irradiance;
    uint loop_limit;
};

// What one queued hit sends along its path (the photon-map estimate there
// plus its direct and ambient light, times its weight; for the irradiance
// output, its direct plus gathered irradiance), and what the gather cost.
struct GatherResult {
    vec3 radiance;
    uint visited;      // photons tested
    uint contributing; // photons within the radius that passed the normal test
    uint loop_limit;   // 1: the device's loop limit cut its shadow rays or gather short
    uint _pad0;
    uint _pad1;
};

// The queue's length and the indirect dispatch of the stages that shade it
// (HIT_GROUP_SIZE invocations a workgroup).
struct HitQueue {
    uint groups_x;
    uint groups_y;
    uint groups_z;
    uint count;
};

// The stages write these records as storage buffers and read them through
// texel views of the same buffers (uvec4 texels; a vector gather on
// lavapipe, where a divergent storage-buffer load loops over the lanes once
// per member). Every record is whole texels of (vec3, uint).
vec3 texel_xyz(uvec4 t) {
    return uintBitsToFloat(t.xyz);
}

PixelPath pixel_path_at(usamplerBuffer texels, uint i) {
    uvec4 a = texelFetch(texels, int(2u * i));
    uvec4 b = texelFetch(texels, int(2u * i + 1u));
    return PixelPath(texel_xyz(a), a.w, b.x, b.y, b.z, b.w);
}

ShadingPoint shading_point_at(usamplerBuffer texels, uint i) {
    uvec4 a = texelFetch(texels, int(3u * i));
    uvec4 b = texelFetch(texels, int(3u * i + 1u));
    uvec4 c = texelFetch(texels, int(3u * i + 2u));
    return ShadingPoint(texel_xyz(a), a.w, texel_xyz(b), b.w, texel_xyz(c), c.w);
}

DirectResult direct_result_at(usamplerBuffer texels, uint i) {
    uvec4 a = texelFetch(texels, int(i));
    return DirectResult(texel_xyz(a), a.w);
}

GatherResult gather_result_at(usamplerBuffer texels, uint i) {
    uvec4 a = texelFetch(texels, int(2u * i));
    uvec4 b = texelFetch(texels, int(2u * i + 1u));
    return GatherResult(texel_xyz(a), a.w, b.x, b.y, b.z, b.w);
}

// Push constants of the GPU sort's passes.
struct SortParams {
    vec3 grid_min;
    uint photon_count;  // slots of the photon map sorted
    vec3 inv_cell_size;
    uint key_kind;      // SORT_KEY_COORD or SORT_KEY_CELL
    uvec3 grid_dims;
    uint sort_axis;
    uint shift;         // the digit's lowest bit in this pass
    uint cell_count;    // cell gather: the table holds cells 0 ..= cell_count
    float grid_reach;   // cell gather: a photon is filed in the rows within this (grid_rows_of)
    uint scan_length;   // the scan pass: the words it scans (0: a radix pass's histogram)
};

// How many entries the GPU sort holds and what walking them takes: their
// blocks of RADIX_BLOCK, and the workgroups for one invocation a block and
// for one invocation an entry (the arguments of indirect dispatches).
struct SortCount {
    uint entries;
    uint blocks;
    uint block_groups_x;
    uint block_groups_y;
    uint block_groups_z;
    uint entry_groups_x;
    uint entry_groups_y;
    uint entry_groups_z;
};

// A float as a uint in the same order (negative floats flip entirely,
// positive ones flip the sign bit).
uint ordered_bits(float f) {
    uint bits = floatBitsToUint(f);
    return (bits & 0x80000000u) != 0u ? ~bits : bits | 0x80000000u;
}

// The grid cell holding p; points outside the grid belong to the nearest
// boundary cell.
ivec3 grid_cell_coords(vec3 p, vec3 grid_min, vec3 inv_cell_size, uvec3 dims) {
    return clamp(ivec3(floor((p - grid_min) * inv_cell_size)), ivec3(0), ivec3(dims) - 1);
}

// A cell's linear index (x fastest).
uint grid_cell_index(ivec3 c, uvec3 dims) {
    return (uint(c.z) * dims.y + uint(c.y)) * dims.x + uint(c.x);
}

// The rows of cells (y, z) a photon at p is filed in, lo.x ..= hi.x in y
// and lo.y ..= hi.y in z: every row whose span comes within `reach` of p.
// Rows are more than 2 reach across, so that is at most two a side; and a
// query within reach of the photon lies in one of them (the arithmetic is
// monotone in p), so a query reads only its own row.
void grid_rows_of(vec3 p, vec3 grid_min, vec3 inv_cell_size, uvec3 dims, float reach,
                  out ivec2 lo, out ivec2 hi) {
    ivec2 last = ivec2(dims.yz) - 1;
    lo = clamp(ivec2(floor((p.yz - reach - grid_min.yz) * inv_cell_size.yz)), ivec2(0), last);
    hi = clamp(ivec2(floor((p.yz + reach - grid_min.yz) * inv_cell_size.yz)), ivec2(0), last);
}

// Octahedral encoding of a unit vector into two snorm16.
vec2 sign_not_zero(vec2 v) {
    return vec2(v.x >= 0.0 ? 1.0 : -1.0, v.y >= 0.0 ? 1.0 : -1.0);
}

uint encode_direction(vec3 d) {
    vec2 p = d.xy / (abs(d.x) + abs(d.y) + abs(d.z));
    if (d.z < 0.0) {
        p = (1.0 - abs(p.yx)) * sign_not_zero(p);
    }
    return packSnorm2x16(p);
}

// Whether the octahedral direction `bits` points against n. The gather needs
// only the sign of the dot product, so it takes the vector before
// normalisation, times 32767 (integer components, so exact): no division
// per component and no normalisation per photon visited (decode_direction
// in src/photon/mod.rs decodes the unit vector; Photon::arrives_against is
// this test).
bool arrives_against(uint bits, vec3 n) {
    vec2 p = vec2(clamp(ivec2(int(bits << 16) >> 16, int(bits) >> 16), -32767, 32767));
    vec3 d = vec3(p, 32767.0 - abs(p.x) - abs(p.y));
    if (d.z < 0.0) {
        d.xy = (32767.0 - abs(d.yx)) * sign_not_zero(d.xy);
    }
    return dot(d, n) < 0.0;
}


// lavapipe (llvmpipe) ends every loop of an invocation once its loops have
// run 65535 iterations in all (a guard against endless shaders), and the
// results are then silently wrong. 1 if that happened to this invocation: a
// last loop of `probe` iterations (a push constant, 2, so the compiler
// cannot unroll it) then stops after its first.
uint loop_limit_reached(uint probe) {
    uint n = 0u;
    for (uint k = 0u; k < probe; ++k) {
        n += 1u;
    }
    return n == probe ? 0u : 1u;
}

// ---- Random numbers: a PCG stream keyed by (seed, photon index) ----------

uint pcg_hash(uint v) {
    uint state = v * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}


uint rng_init(uint seed, uint index) {
    return pcg_hash(index ^ pcg_hash(seed));
}

// Uniform in [0, 1), 24 bits.
float rng_next(inout uint state) {
    state = state * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    word = (word >> 22u) ^ word;
    return float(word >> 8u) * (1.0 / 16777216.0);
}

// ---- Owen-scrambled Sobol points (Burley 2020, "Practical hash-based Owen
// scrambling") --------------------------------------------------------------
// Every prefix of 2^m points of a 2-D Sobol sequence is a (0, m, 2)-net: one
// point in each of its 2^m elementary boxes, so the points keep a jittered
// grid's low noise; Owen scrambling randomises them without the lattice a
// shifted grid leaves (its streaks follow the caustics), and the index
// shuffle makes each seed's points an independent draw. `sobol_2d` in
// src/reference/mod.rs.

// A hash in which bit k of the result depends only on bits 0..k of x.
uint laine_karras_permutation(uint x, uint seed) {
    x += seed;
    x ^= x * 0x6c50b47cu;
    x ^= x * 0xb82f1e52u;
    x ^= x * 0xc7afe638u;
    x ^= x * 0x8d22f6e6u;
    return x;
}

// Owen scrambling of x as a binary fraction (most significant bit first).
uint nested_uniform_scramble(uint x, uint seed) {
    return bitfieldReverse(laine_karras_permutation(bitfieldReverse(x), seed));
}

// The Sobol sequence's second dimension: direction numbers
// v(k+1) = v(k) ^ (v(k) >> 1) from v(1) = 1/2 (the first is bitfieldReverse).
uint sobol_second(uint index) {
    uint v = 0x80000000u;
    uint x = 0u;
    [[unroll]] for (uint k = 0u; k < 32u; ++k) {
        x ^= v & (0u - ((index >> k) & 1u));
        v ^= v >> 1;
    }
    return x;
}

// Point `index` of the 2-D Sobol sequence, index-shuffled and Owen-scrambled
// by `seed`, in [0, 1)^2.
vec2 sobol_2d(uint index, uint seed) {
    uint i = nested_uniform_scramble(index, pcg_hash(seed));
    uint x = bitfieldReverse(laine_karras_permutation(i, pcg_hash(seed ^ 0x5bd1e995u)));
    uint y = nested_uniform_scramble(sobol_second(i), pcg_hash(seed ^ 0x68e31da4u));
    return vec2(float(x >> 8u), float(y >> 8u)) * (1.0 / 16777216.0);
}

#endif
