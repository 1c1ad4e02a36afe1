// The GPU-resident sort: the stored photons' entries (one a photon, or for
// the grid gather one a row of cells it is filed in), compacted, then a
// stable LSD radix sort of (key, photon slot) pairs, 4 bits a pass. Each
// invocation owns one block of RADIX_BLOCK consecutive elements and walks it
// in order, so the scatter is stable without relying on any subgroup size or
// shared-memory layout; digit-major block histograms, scanned, give every
// (digit, block) its output offset. How many entries there are is known only
// on the device: the entries' scan writes a SortCount, and the passes after
// it are dispatched indirectly from it and read it.

#ifndef CAUSTICS_RADIX_COMMON_GLSL
#define CAUSTICS_RADIX_COMMON_GLSL

#include "common.glsl"

layout(push_constant) uniform Push { SortParams params; };

// Workgroups of 64 for `invocations` (2-D past 65535 groups; see
// linear_invocation): `groups_for` in src/photon/radix.rs.
uvec3 groups_for(uint invocations) {
    uint groups = max(1u, (invocations + LINEAR_GROUP - 1u) / LINEAR_GROUP);
    return uvec3(min(groups, 65535u), (groups + 65534u) / 65535u, 1u);
}

// `SortCount::of` in src/photon/radix.rs.
SortCount sort_count_of(uint entries) {
    uint blocks = (entries + RADIX_BLOCK - 1u) / RADIX_BLOCK;
    uvec3 b = groups_for(blocks);
    uvec3 e = groups_for(entries);
    return SortCount(entries, blocks, b.x, b.y, b.z, e.x, e.y, e.z);
}

// The index of this invocation's block (or slot) in a 2-D grid of 64-wide
// workgroups (more than 65535 groups fit).
uint linear_invocation() {
    return gl_GlobalInvocationID.y * gl_NumWorkGroups.x * LINEAR_GROUP + gl_GlobalInvocationID.x;
}

uint block_begin(uint block) {
    return block * RADIX_BLOCK;
}

uint block_end(uint block, uint count) {
    return min(count, (block + 1u) * RADIX_BLOCK);
}

// Blocks of RADIX_BLOCK photon slots.
uint photon_block_count() {
    return (params.photon_count + RADIX_BLOCK - 1u) / RADIX_BLOCK;
}

uint digit_of(uint key) {
    return (key >> params.shift) & (RADIX_BUCKETS - 1u);
}

// How many entries a photon slot files: none for a sentinel, else one
// (the grid files it in its own cell).
uint entry_count(Photon ph) {
    return ph.flags == PHOTON_STORED ? 1u : 0u;
}

#endif
