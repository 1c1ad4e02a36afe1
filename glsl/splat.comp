#version 460
// Light tracing beside the gather: each stored photon that the camera sees
// directly is binned into the pixel it projects to (no radius: unbiased).
// The pixel's target (its camera ray's first hit this pass, when diffuse)
// stands for what the pixel sees: a photon counts when it lies on the
// target's plane, within a footprint width, and arrived on the side the
// camera sees. Sums are fixed point in 64 bits (two words with a carry),
// so the order the atomics land in does not change a bit of them.

#include "common.glsl"

layout(local_size_x = LINEAR_GROUP) in;

// The map and the targets as texels (a vector gather on lavapipe, where a
// divergent storage-buffer load loops over the lanes once per member).
layout(binding = 0) uniform usamplerBuffer photon_texels;
layout(binding = 1) uniform usamplerBuffer target_texels;
layout(std430, binding = 2) buffer SplatPass { uint splat_words[]; };

layout(push_constant) uniform Push { SplatParams params; };

// The pixel x projects to, or (-1, -1) outside the image or behind the camera.
ivec2 pixel_of(vec3 x) {
    Camera cam = params.camera;
    vec3 v = x - cam.origin;
    float depth = dot(v, cam.forward);
    if (depth <= 0.0) {
        return ivec2(-1);
    }
    float scale = cam.kind == CAMERA_ORTHOGRAPHIC ? 1.0 : 1.0 / depth;
    vec2 ndc = vec2(dot(v, cam.right) / cam.half_width, -dot(v, cam.up) / cam.half_height) * scale;
    vec2 p = (ndc + 1.0) * 0.5 * vec2(params.width, params.height);
    if (!(p.x >= 0.0 && p.y >= 0.0 && p.x < float(params.width) && p.y < float(params.height))) {
        return ivec2(-1);
    }
    return min(ivec2(p), ivec2(params.width - 1u, params.height - 1u));
}

// Adds `quanta` (a whole number, >= 0) to the 64-bit sum in words
// (low, low + 4): a carry out of the low word goes to the high one.
void add_fixed(uint low, float quanta) {
    const float WORD = 4294967296.0;
    float high_part = floor(quanta / WORD);
    uint high = uint(high_part);
    uint add = uint(quanta - high_part * WORD);
    uint before = atomicAdd(splat_words[low], add);
    if (before > 0xffffffffu - add) {
        high += 1u;
    }
    if (high != 0u) {
        atomicAdd(splat_words[low + 4u], high);
    }
}

void main() {
    uint slot = gl_GlobalInvocationID.y * params.row_invocations + gl_GlobalInvocationID.x;
    if (slot >= params.photon_count) {
        return;
    }
    uvec4 first = texelFetch(photon_texels, int(PHOTON_TEXELS * slot));
    if (first.w != PHOTON_STORED) {
        return;
    }
    Photon ph = photon_from_texels(first, texelFetch(photon_texels, int(PHOTON_TEXELS * slot + 1u)));
    ivec2 pixel = pixel_of(ph.position);
    if (pixel.x < 0) {
        return;
    }
    uint index = uint(pixel.y) * params.width + uint(pixel.x);
    // The target's position, direct flag, normal and footprint (its
    // weight applies to the whole pixel: glsl/accumulate.comp).
    uvec4 a = texelFetch(target_texels, int(SPLAT_TARGET_TEXELS * index));
    uvec4 b = texelFetch(target_texels, int(SPLAT_TARGET_TEXELS * index + 1u));
    vec3 normal = uintBitsToFloat(b.xyz);
    if (a.w == 0u || !arrives_against(ph.direction, normal)) {
        return;
    }
    float off_plane = abs(dot(ph.position - uintBitsToFloat(a.xyz), normal));
    if (off_plane > SPLAT_PLANE_TOLERANCE * sqrt(uintBitsToFloat(b.w)) + SURFACE_EPSILON) {
        return;
    }
    // At most 2^56 quanta a photon (2^36 mean photons' worth), so the
    // high word's conversion is defined.
    vec3 quanta = floor(min(ph.power * params.quanta_per_watt, vec3(72057594037927936.0)) + 0.5);
    uint base = index * SPLAT_WORDS + photon_half(ph) * SPLAT_HALF_WORDS;
    [[unroll]] for (uint c = 0u; c < 3u; ++c) {
        if (quanta[c] > 0.0) {
            add_fixed(base + c, quanta[c]);
        }
    }
    atomicAdd(splat_words[base + 3u], 1u);
}
