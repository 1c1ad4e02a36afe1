#version 460
// Progressive rendering: adds a pass's image and per-pixel gather counts
// into the sums over passes (the first pass stores them), on the device, so
// only the sums are ever read back; with SPPM, also takes the largest pixel
// radius the pass left, which the next pass's grid is made for.

#include "abi.glsl"

layout(local_size_x = WORKGROUP_SIDE, local_size_y = WORKGROUP_SIDE) in;

layout(binding = 0, rgba32f) uniform readonly image2D pass_image;
layout(std430, binding = 1) readonly buffer PassCounts { uvec4 pass_counts[]; };
layout(std430, binding = 2) buffer RadianceSum { vec4 radiance_sum[]; };
layout(std430, binding = 3) buffer CountSum { uvec4 count_sum[]; };
layout(std430, binding = 4) readonly buffer PixelStats { PixelStatistics pixel_stats[]; };
// The float's bits: radii are positive, so their bits order as they do.
layout(std430, binding = 5) buffer LargestRadius { uint largest_radius_bits; };

// first_pass: store instead of add (a one-pass sum is that pass, bit for bit).
layout(push_constant) uniform Push { AccumulateParams params; };

shared uint group_largest;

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
