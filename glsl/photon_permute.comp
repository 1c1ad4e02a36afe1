#version 460
// After the sort: the photon map in key order, sorted[i] = photons[values[i]].
// For the grid gather, also the cell table: cell c holds the sorted slots
// [cell_starts[c], cell_starts[c + 1]), found by binary search of the keys:
// one invocation per cell, each a few steps. (Having each slot write the
// cells between its key and the previous one costs less in all, but one
// invocation may then loop over a long run of empty cells, past lavapipe's
// limit on loop iterations.)

#include "radix_common.glsl"

layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer PhotonMap { Photon photons[]; };
layout(std430, binding = 1) readonly buffer Keys { uint keys[]; };
layout(std430, binding = 2) readonly buffer Values { uint values[]; };
layout(std430, binding = 3) writeonly buffer Sorted { Photon sorted_photons[]; };
layout(std430, binding = 4) writeonly buffer CellStarts { uint cell_starts[]; };

// First index in [0, count) whose key is >= key.
uint lower_bound_key(uint key) {
    uint lo = 0u;
    uint hi = params.count;
    while (lo < hi) {
        uint mid = (lo + hi) >> 1;
        if (keys[mid] < key) {
            lo = mid + 1u;
        } else {
            hi = mid;
        }
    }
    return lo;
}

void main() {
    uint i = gl_GlobalInvocationID.y * gl_NumWorkGroups.x * 64u + gl_GlobalInvocationID.x;
    if (i < params.count) {
        sorted_photons[i] = photons[values[i]];
    }
    // cell_count + 1 entries: the last is the end of the last cell.
    if (params.key_kind == SORT_KEY_CELL && i <= params.sentinel_key) {
        cell_starts[i] = lower_bound_key(i);
    }
}
