// The GPU-resident sort: a stable LSD radix sort of (key, value) pairs,
// 4 bits a pass. Each invocation owns one block of RADIX_BLOCK consecutive
// elements and walks it in order, so the scatter is stable without relying
// on any subgroup size or shared-memory layout; digit-major block histograms,
// scanned, give every (digit, block) its output offset.

#ifndef CAUSTICS_RADIX_COMMON_GLSL
#define CAUSTICS_RADIX_COMMON_GLSL

#include "common.glsl"

#define RADIX_BITS 4u
#define RADIX_BUCKETS 16u
#define RADIX_BLOCK 64u

layout(push_constant) uniform Push { SortParams params; };

uint block_begin(uint block) {
    return block * RADIX_BLOCK;
}

uint block_end(uint block) {
    return min(params.count, (block + 1u) * RADIX_BLOCK);
}

uint digit_of(uint key) {
    return (key >> params.shift) & (RADIX_BUCKETS - 1u);
}

#endif
