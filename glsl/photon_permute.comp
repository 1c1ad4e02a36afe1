#version 460
// After the sort: the map in key order, sorted[i] = photons[values[i]] for
// each of the sort's entries, then (sorted gather) sentinels up to the map's
// size, so that its binary search over every slot finds them last. For the
// grid gather, also the first step of the cell table: the first slot of
// each non-empty cell, written at its cell (each cell by one slot); the
// table was filled with ~0 before, and cell_table_scan.comp turns it into
// cell c's start, the first slot whose key is >= c.

#include "radix_common.glsl"

layout(local_size_x = LINEAR_GROUP) in;

layout(std430, binding = 0) readonly buffer PhotonMap { Photon photons[]; };
layout(std430, binding = 1) readonly buffer Keys { uint keys[]; };
layout(std430, binding = 2) readonly buffer Values { uint values[]; };
layout(std430, binding = 3) writeonly buffer Sorted { Photon sorted_photons[]; };
layout(std430, binding = 4) writeonly buffer CellStarts { uint cell_starts[]; };
layout(std430, binding = 5) readonly buffer Count { SortCount count; };

void main() {
    uint i = linear_invocation();
    if (i >= count.entries) {
        if (params.key_kind != SORT_KEY_CELL && i < params.photon_count) {
            sorted_photons[i] = Photon(vec3(SENTINEL_COORD), PHOTON_ESCAPED, vec3(0.0), 0u);
        }
        return;
    }
    sorted_photons[i] = photons[values[i]];
    uint key = keys[i];
    if (params.key_kind == SORT_KEY_CELL && (i == 0u || keys[i - 1u] != key)) {
        cell_starts[key] = i;
    }
}
