#version 460
// Writes a known pattern into an SSBO: the validation tests' kernel, and the
// transfer study's shader that writes straight into host-visible memory.
// Dispatched as a 2-D grid of groups so that more than 65535 groups fit.
#include "abi.glsl"

layout(local_size_x = LINEAR_GROUP) in;

layout(std430, binding = 0) writeonly buffer Values { uint values[]; };
layout(push_constant) uniform Push { uint count; uint multiplier; };

void main() {
    uint i = gl_GlobalInvocationID.y * gl_NumWorkGroups.x * LINEAR_GROUP + gl_GlobalInvocationID.x;
    if (i < count) {
        values[i] = i * multiplier + 1u;
    }
}
