// The ε-gather: the photon-map estimate of irradiance at a point, from the
// photons within the gather radius, found by a full scan, in the sorted
// range of the ε-slab, or in the grid cells the ε-ball overlaps.

#ifndef CAUSTICS_PHOTON_GATHER_GLSL
#define CAUSTICS_PHOTON_GATHER_GLSL

#include "gather_stages.glsl"

#extension GL_EXT_control_flow_attributes : require

// The map as texels, two uvec4 a photon (the Photon layout: position,
// flags; power, direction), and the cell table as one uint a cell, read
// through texel views of their buffers: on lavapipe a texel fetch is a
// vector gather, where a storage-buffer load at a divergent address loops
// over the SIMD lanes once per member.
layout(binding = BINDING_PHOTON_TEXELS) uniform usamplerBuffer photon_texels;
// Grid gather: cell c holds the map's slots [cell_start(c), cell_start(c + 1)).
layout(binding = BINDING_CELL_START_TEXELS) uniform usamplerBuffer cell_start_texels;

uint cell_start(uint c) {
    return texelFetch(cell_start_texels, int(c)).x;
}

// The sort coordinate of the photon in slot i.
float sort_coordinate(uint i) {
    return uintBitsToFloat(texelFetch(photon_texels, int(2u * i))[params.sort_axis]);
}

Photon photon(uint i) {
    uvec4 first = texelFetch(photon_texels, int(2u * i));
    uvec4 second = texelFetch(photon_texels, int(2u * i + 1u));
    return Photon(uintBitsToFloat(first.xyz), first.w, uintBitsToFloat(second.xyz), second.w);
}

// A full scan takes its photons SCAN_CHUNK at a time (an unrolled chunk is
// one iteration of the loop), to stay under lavapipe's loop limit (see
// loop_limit_reached in common.glsl), which reports it if it is met anyway.
#define SCAN_CHUNK 16u

// Photons tested and photons that contributed, over this invocation's gathers.
uint visited = 0u;
uint contributing = 0u;

// First index in [0, count) whose sort coordinate is >= key.
uint lower_bound(float key, uint count) {
    uint lo = 0u;
    uint hi = count;
    while (lo < hi) {
        uint mid = (lo + hi) >> 1;
        if (sort_coordinate(mid) < key) {
            lo = mid + 1u;
        } else {
            hi = mid;
        }
    }
    return lo;
}

// First index in [0, count) whose sort coordinate is > key.
uint upper_bound(float key, uint count) {
    uint lo = 0u;
    uint hi = count;
    while (lo < hi) {
        uint mid = (lo + hi) >> 1;
        if (sort_coordinate(mid) <= key) {
            lo = mid + 1u;
        } else {
            hi = mid;
        }
    }
    return lo;
}

// Adds photon i's share of the density estimate at p.
void visit(uint i, vec3 p, vec3 n, float r, inout vec3 sum) {
    Photon ph = photon(i);
    vec3 d = ph.position - p;
    float d2 = dot(d, d);
    // Only photons that arrived at the side the normal faces: keeps a wall's
    // photons out of the floor next to it.
    if (ph.flags == PHOTON_STORED && d2 < r * r && arrives_against(ph.direction, n)) {
        sum += KERNEL == KERNEL_CONE ? ph.power * (1.0 - sqrt(d2) / r) : ph.power;
        contributing += 1u;
    }
    visited += 1u;
}

// Irradiance from the photons near p (W/m^2 per channel): the density
// estimate sum Phi_i K(|p - p_i| / r) / (pi r^2), with the box kernel (the
// paper's count, K = 1) or Jensen's cone filter (K = 1 - d / r, normalised
// by 1 / (1 - 2/3)).
vec3 gather_photons(vec3 p, vec3 n) {
    float r = params.gather_radius;
    vec3 sum = vec3(0.0);
    if (GATHER_MODE == GATHER_GRID) {
        // Each photon is filed in every row of cells (y, z) within reach of
        // it (grid_rows_of), so the photons within ε of p are all in p's own
        // row; cells are in linear order, x fastest, so those of the row
        // that the ball spans in x are one contiguous range of the map. One
        // range a query: on a SIMD device each range costs the vector its
        // busiest lane's photons, so their number is what the gather costs.
        float reach = params.grid_reach;
        ivec3 c = grid_cell_coords(p, params.grid_min, params.inv_cell_size, params.grid_dims);
        int last_x = int(params.grid_dims.x) - 1;
        int x0 = clamp(int(floor((p.x - reach - params.grid_min.x) * params.inv_cell_size.x)), 0, last_x);
        int x1 = clamp(int(floor((p.x + reach - params.grid_min.x) * params.inv_cell_size.x)), 0, last_x);
        uint row = grid_cell_index(ivec3(0, c.yz), params.grid_dims);
        uint end = cell_start(row + uint(x1) + 1u);
        for (uint i = cell_start(row + uint(x0)); i < end; ++i) {
            visit(i, p, n, r, sum);
        }
    } else {
        uint begin = 0u;
        uint end = params.photon_count;
        if (GATHER_MODE == GATHER_SORTED) {
            float key = p[params.sort_axis];
            begin = lower_bound(key - r, params.photon_count);
            end = upper_bound(key + r, params.photon_count);
        }
        uint i = begin;
        for (; i + SCAN_CHUNK <= end; i += SCAN_CHUNK) {
            [[unroll]] for (uint k = 0u; k < SCAN_CHUNK; ++k) {
                visit(i + k, p, n, r, sum);
            }
        }
        for (; i < end; ++i) {
            visit(i, p, n, r, sum);
        }
    }
    float norm = KERNEL == KERNEL_CONE ? 3.0 : 1.0;
    return sum * (norm / (PI * r * r));
}

#endif
