#version 460
// A drop: a Gaussian bump added to the current and the previous state alike,
// so that it starts at rest.

#include "abi.glsl"

layout(local_size_x = WORKGROUP_SIDE, local_size_y = WORKGROUP_SIDE) in;

layout(std430, binding = 0) buffer Current { float current[]; };
layout(std430, binding = 1) buffer Previous { float previous[]; };

layout(push_constant) uniform Push { WaterDropParams params; };

void main() {
    uvec2 id = gl_GlobalInvocationID.xy;
    if (id.x >= params.side || id.y >= params.side) {
        return;
    }
    vec2 d = vec2(id) + 0.5 - params.centre;
    float bump = params.amplitude * exp(-dot(d * d, params.falloff));
    uint k = WATER_GRID_HEADER + id.y * params.side + id.x;
    current[k] += bump;
    previous[k] += bump;
}
