#version 460
// Pass 2, stage 3: the photon-map estimate at every queued diffuse hit, from
// the photons within the gather radius, found by a full scan, in the sorted
// range of the ε-slab, or in the grid cells the ε-ball overlaps; and with
// the hit's direct light, what the hit sends along its path.

#include "gather_stages.glsl"

layout(local_size_x = HIT_GROUP_SIZE) in;

#include "photon_gather.glsl"
#include "shading.glsl"

layout(binding = BINDING_OWN + 0) uniform usamplerBuffer hits;
layout(std430, binding = BINDING_OWN + 1) readonly buffer Queue { HitQueue queue; };
layout(binding = BINDING_OWN + 2) uniform usamplerBuffer direct_results;
layout(std430, binding = BINDING_OWN + 3) writeonly buffer GatherResults { GatherResult gather_results[]; };

void main() {
    load_scene_arrays();
    uint i = gl_GlobalInvocationID.x;
    if (i >= queue.count) {
        return;
    }
    ShadingPoint hit = shading_point_at(hits, i);
    vec3 irradiance = gather_photons(hit.position, hit.normal);
    uint cut_short = loop_limit_reached(params.loop_probe);
    if (DIRECT_FROM_PHOTONS == 0u) {
        DirectResult direct = direct_result_at(direct_results, i);
        irradiance = direct.irradiance + irradiance;
        cut_short |= direct.loop_limit;
    }
    gather_results[i] = GatherResult(hit_radiance(hit.weight, irradiance), visited, contributing,
                                     cut_short, 0u, 0u);
}
