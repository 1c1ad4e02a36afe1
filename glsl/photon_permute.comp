#version 460
// After the sort: the photon map in key order, sorted[i] = photons[values[i]].
// For the grid gather, also the cell table: cell c holds the sorted slots
// [cell_starts[c], cell_starts[c + 1]), so cell_starts[c] is the first slot
// whose key is >= c. Slot i writes it for the cells in (keys[i - 1], keys[i]]
// (the cells it is the first at or after), and the last slot also for the
// cells after every key: each cell is written once, and the table costs
// O(slots + cells) instead of a binary search per cell.

#include "radix_common.glsl"

layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer PhotonMap { Photon photons[]; };
layout(std430, binding = 1) readonly buffer Keys { uint keys[]; };
layout(std430, binding = 2) readonly buffer Values { uint values[]; };
layout(std430, binding = 3) writeonly buffer Sorted { Photon sorted_photons[]; };
layout(std430, binding = 4) writeonly buffer CellStarts { uint cell_starts[]; };

void main() {
    uint i = gl_GlobalInvocationID.y * gl_NumWorkGroups.x * 64u + gl_GlobalInvocationID.x;
    if (i < params.count) {
        sorted_photons[i] = photons[values[i]];
    }
    // cell_count + 1 entries (cells 0 ..= sentinel_key): the last is the
    // end of the last cell.
    if (params.key_kind == SORT_KEY_CELL && i < max(params.count, 1u)) {
        // An empty map leaves every cell empty: slot 0 stands in for it.
        uint first = i == 0u ? 0u : keys[i - 1u] + 1u;
        uint last = params.count == 0u ? 0u : keys[i];
        for (uint c = first; c <= last && params.count > 0u; ++c) {
            cell_starts[c] = i;
        }
        if (i + 1u >= params.count) {
            for (uint c = params.count == 0u ? 0u : last + 1u; c <= params.sentinel_key; ++c) {
                cell_starts[c] = params.count;
            }
        }
    }
}
