#version 460
// After the sort: the photon map in key order, sorted[i] = photons[values[i]].
// For the grid gather, also the first step of the cell table: the first slot
// of each non-empty cell, written at its cell (each cell by one slot); the
// table was filled with the slot count before, and cell_table_scan.comp
// turns it into cell c's start, the first slot whose key is >= c.

#include "radix_common.glsl"

layout(local_size_x = 64) in;

layout(std430, binding = 0) readonly buffer PhotonMap { Photon photons[]; };
layout(std430, binding = 1) readonly buffer Keys { uint keys[]; };
layout(std430, binding = 2) readonly buffer Values { uint values[]; };
layout(std430, binding = 3) writeonly buffer Sorted { Photon sorted_photons[]; };
layout(std430, binding = 4) writeonly buffer CellStarts { uint cell_starts[]; };

void main() {
    uint i = gl_GlobalInvocationID.y * gl_NumWorkGroups.x * 64u + gl_GlobalInvocationID.x;
    if (i >= params.count) {
        return;
    }
    sorted_photons[i] = photons[values[i]];
    uint key = keys[i];
    if (params.key_kind == SORT_KEY_CELL && (i == 0u || keys[i - 1u] != key)) {
        cell_starts[key] = i;
    }
}
