#version 460
// The viewer's frame on the device: the passes' mean plus SPPM's photon
// estimate, combined with light tracing's where the render has it
// (glsl/splat_combine.glsl, after glsl/splat_weights.comp; as
// `Renderer::frame` resolves it on the host), tone-mapped as
// `output::tone_map` does, packed as the window's 8-bit pixels for the copy
// into its swapchain image (gpu::present).

#include "common.glsl"

layout(local_size_x = WORKGROUP_SIDE, local_size_y = WORKGROUP_SIDE) in;

layout(std430, binding = 0) readonly buffer RadianceSum { vec4 radiance_sum[]; };
layout(std430, binding = 1) readonly buffer PixelStats { PixelStatistics pixel_stats[]; };
layout(std430, binding = 2) writeonly buffer Pixels { uint pixels[]; };
layout(std430, binding = 3) readonly buffer SplatSums { SplatSum splat_sums[]; };
layout(std430, binding = 4) readonly buffer SplatWeights { vec2 splat_weights[]; };

layout(push_constant) uniform Push { DisplayParams params; };

#include "splat_combine.glsl"

// `combine` in src/render/splat.rs: each half's bins take the weight the
// other half set, the pixel's own or the largest of at least
// SPLAT_SPREAD_WEIGHT within its reach.
vec3 combined_estimate(uvec2 pixel) {
    uint i = pixel.y * params.width + pixel.x;
    vec3 gather = gather_estimate(i);
    if (!splat_eligible(i)) {
        return gather;
    }
    uint reach = splat_reach(i);
    vec2 weight = splat_weights[i];
    for (uint y = max(pixel.y, reach) - reach; y <= min(pixel.y + reach, params.height - 1u); ++y) {
        for (uint x = max(pixel.x, reach) - reach; x <= min(pixel.x + reach, params.width - 1u); ++x) {
            vec2 w = splat_weights[y * params.width + x];
            weight = max(weight, mix(vec2(0.0), w, greaterThanEqual(w, vec2(SPLAT_SPREAD_WEIGHT))));
        }
    }
    SplatSum p = splat_sums[i];
    vec3 first = 2.0 * p.value / float(params.passes);
    vec3 second = 2.0 * p.other_value / float(params.passes);
    return gather + 0.5 * weight.x * (second - gather) + 0.5 * weight.y * (first - gather);
}

float srgb_encode(float linear) {
    float c = clamp(linear, 0.0, 1.0);
    return c <= 0.0031308 ? 12.92 * c : 1.055 * pow(c, 1.0 / 2.4) - 0.055;
}

// Exposure, a soft shoulder (1 - e^-x), the sRGB curve, one byte.
uint display_byte(float value) {
    float shoulder = 1.0 - exp(-max(value * params.exposure, 0.0));
    return min(uint(srgb_encode(shoulder) * 255.0 + 0.5), 255u);
}

void main() {
    uvec2 pixel = gl_GlobalInvocationID.xy;
    if (pixel.x >= params.width || pixel.y >= params.height) {
        return;
    }
    uint i = pixel.y * params.width + pixel.x;
    vec3 value = radiance_sum[i].rgb;
    if (params.passes > 1u) {
        value *= 1.0 / float(params.passes);
    }
    if (params.splat != 0u) {
        value += combined_estimate(pixel);
    } else if (params.sppm != 0u) {
        value += gather_estimate(i);
    }
    uvec3 b = uvec3(display_byte(value.r), display_byte(value.g), display_byte(value.b));
    if (params.blue_first != 0u) {
        b = b.bgr;
    }
    pixels[i] = b.x | (b.y << 8) | (b.z << 16) | (255u << 24);
}
