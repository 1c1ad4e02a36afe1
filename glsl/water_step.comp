#version 460
// One step of the damped wave equation h_tt = c^2 lap h - damping h_t on the
// grid (leapfrog: second order, stable under the CFL limit the host checks),
// with reflecting walls: the grid is mirrored past its edges, so the
// Laplacian's ghost nodes repeat the edge and the volume is kept.

#include "abi.glsl"

layout(local_size_x = WORKGROUP_SIDE, local_size_y = WORKGROUP_SIDE) in;

layout(std430, binding = 0) readonly buffer Previous { float previous[]; };
layout(std430, binding = 1) readonly buffer Current { float current[]; };
layout(std430, binding = 2) writeonly buffer Next { float next[]; };

layout(push_constant) uniform Push { WaterStepParams params; };

float at(int i, int j) {
    int n = int(params.side);
    i = i < 0 ? -i - 1 : (i >= n ? 2 * n - 1 - i : i);
    j = j < 0 ? -j - 1 : (j >= n ? 2 * n - 1 - j : j);
    return current[WATER_GRID_HEADER + uint(j * n + i)];
}

void main() {
    ivec2 id = ivec2(gl_GlobalInvocationID.xy);
    int n = int(params.side);
    if (id.x >= n || id.y >= n) {
        return;
    }
    uint k = WATER_GRID_HEADER + uint(id.y * n + id.x);
    float c = current[k];
    float dxx = at(id.x + 1, id.y) - 2.0 * c + at(id.x - 1, id.y);
    float dyy = at(id.x, id.y + 1) - 2.0 * c + at(id.x, id.y - 1);
    // (2c - (1 - h) prev + L) / (1 + h) as c + keep (c - prev) + L scale:
    // the same number, but a level surface stays level bit for bit (the
    // first form rounds the level mode's factor off 1, and the scheme
    // amplifies that by 1 / (2h) when damping is light).
    next[k] = c + params.keep * (c - previous[k]) + (params.cx * dxx + params.cy * dyy) * params.scale;
}
