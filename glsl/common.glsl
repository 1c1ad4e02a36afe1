// What every shader shares. The structs and constants shared with Rust are
// defined once, in src/abi.rs; build.rs writes them into the abi.glsl
// included here (tests/layout.rs checks the compiled offsets against
// offset_of!). Below: what only the shaders need.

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

// Pass 2 runs as a wavefront of four stages (gather_*.comp): the camera
// walk queues each path's diffuse hits, the shadow rays and the photon
// gather each shade the whole queue, and the resolve sums every pixel's hits.
// A band of rows at a time, so the queue's size is bounded.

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
