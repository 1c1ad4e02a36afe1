#version 460
// Pass 1 of a radix pass: per block, how many keys have each digit, stored
// digit-major: histogram[digit * blocks + block], over the entries' blocks.

#include "radix_common.glsl"

layout(local_size_x = LINEAR_GROUP) in;

layout(std430, binding = 0) readonly buffer Keys { uint keys[]; };
layout(std430, binding = 1) writeonly buffer Histogram { uint histogram[]; };
layout(std430, binding = 2) readonly buffer Count { SortCount count; };

void main() {
    uint block = linear_invocation();
    uint blocks = count.blocks;
    if (block >= blocks) {
        return;
    }
    uint counts[RADIX_BUCKETS];
    for (uint d = 0u; d < RADIX_BUCKETS; ++d) {
        counts[d] = 0u;
    }
    for (uint i = block_begin(block); i < block_end(block, count.entries); ++i) {
        counts[digit_of(keys[i])] += 1u;
    }
    for (uint d = 0u; d < RADIX_BUCKETS; ++d) {
        histogram[d * blocks + block] = counts[d];
    }
}
