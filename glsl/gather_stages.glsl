// What pass 2's four stages (gather_walk, gather_direct, gather_photons,
// gather_resolve) share: their modes and the queue's workgroup size.

#ifndef CAUSTICS_GATHER_STAGES_GLSL
#define CAUSTICS_GATHER_STAGES_GLSL

#include "common.glsl"

layout(push_constant) uniform Push { GatherParams params; };

// The pass's modes (GatherConstants in src/render/params.rs), fixed when the
// pipelines are made so that only the chosen paths are compiled in.
layout(constant_id = SPEC_ID_GATHER_MODE) const uint GATHER_MODE = GATHER_SORTED;
layout(constant_id = SPEC_ID_KERNEL) const uint KERNEL = KERNEL_BOX;
layout(constant_id = SPEC_ID_OUTPUT_KIND) const uint OUTPUT_KIND = OUTPUT_RADIANCE;
// 1: no shadow rays; the direct light is in the photon map.
layout(constant_id = SPEC_ID_DIRECT_FROM_PHOTONS) const uint DIRECT_FROM_PHOTONS = 0u;
// Specular bounces followed along a camera path, 1 to 4.
layout(constant_id = SPEC_ID_TRACE_DEPTH) const uint TRACE_DEPTH = 4u;
// How the photons' share is estimated: a radius a pass, or a pixel's own.
layout(constant_id = SPEC_ID_ESTIMATOR) const uint ESTIMATOR = ESTIMATOR_PPPM;
// 1: the camera walk writes each pixel's light-tracing target.
layout(constant_id = SPEC_ID_SPLAT) const uint SPLAT = 0u;

// The density kernel's normalisation: pi over the integral of K over the
// unit disc (the box's 1; the cone's 1 / (1 - 2/3)).
float kernel_norm() {
    return KERNEL == KERNEL_CONE ? 3.0 : 1.0;
}

// A path tree ends in at most 2^TRACE_DEPTH diffuse hits (its leaves).
const uint MAX_DIFFUSE_HITS = 1u << TRACE_DEPTH;

// The stages over the queue run one hit per invocation, HIT_GROUP_SIZE
// (abi.glsl) a workgroup; the walk writes their workgroup count into the
// queue.

// The band's pixel of this invocation of a per-pixel stage (WORKGROUP_SIDE² groups), and
// whether it lies in the image.
uvec2 band_pixel() {
    return gl_GlobalInvocationID.xy + uvec2(0u, params.band_first_row);
}

bool in_band(uvec2 pixel) {
    return pixel.x < params.width && pixel.y < params.height
        && pixel.y < params.band_first_row + params.band_rows;
}

// Index of a pixel's PixelPath: row-major within the band.
uint band_slot(uvec2 pixel) {
    return (pixel.y - params.band_first_row) * params.width + pixel.x;
}

#endif
