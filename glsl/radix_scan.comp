#version 460
// The sort's scan: exclusive prefix sum over a run of words, in place, by one
// workgroup, and their total as a SortCount (the block entries' scan: how
// many entries the sort holds). The run is scan_length words, or with 0 a
// radix pass's histogram: RADIX_BUCKETS words a block of the entries. Each
// invocation sums a contiguous segment, the segment totals are scanned, and
// each segment is rewritten with its base.

#include "radix_common.glsl"

#define SCAN_THREADS SCAN_GROUP

layout(local_size_x = SCAN_GROUP) in;

layout(std430, binding = 0) buffer Words { uint words[]; };
layout(std430, binding = 1) writeonly buffer Total { SortCount total; };
layout(std430, binding = 2) readonly buffer Entries { SortCount entries; };

shared uint totals[SCAN_THREADS];

void main() {
    uint t = gl_LocalInvocationID.x;
    uint len = params.scan_length != 0u ? params.scan_length : entries.blocks * RADIX_BUCKETS;
    uint segment = (len + SCAN_THREADS - 1u) / SCAN_THREADS;
    uint begin = min(len, t * segment);
    uint end = min(len, begin + segment);
    uint sum = 0u;
    for (uint i = begin; i < end; ++i) {
        sum += words[i];
    }
    totals[t] = sum;
    barrier();
    if (t == 0u) {
        uint running = 0u;
        for (uint i = 0u; i < SCAN_THREADS; ++i) {
            uint v = totals[i];
            totals[i] = running;
            running += v;
        }
        total = sort_count_of(running);
    }
    barrier();
    uint running = totals[t];
    for (uint i = begin; i < end; ++i) {
        uint v = words[i];
        words[i] = running;
        running += v;
    }
}
