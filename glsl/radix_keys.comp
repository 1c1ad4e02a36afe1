#version 460
// The sort keys of a photon map: the sort coordinate as an order-preserving
// uint (sorted gather) or the linear index of the photon's grid cell (grid
// gather); sentinels get the largest key, so they sort last. Values are the
// slot indices.

#include "radix_common.glsl"

layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer PhotonMap { Photon photons[]; };
layout(std430, binding = 1) writeonly buffer Keys { uint keys[]; };
layout(std430, binding = 2) writeonly buffer Values { uint values[]; };

void main() {
    uint i = gl_GlobalInvocationID.y * gl_NumWorkGroups.x * 64u + gl_GlobalInvocationID.x;
    if (i >= params.count) {
        return;
    }
    Photon ph = photons[i];
    uint key = params.sentinel_key;
    if (ph.flags == PHOTON_STORED) {
        if (params.key_kind == SORT_KEY_CELL) {
            key = grid_cell_of(ph.position, params.grid_min, params.inv_cell_size, params.grid_dims);
        } else {
            key = ordered_bits(ph.position[params.sort_axis]);
        }
    }
    keys[i] = key;
    values[i] = i;
}
