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

// SCENE_*_TEXEL and *_TEXELS, where the scene's arrays start in its texel
// view, come with abi.glsl (from the structs' layout).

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
    uvec4 a = texelFetch(texels, int(3u * i));
    uvec4 b = texelFetch(texels, int(3u * i + 1u));
    uvec4 c = texelFetch(texels, int(3u * i + 2u));
    return GatherResult(texel_xyz(a), a.w, b.x, b.y, uintBitsToFloat(b.z), uintBitsToFloat(b.w),
                        texel_xyz(c), c.w);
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

#include "grid.glsl"
#include "photon_encoding.glsl"
#include "random.glsl"

#endif
