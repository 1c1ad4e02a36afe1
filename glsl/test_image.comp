#version 460
// Test kernel: writes each texel's coordinates into a storage image.
#include "abi.glsl"

layout(local_size_x = WORKGROUP_SIDE, local_size_y = WORKGROUP_SIDE) in;

layout(binding = 0, rgba32f) uniform writeonly image2D target;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, imageSize(target)))) {
        return;
    }
    imageStore(target, p, vec4(float(p.x), float(p.y), float(p.x + 2 * p.y), 1.0));
}
