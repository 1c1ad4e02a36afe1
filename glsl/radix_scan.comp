#version 460
// Pass 2 of a radix pass: exclusive prefix sum over the whole histogram, in
// place, by one workgroup: each invocation sums a contiguous segment, the
// segment totals are scanned, and each segment is rewritten with its base.

#include "radix_common.glsl"

#define SCAN_THREADS 256u

layout(local_size_x = 256) in;

layout(std430, binding = 0) buffer Histogram { uint histogram[]; };

shared uint totals[SCAN_THREADS];

void main() {
    uint t = gl_LocalInvocationID.x;
    uint len = params.block_count * RADIX_BUCKETS;
    uint segment = (len + SCAN_THREADS - 1u) / SCAN_THREADS;
    uint begin = min(len, t * segment);
    uint end = min(len, begin + segment);
    uint sum = 0u;
    for (uint i = begin; i < end; ++i) {
        sum += histogram[i];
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
    }
    barrier();
    uint running = totals[t];
    for (uint i = begin; i < end; ++i) {
        uint v = histogram[i];
        histogram[i] = running;
        running += v;
    }
}
