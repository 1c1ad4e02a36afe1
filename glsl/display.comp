#version 460
// The viewer's frame on the device: the passes' mean plus SPPM's photon
// estimate (as `Renderer::frame` resolves it on the host), tone-mapped as
// `output::tone_map` does, packed as the window's 8-bit pixels for the copy
// into its swapchain image (gpu::present).

#include "common.glsl"

layout(local_size_x = WORKGROUP_SIDE, local_size_y = WORKGROUP_SIDE) in;

layout(std430, binding = 0) readonly buffer RadianceSum { vec4 radiance_sum[]; };
layout(std430, binding = 1) readonly buffer PixelStats { PixelStatistics pixel_stats[]; };
layout(std430, binding = 2) writeonly buffer Pixels { uint pixels[]; };

layout(push_constant) uniform Push { DisplayParams params; };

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
    if (params.sppm != 0u) {
        PixelStatistics s = pixel_stats[i];
        if (s.radius > 0.0) {
            value += s.flux * (1.0 / (float(params.passes) * PI * s.radius * s.radius));
        }
    }
    uvec3 b = uvec3(display_byte(value.r), display_byte(value.g), display_byte(value.b));
    if (params.blue_first != 0u) {
        b = b.bgr;
    }
    pixels[i] = b.x | (b.y << 8) | (b.z << 16) | (255u << 24);
}
