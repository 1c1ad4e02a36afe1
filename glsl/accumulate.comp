#version 460
// Progressive rendering: adds a pass's image and per-pixel gather counts
// into the sums over passes (the first pass stores them), on the device, so
// only the sums are ever read back; with SPPM, also takes the largest pixel
// radius the pass left, which the next pass's grid is made for; with light
// tracing, the pass's binned photons into their sums.

#include "abi.glsl"

layout(local_size_x = WORKGROUP_SIDE, local_size_y = WORKGROUP_SIDE) in;

// The pass's counts and the sums over passes are read and written as
// texels (uniform and storage texel buffers): one vector access a record,
// where a storage-buffer access loops over the SIMD lanes a member at a
// time on lavapipe. The radiance sum is a vec4's bits; of the statistics
// only the radius is read, one member.
layout(binding = 0, rgba32f) uniform readonly image2D pass_image;
layout(binding = 1) uniform usamplerBuffer pass_count_texels;
layout(binding = 2, rgba32ui) uniform uimageBuffer radiance_sum_texels;
layout(binding = 3, rgba32ui) uniform uimageBuffer count_sum_texels;
layout(std430, binding = 4) readonly buffer PixelStats { PixelStatistics pixel_stats[]; };
// The float's bits: radii are positive, so their bits order as they do.
layout(std430, binding = 5) buffer LargestRadius { uint largest_radius_bits; };
// Light tracing (params.splat): this pass's fixed-point sums, the targets
// they were binned at, and the sums over passes, SPLAT_SUM_TEXELS texels a
// pixel (SplatSum's fields in order).
layout(binding = 6) uniform usamplerBuffer splat_pass_texels;
layout(binding = 7) uniform usamplerBuffer splat_target_texels;
layout(binding = 8, rgba32ui) uniform uimageBuffer splat_sum_texels;

SplatSum load_splat_sum(uint i) {
    int t = int(SPLAT_SUM_TEXELS * i);
    uvec4 a = imageLoad(splat_sum_texels, t);
    uvec4 b = imageLoad(splat_sum_texels, t + 1);
    uvec4 c = imageLoad(splat_sum_texels, t + 2);
    return SplatSum(uintBitsToFloat(a.xyz), uintBitsToFloat(a.w), uintBitsToFloat(b.xyz),
                    uintBitsToFloat(b.w), c.x, uintBitsToFloat(c.y), c.z, c.w);
}

void store_splat_sum(uint i, SplatSum s) {
    int t = int(SPLAT_SUM_TEXELS * i);
    imageStore(splat_sum_texels, t, uvec4(floatBitsToUint(s.value), floatBitsToUint(s.photons)));
    imageStore(splat_sum_texels, t + 1,
               uvec4(floatBitsToUint(s.other_value), floatBitsToUint(s.other_photons)));
    imageStore(splat_sum_texels, t + 2,
               uvec4(s.direct_passes, floatBitsToUint(s.footprint), s._pad1, s._pad2));
}

// first_pass: store instead of add (a one-pass sum is that pass, bit for bit).
layout(push_constant) uniform Push { AccumulateParams params; };

shared uint group_largest;

// This pass's light-tracing estimate of one half of the map at a pixel:
// its binned power (W, the 64-bit sums' value: low words, then high) times
// the target's weight over the footprint it sees.
vec3 pass_splat_value(uvec4 low, uvec4 high, bool direct, vec3 weight, float footprint) {
    vec3 power = (vec3(high.xyz) * 4294967296.0 + vec3(low.xyz)) * params.watts_per_quantum;
    return direct ? power * weight / footprint : vec3(0.0);
}

SplatSum pass_splat(uint i) {
    uvec4 position_direct = texelFetch(splat_target_texels, int(SPLAT_TARGET_TEXELS * i));
    uvec4 normal_footprint = texelFetch(splat_target_texels, int(SPLAT_TARGET_TEXELS * i + 1u));
    vec3 weight = uintBitsToFloat(texelFetch(splat_target_texels, int(SPLAT_TARGET_TEXELS * i + 2u)).xyz);
    bool direct = position_direct.w != 0u;
    float footprint = uintBitsToFloat(normal_footprint.w);
    uint base = i * (SPLAT_WORDS / 4u);
    uvec4 low = texelFetch(splat_pass_texels, int(base));
    uvec4 high = texelFetch(splat_pass_texels, int(base + 1u));
    uvec4 other_low = texelFetch(splat_pass_texels, int(base + SPLAT_HALF_WORDS / 4u));
    uvec4 other_high = texelFetch(splat_pass_texels, int(base + SPLAT_HALF_WORDS / 4u + 1u));
    return SplatSum(pass_splat_value(low, high, direct, weight, footprint), float(low.w),
                    pass_splat_value(other_low, other_high, direct, weight, footprint),
                    float(other_low.w), position_direct.w, footprint, 0u, 0u);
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
        uvec4 counts = texelFetch(pass_count_texels, int(i));
        if (params.first_pass != 0u) {
            imageStore(radiance_sum_texels, int(i), floatBitsToUint(value));
            imageStore(count_sum_texels, int(i), counts);
        } else {
            vec4 sum = uintBitsToFloat(imageLoad(radiance_sum_texels, int(i)));
            imageStore(radiance_sum_texels, int(i), floatBitsToUint(sum + value));
            imageStore(count_sum_texels, int(i), imageLoad(count_sum_texels, int(i)) + counts);
        }
        if (params.splat != 0u) {
            SplatSum pass = pass_splat(i);
            if (params.first_pass == 0u) {
                SplatSum sum = load_splat_sum(i);
                pass.value += sum.value;
                pass.photons += sum.photons;
                pass.other_value += sum.other_value;
                pass.other_photons += sum.other_photons;
                pass.direct_passes += sum.direct_passes;
            }
            store_splat_sum(i, pass);
        }
        if (params.track_radius != 0u) {
            atomicMax(group_largest, floatBitsToUint(pixel_stats[i].radius));
        }
    }
    // One atomic a workgroup on the buffer, not one a pixel (shared memory,
    // not subgroupMax: subgroup arithmetic is optional in Vulkan, and every
    // render runs this kernel).
    barrier();
    if (gl_LocalInvocationIndex == 0u && group_largest != 0u) {
        atomicMax(largest_radius_bits, group_largest);
    }
}
