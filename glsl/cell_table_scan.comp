#version 460
// The grid's cell table, second step: the permute pass wrote each non-empty
// cell's first sorted slot (and the table was filled with ~0 before), so
// cell c starts at the smallest entry at or after c, or at the end of the
// sort's entries if there is none: a suffix minimum over the table, in
// place, by one workgroup. Each invocation takes a contiguous segment (its
// minimum, then the minimum of the segments after it, then the segment
// rewritten from its end), so no invocation loops more than twice its
// segment: under lavapipe's loop limit for any grid we build.

#include "radix_common.glsl"

#define SCAN_THREADS SCAN_GROUP

layout(local_size_x = SCAN_GROUP) in;

layout(std430, binding = 0) buffer CellStarts { uint cell_starts[]; };
layout(std430, binding = 1) readonly buffer Count { SortCount count; };

shared uint minima[SCAN_THREADS];

void main() {
    uint t = gl_LocalInvocationID.x;
    uint len = params.cell_count + 1u;  // cells 0 ..= cell_count
    uint segment = (len + SCAN_THREADS - 1u) / SCAN_THREADS;
    uint begin = min(len, t * segment);
    uint end = min(len, begin + segment);
    uint m = count.entries;
    for (uint i = begin; i < end; ++i) {
        m = min(m, cell_starts[i]);
    }
    minima[t] = m;
    barrier();
    if (t == 0u) {
        uint running = count.entries;
        for (uint s = SCAN_THREADS; s > 0u; --s) {
            uint v = minima[s - 1u];
            minima[s - 1u] = running;  // the minimum of the segments after s - 1
            running = min(running, v);
        }
    }
    barrier();
    uint running = minima[t];
    for (uint i = end; i > begin; --i) {
        running = min(running, cell_starts[i - 1u]);
        cell_starts[i - 1u] = running;
    }
}
