#version 460
// Progressive rendering: adds a pass's image and per-pixel gather counts
// into the sums over passes (the first pass stores them), on the device, so
// only the sums are ever read back; with SPPM, also takes the largest pixel
// radius the pass left, which the next pass's grid is made for; with light
// tracing, the pass's binned photons into their sums.

#include "abi.glsl"

layout(local_size_x = WORKGROUP_SIDE, local_size_y = WORKGROUP_SIDE) in;

layout(binding = 0, rgba32f) uniform readonly image2D pass_image;
layout(std430, binding = 1) readonly buffer PassCounts { uvec4 pass_counts[]; };
layout(std430, binding = 2) buffer RadianceSum { vec4 radiance_sum[]; };
layout(std430, binding = 3) buffer CountSum { uvec4 count_sum[]; };
layout(std430, binding = 4) readonly buffer PixelStats { PixelStatistics pixel_stats[]; };
// The float's bits: radii are positive, so their bits order as they do.
layout(std430, binding = 5) buffer LargestRadius { uint largest_radius_bits; };
// Light tracing (params.splat): this pass's fixed-point sums, the targets
// they were binned at, and the sums over passes.
layout(std430, binding = 6) readonly buffer SplatPass { uint splat_words[]; };
layout(std430, binding = 7) readonly buffer SplatTargets { SplatTarget splat_targets[]; };
layout(std430, binding = 8) buffer SplatSums { SplatSum splat_sums[]; };

// first_pass: store instead of add (a one-pass sum is that pass, bit for bit).
layout(push_constant) uniform Push { AccumulateParams params; };

shared uint group_largest;

// This pass's light-tracing estimate at pixel i: its binned power (W, the
// 64-bit sums' value) times its target's weight over the footprint it sees.
vec3 pass_splat_value(SplatTarget t, uint base) {
    vec3 power = vec3(0.0);
    for (uint c = 0u; c < 3u; ++c) {
        power[c] = (float(splat_words[base + 4u + c]) * 4294967296.0 + float(splat_words[base + c]))
                   * params.watts_per_quantum;
    }
    return t.direct != 0u ? power * t.weight / t.footprint : vec3(0.0);
}

SplatSum pass_splat(uint i) {
    SplatTarget t = splat_targets[i];
    uint base = i * SPLAT_WORDS;
    uint other = base + SPLAT_HALF_WORDS;
    return SplatSum(pass_splat_value(t, base), float(splat_words[base + 3u]),
                    pass_splat_value(t, other), float(splat_words[other + 3u]), t.direct,
                    t.footprint, 0u, 0u);
}

void main() {
    if (gl_LocalInvocationIndex == 0u) {
        group_largest = 0u;
    }
    barrier();
    uvec2 pixel = gl_GlobalInvocationID.xy;
    if (pixel.x < params.width && pixel.y < params.height) {
        uint i = pixel.y * params.width + pixel.x;
        vec4 value = imageLoad(pass_image, ivec2(pixel));
        uvec4 counts = pass_counts[i];
        if (params.first_pass != 0u) {
            radiance_sum[i] = value;
            count_sum[i] = counts;
        } else {
            radiance_sum[i] += value;
            count_sum[i] += counts;
        }
        if (params.splat != 0u) {
            SplatSum pass = pass_splat(i);
            if (params.first_pass == 0u) {
                SplatSum sum = splat_sums[i];
                pass.value += sum.value;
                pass.photons += sum.photons;
                pass.other_value += sum.other_value;
                pass.other_photons += sum.other_photons;
                pass.direct_passes += sum.direct_passes;
            }
            splat_sums[i] = pass;
        }
        if (params.track_radius != 0u) {
            atomicMax(group_largest, floatBitsToUint(pixel_stats[i].radius));
        }
    }
    // One atomic a workgroup on the buffer, not one a pixel.
    barrier();
    if (gl_LocalInvocationIndex == 0u && group_largest != 0u) {
        atomicMax(largest_radius_bits, group_largest);
    }
}
