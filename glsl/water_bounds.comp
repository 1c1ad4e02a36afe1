#version 460
// The bounds the root finder needs, from the grid as it is now: max |c| and
// the largest differences between neighbours in x and in y, into the
// grid's header (zeroed before). Non-negative floats order as their bits.

#include "abi.glsl"

layout(local_size_x = WORKGROUP_SIDE, local_size_y = WORKGROUP_SIDE) in;

layout(std430, binding = 0) buffer Grid { uint words[]; };

layout(push_constant) uniform Push { uint side; };

float value(uint i, uint j) {
    return uintBitsToFloat(words[WATER_GRID_HEADER + j * side + i]);
}

void main() {
    uvec2 id = gl_GlobalInvocationID.xy;
    if (id.x >= side || id.y >= side) {
        return;
    }
    float c = value(id.x, id.y);
    float dx = id.x + 1u < side ? abs(value(id.x + 1u, id.y) - c) : 0.0;
    float dy = id.y + 1u < side ? abs(value(id.x, id.y + 1u) - c) : 0.0;
    atomicMax(words[0], floatBitsToUint(abs(c)));
    atomicMax(words[1], floatBitsToUint(dx));
    atomicMax(words[2], floatBitsToUint(dy));
}
