#version 460
// Test kernel: writes a known pattern into an SSBO (validation tests).
layout(local_size_x = 64) in;

layout(std430, binding = 0) writeonly buffer Values { uint values[]; };
layout(push_constant) uniform Push { uint count; uint multiplier; };

void main() {
    uint i = gl_GlobalInvocationID.x;
    if (i < count) {
        values[i] = i * multiplier + 1u;
    }
}
