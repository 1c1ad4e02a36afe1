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
#include "sppm.glsl"

layout(local_size_x = WORKGROUP_SIDE, local_size_y = WORKGROUP_SIDE) in;

layout(binding = BINDING_OWN + 0, rgba32f) uniform writeonly image2D radiance_image;
// Per pixel: (photons tested, gather queries, photons within the radius,
// PIXEL_DONE, or PIXEL_CUT_SHORT if the loop limit was reached). The host
// clears it first, so a pixel that never got here (cut off) reads 0.
layout(std430, binding = BINDING_OWN + 1) writeonly buffer GatherCounts { uvec4 gather_counts[]; };
// SPPM: each pixel's statistics, read and written by its own invocation.
layout(std430, binding = BINDING_OWN + 2) buffer PixelStats { PixelStatistics pixel_stats[]; };
// Light tracing: what each pixel's camera ray met first (glsl/splat.comp).
layout(std430, binding = BINDING_OWN + 3) writeonly buffer SplatTargets { SplatTarget splat_targets[]; };

// The pixel's radiance without its photons' share, which goes into its
// statistics instead (the image is the mean of this over passes plus
// tau / (passes pi R^2)).
vec3 shade_sppm(uint index, vec3 value) {
    PixelStatistics s = sppm_before(pixel_stats[index]);
    uint primary = primary_hit();
    float r = s.radius;
    // The pixel's first visible point: one scan picks the radius and
    // gathers the primary hit (box kernel; the cone's weights need the
    // radius first, so it scans again); its other hits gather within it.
    bool fresh = r == 0.0 && diffuse_count > 0u;
    FirstGather first = FirstGather(0.0, vec3(0.0), 0u, 0.0);
    if (fresh) {
        DiffuseHit d = diffuse_hit(primary);
        first = first_scan(d.position, d.normal);
        r = first.radius;
    }
    uint take = fresh ? GATHER_HALF : ALL_PHOTONS;
    vec3 flux = vec3(0.0);
    float found = 0.0;
    for (uint i = 0u; i < diffuse_count; ++i) {
        DiffuseHit d = diffuse_hit(i);
        vec3 power;
        // The photons the statistics count for this hit (first_scan's for
        // the first visible point).
        float photons;
        if (fresh && i == primary && KERNEL == KERNEL_BOX) {
            power = first.power;
            contributing += first.found;
            photons = first.photons;
        } else {
            uint before = contributing;
            power = photon_power_within(d.position, d.normal, r, take);
            photons = float(contributing - before);
        }
        flux += photon_weight(d.weight) * power;
        if (i == primary) {
            found = photons;
        }
        vec3 direct = vec3(0.0);
        if (DIRECT_FROM_PHOTONS == 0u) {
            direct = direct_irradiance(d.position, d.normal);
        }
        value += hit_radiance(d.weight, direct);
    }
    pixel_stats[index] = sppm_update(s, r, flux * kernel_norm(), found);
    return value;
}

void main() {
    load_scene_arrays();
    uvec2 pixel = band_pixel();
    if (!in_band(pixel)) {
        return;
    }
    uint index = pixel.y * params.width + pixel.x;
    vec3 value = walk_camera_path(pixel);
    if (ESTIMATOR == ESTIMATOR_SPPM) {
        value = shade_sppm(index, value);
    } else {
        for (uint i = 0u; i < diffuse_count; ++i) {
            DiffuseHit d = diffuse_hit(i);
            vec3 irradiance = gather_photons(d.position, d.normal);
            if (DIRECT_FROM_PHOTONS == 0u) {
                irradiance = direct_irradiance(d.position, d.normal) + irradiance;
            }
            value += hit_radiance(d.weight, irradiance);
        }
    }
    if (SPLAT != 0u) {
        splat_targets[index] = splat_target();
    }
    imageStore(radiance_image, ivec2(pixel), vec4(value, 1.0));
    gather_counts[index] =
        uvec4(visited, diffuse_count, contributing,
              PIXEL_DONE + loop_limit_reached(params.loop_probe));
}
