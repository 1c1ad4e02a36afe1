#version 460
// The sort's first step: how many entries each block of photon slots files,
// so that the keys pass can write the stored photons' entries compacted (the
// scan pass turns the counts into offsets and their total).

#include "radix_common.glsl"

layout(local_size_x = LINEAR_GROUP) in;

layout(std430, binding = 0) readonly buffer PhotonMap { Photon photons[]; };
layout(std430, binding = 1) writeonly buffer BlockEntries { uint block_entries[]; };

void main() {
    uint block = linear_invocation();
    if (block >= photon_block_count()) {
        return;
    }
    uint n = 0u;
    for (uint i = block_begin(block); i < block_end(block, params.photon_count); ++i) {
        n += entry_count(photons[i]);
    }
    block_entries[block] = n;
}
