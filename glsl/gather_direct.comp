#version 460
// Pass 2, stage 2: direct irradiance at every queued diffuse hit, by shadow
// rays to the lights. Anything specular blocks them: light through the
// water or off a mirror arrives as photons.

#include "shading.glsl"

layout(local_size_x = HIT_GROUP_SIZE) in;

layout(binding = BINDING_OWN + 0) uniform usamplerBuffer hits;
layout(std430, binding = BINDING_OWN + 1) readonly buffer Queue { HitQueue queue; };
layout(std430, binding = BINDING_OWN + 2) writeonly buffer DirectResults { DirectResult direct_results[]; };

void main() {
    load_scene_arrays();
    uint i = gl_GlobalInvocationID.x;
    if (i >= queue.count) {
        return;
    }
    ShadingPoint hit = shading_point_at(hits, i);
    vec3 e = direct_irradiance(hit.position, hit.normal);
    direct_results[i] = DirectResult(e, loop_limit_reached(params.loop_probe));
}
