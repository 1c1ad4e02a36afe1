#version 460
// Pass 2, stage 3: the photon-map estimate at every queued diffuse hit, from
// the photons within the gather radius, found by a full scan, in the sorted
// range of the ε-slab, or in the grid cells the ε-ball overlaps; and with
// the hit's direct light, what the hit sends along its path. SPPM: the
// radius is the hit's pixel's, and the photons' flux is kept apart for the
// resolve's update of the pixel's statistics.

#include "gather_stages.glsl"

layout(local_size_x = HIT_GROUP_SIZE) in;

#include "photon_gather.glsl"
#include "shading.glsl"
#include "sppm.glsl"

layout(binding = BINDING_OWN + 0) uniform usamplerBuffer hits;
layout(std430, binding = BINDING_OWN + 1) readonly buffer Queue { HitQueue queue; };
layout(binding = BINDING_OWN + 2) uniform usamplerBuffer direct_results;
layout(std430, binding = BINDING_OWN + 3) writeonly buffer GatherResults { GatherResult gather_results[]; };
// SPPM: the pixels' statistics as the last pass left them.
layout(std430, binding = BINDING_OWN + 4) readonly buffer PixelStats { PixelStatistics pixel_stats[]; };

void main() {
    load_scene_arrays();
    uint i = gl_GlobalInvocationID.x;
    if (i >= queue.count) {
        return;
    }
    ShadingPoint hit = shading_point_at(hits, i);
    vec3 direct = vec3(0.0);
    uint cut_short = 0u;
    if (DIRECT_FROM_PHOTONS == 0u) {
        DirectResult d = direct_result_at(direct_results, i);
        direct = d.irradiance;
        cut_short = d.loop_limit;
    }
    if (ESTIMATOR == ESTIMATOR_SPPM) {
        // Every hit of a pixel gathers within the pixel's radius; before the
        // pixel has one, each finds the first radius at the pixel's visible
        // point (the same for all of them), whose scan is also the visible
        // point's gather (box kernel), as in the fused kernel.
        float r = sppm_before(pixel_stats[hit.pixel]).radius;
        uint take = ALL_PHOTONS;
        vec3 power = vec3(0.0);
        float photons = 0.0;
        bool gathered = false;
        if (r == 0.0) {
            take = GATHER_HALF;
            ShadingPoint primary = shading_point_at(hits, hit.primary_slot);
            uint tested = visited;
            FirstGather first = first_scan(primary.position, primary.normal);
            r = first.radius;
            if (i != hit.primary_slot) {
                // counted once a pixel, as the fused kernel does
                visited = tested;
            } else if (KERNEL == KERNEL_BOX) {
                power = first.power;
                contributing += first.found;
                photons = first.photons;
                gathered = true;
            }
        }
        if (!gathered) {
            uint before = contributing;
            power = photon_power_within(hit.position, hit.normal, r, take);
            photons = float(contributing - before);
        }
        vec3 flux = photon_weight(hit.weight) * power;
        cut_short |= loop_limit_reached(params.loop_probe);
        gather_results[i] = GatherResult(hit_radiance(hit.weight, direct), visited, contributing,
                                         cut_short, r, photons, flux, 0u);
        return;
    }
    vec3 irradiance = gather_photons(hit.position, hit.normal);
    cut_short |= loop_limit_reached(params.loop_probe);
    if (DIRECT_FROM_PHOTONS == 0u) {
        irradiance = direct + irradiance;
    }
    gather_results[i] = GatherResult(hit_radiance(hit.weight, irradiance), visited, contributing,
                                     cut_short, 0.0, 0.0, vec3(0.0), 0u);
}
