#version 460
// Pass 3 of a radix pass: each block walks its keys in order and writes
// each pair to the next free slot of its digit, which keeps equal digits in
// their input order (the sort is stable).

#include "radix_common.glsl"

layout(local_size_x = LINEAR_GROUP) in;

layout(std430, binding = 0) readonly buffer KeysIn { uint keys_in[]; };
layout(std430, binding = 1) readonly buffer ValuesIn { uint values_in[]; };
layout(std430, binding = 2) writeonly buffer KeysOut { uint keys_out[]; };
layout(std430, binding = 3) writeonly buffer ValuesOut { uint values_out[]; };
layout(std430, binding = 4) readonly buffer Histogram { uint offsets[]; };
layout(std430, binding = 5) readonly buffer Count { SortCount count; };

void main() {
    uint block = linear_invocation();
    uint blocks = count.blocks;
    if (block >= blocks) {
        return;
    }
    uint next[RADIX_BUCKETS];
    for (uint d = 0u; d < RADIX_BUCKETS; ++d) {
        next[d] = offsets[d * blocks + block];
    }
    for (uint i = block_begin(block); i < block_end(block, count.entries); ++i) {
        uint key = keys_in[i];
        uint d = digit_of(key);
        uint slot = next[d];
        next[d] = slot + 1u;
        keys_out[slot] = key;
        values_out[slot] = values_in[i];
    }
}
