#version 460
// Test kernel: writes each texel's coordinates into a storage image.
layout(local_size_x = 8, local_size_y = 8) in;

layout(binding = 0, rgba32f) uniform writeonly image2D target;

void main() {
    ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    if (any(greaterThanEqual(p, imageSize(target)))) {
        return;
    }
    imageStore(target, p, vec4(float(p.x), float(p.y), float(p.x + 2 * p.y), 1.0));
}
