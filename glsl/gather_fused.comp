#version 460
// Pass 2 in one kernel: each invocation walks its pixel's camera path and
// shades the diffuse hits it collected (shadow rays, the ε-gather), then
// writes the pixel. The same functions as the four stages (gather_walk,
// gather_direct, gather_photons, gather_resolve), so the image is the same
// bit for bit; no queue, and on a SIMD CPU device it is the faster of the
// two (see src/render/gather_pass.rs).

#include "camera_walk.glsl"
#include "shading.glsl"
#include "photon_gather.glsl"

layout(local_size_x = WORKGROUP_SIDE, local_size_y = WORKGROUP_SIDE) in;

layout(binding = BINDING_OWN + 0, rgba32f) uniform writeonly image2D radiance_image;
// Per pixel: (photons tested, gather queries, photons within the radius,
// PIXEL_DONE, or PIXEL_CUT_SHORT if the loop limit was reached). The host
// clears it first, so a pixel that never got here (cut off) reads 0.
layout(std430, binding = BINDING_OWN + 1) writeonly buffer GatherCounts { uvec4 gather_counts[]; };

void main() {
    load_scene_arrays();
    uvec2 pixel = band_pixel();
    if (!in_band(pixel)) {
        return;
    }
    vec3 value = walk_camera_path(pixel);
    for (uint i = 0u; i < diffuse_count; ++i) {
        DiffuseHit d = diffuse_hit(i);
        vec3 irradiance = gather_photons(d.position, d.normal);
        if (DIRECT_FROM_PHOTONS == 0u) {
            irradiance = direct_irradiance(d.position, d.normal) + irradiance;
        }
        value += hit_radiance(d.weight, irradiance);
    }
    imageStore(radiance_image, ivec2(pixel), vec4(value, 1.0));
    gather_counts[pixel.y * params.width + pixel.x] =
        uvec4(visited, diffuse_count, contributing,
              PIXEL_DONE + loop_limit_reached(params.loop_probe));
}
