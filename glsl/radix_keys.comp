#version 460
// The sort's entries, compacted: each block of photon slots writes its
// stored photons' entries in slot order from its offset (radix_count, then
// the scan). A key is the sort coordinate as an order-preserving uint
// (sorted gather) or the linear index of the photon's cell (grid gather);
// the value is the photon's slot. Sentinels file nothing.

#include "radix_common.glsl"

layout(local_size_x = LINEAR_GROUP) in;

layout(std430, binding = 0) readonly buffer PhotonMap { Photon photons[]; };
layout(std430, binding = 1) readonly buffer BlockOffsets { uint block_offsets[]; };
layout(std430, binding = 2) writeonly buffer Keys { uint keys[]; };
layout(std430, binding = 3) writeonly buffer Values { uint values[]; };

void main() {
    uint block = linear_invocation();
    if (block >= photon_block_count()) {
        return;
    }
    uint slot = block_offsets[block];
    for (uint i = block_begin(block); i < block_end(block, params.photon_count); ++i) {
        Photon ph = photons[i];
        if (ph.flags != PHOTON_STORED) {
            continue;
        }
        if (params.key_kind != SORT_KEY_CELL) {
            keys[slot] = ordered_bits(ph.position[params.sort_axis]);
        } else {
            ivec3 c = grid_cell_coords(ph.position, params.grid_min, params.inv_cell_size,
                                       params.grid_dims);
            keys[slot] = grid_cell_index(c, params.grid_dims);
        }
        values[slot] = i;
        slot += 1u;
    }
}
