#version 460
// The viewer's frame, first step: each pixel's light-tracing weight from
// its 3x3 neighbourhood, for each half of the map (glsl/splat_combine.glsl);
// glsl/display.comp then takes the largest within each pixel's reach.

#include "common.glsl"

layout(local_size_x = WORKGROUP_SIDE, local_size_y = WORKGROUP_SIDE) in;

layout(std430, binding = 0) readonly buffer PixelStats { PixelStatistics pixel_stats[]; };
layout(std430, binding = 1) readonly buffer SplatSums { SplatSum splat_sums[]; };
layout(std430, binding = 2) writeonly buffer SplatWeights { vec2 splat_weights[]; };

layout(push_constant) uniform Push { DisplayParams params; };

#include "splat_combine.glsl"

void main() {
    uvec2 pixel = gl_GlobalInvocationID.xy;
    if (pixel.x >= params.width || pixel.y >= params.height) {
        return;
    }
    splat_weights[pixel.y * params.width + pixel.x] =
        vec2(splat_raw_weight(pixel.x, pixel.y, 0u), splat_raw_weight(pixel.x, pixel.y, 1u));
}
