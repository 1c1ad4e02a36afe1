#version 460
// Pass 2, stage 4: each pixel's radiance (or irradiance AOV), the sky its
// walk saw plus what each of its diffuse hits sends along the path, summed
// in the walk's order. Writes the image and the pixel's gather counts; SPPM:
// and the pixel's statistics, from its hits' flux and its visible point's
// photons.

#include "gather_stages.glsl"
#include "sppm.glsl"

layout(local_size_x = WORKGROUP_SIDE, local_size_y = WORKGROUP_SIDE) in;

layout(binding = 0) uniform usamplerBuffer pixel_paths;
layout(binding = 1) uniform usamplerBuffer gather_results;
layout(binding = 2, rgba32f) uniform writeonly image2D radiance_image;
// Per pixel: (photons tested, gather queries, photons within the radius,
// PIXEL_DONE, or PIXEL_CUT_SHORT if the loop limit cut a stage short). The
// host clears it first, so a pixel that never got here reads 0.
layout(std430, binding = 3) writeonly buffer GatherCounts { uvec4 gather_counts[]; };
layout(std430, binding = 4) buffer PixelStats { PixelStatistics pixel_stats[]; };

void main() {
    uvec2 pixel = band_pixel();
    if (!in_band(pixel)) {
        return;
    }
    uint index = pixel.y * params.width + pixel.x;
    PixelPath path = pixel_path_at(pixel_paths, band_slot(pixel));
    vec3 value = path.sky;
    vec3 flux = vec3(0.0);
    uvec4 counts = uvec4(0u, path.hit_count, 0u, path.loop_limit);
    // At most 2^TRACE_DEPTH iterations: far from the device's loop limit.
    for (uint k = 0u; k < path.hit_count; ++k) {
        GatherResult g = gather_result_at(gather_results, path.first_hit + k);
        value += g.radiance;
        flux += g.photon_flux;
        counts.x += g.visited;
        counts.z += g.contributing;
        counts.w |= g.loop_limit;
    }
    if (ESTIMATOR == ESTIMATOR_SPPM) {
        PixelStatistics s = sppm_before(pixel_stats[index]);
        float r = s.radius;
        float found = 0.0;
        if (path.hit_count > 0u) {
            GatherResult primary = gather_result_at(gather_results, path.first_hit + path.primary_hit);
            r = primary.radius;
            found = primary.photons;
        }
        pixel_stats[index] = sppm_update(s, r, flux * kernel_norm(), found);
    }
    imageStore(radiance_image, ivec2(pixel), vec4(value, 1.0));
    counts.w = PIXEL_DONE + counts.w;
    gather_counts[index] = counts;
}
