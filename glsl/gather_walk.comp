#version 460
// Pass 2, stage 1: Whitted ray tracing from the camera to trace depth D.
// Rays that leave the scene add the sky; each diffuse hit the path tree
// ends in is queued for the shading stages (gather_direct, gather_photons),
// and the pixel remembers which queue slots are its own.

#include "camera_walk.glsl"

#extension GL_KHR_shader_subgroup_arithmetic : require
#extension GL_KHR_shader_subgroup_ballot : require

layout(local_size_x = WORKGROUP_SIDE, local_size_y = WORKGROUP_SIDE) in;

layout(std430, binding = BINDING_OWN + 0) writeonly buffer PixelPaths { PixelPath pixel_paths[]; };
layout(std430, binding = BINDING_OWN + 1) writeonly buffer Hits { ShadingPoint hits[]; };
layout(std430, binding = BINDING_OWN + 2) buffer Queue { HitQueue queue; };
// Light tracing: what each pixel's camera ray met first (glsl/splat.comp).
layout(std430, binding = BINDING_OWN + 3) writeonly buffer SplatTargets { SplatTarget splat_targets[]; };

// The subgroup's hits take one contiguous run of the queue: one global
// atomic per subgroup instead of one per pixel, and no workgroup barrier
// (on lavapipe a barrier keeps every invocation's walk state alive across
// it). Subgroup operations work for any subgroup size.
uint queue_slots(uint count) {
    uint offset = subgroupExclusiveAdd(count);
    uint total = subgroupAdd(count);
    uint first = 0u;
    if (subgroupElect() && total > 0u) {
        first = atomicAdd(queue.count, total);
        atomicMax(queue.groups_x, (first + total + HIT_GROUP_SIZE - 1u) / HIT_GROUP_SIZE);
    }
    return subgroupBroadcastFirst(first) + offset;
}

void main() {
    load_scene_arrays();
    uvec2 pixel = band_pixel();
    bool inside = in_band(pixel);
    vec3 sky = vec3(0.0);
    uint cut_short = 0u;
    if (inside) {
        sky = walk_camera_path(pixel);
        cut_short = loop_limit_reached(params.loop_probe);
    }
    uint first_hit = queue_slots(diffuse_count);
    if (!inside) {
        return;
    }
    if (diffuse_count == 0u) {
        first_hit = 0u;
    }
    uint primary = ESTIMATOR == ESTIMATOR_SPPM ? primary_hit() : 0u;
    uint index = pixel.y * params.width + pixel.x;
    for (uint i = 0u; i < diffuse_count; ++i) {
        DiffuseHit d = diffuse_hit(i);
        hits[first_hit + i] = ShadingPoint(d.position, index, d.normal, first_hit + primary,
                                           d.weight, 0u);
    }
    if (SPLAT != 0u) {
        splat_targets[index] = splat_target();
    }
    pixel_paths[band_slot(pixel)] =
        PixelPath(sky, first_hit, diffuse_count, cut_short, primary, 0u);
}
