// The ε-gather: the photon-map estimate of irradiance at a point, from the
// photons within the gather radius, found by a full scan, in the sorted
// range of the ε-slab, or in the grid cells the ε-ball overlaps.

#ifndef CAUSTICS_PHOTON_GATHER_GLSL
#define CAUSTICS_PHOTON_GATHER_GLSL

#include "gather_stages.glsl"

#extension GL_EXT_control_flow_attributes : require

// The map as texels (PHOTON_TEXELS uvec4 a photon, photon_texel), and the
// cell table as one uint a cell, read through texel views of their
// buffers: on lavapipe a texel fetch is a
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
    return uintBitsToFloat(texelFetch(photon_texels, int(PHOTON_TEXELS * i))[params.sort_axis]);
}

Photon photon(uint i) {
    return photon_from_texels(texelFetch(photon_texels, int(PHOTON_TEXELS * i)),
                              texelFetch(photon_texels, int(PHOTON_TEXELS * i + 1u)));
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

// A gather over the whole map; or only one half of it (SPPM's pass that
// also picked the radius, from the other).
#define ALL_PHOTONS 2u

// Adds photon i's share of the density estimate at p (if it is in `take`).
void visit(uint i, vec3 p, vec3 n, float r, uint take, inout vec3 sum) {
    Photon ph = photon(i);
    vec3 d = ph.position - p;
    float d2 = dot(d, d);
    // Only photons that arrived at the side the normal faces: keeps a wall's
    // photons out of the floor next to it.
    if (ph.flags == PHOTON_STORED && d2 < r * r && arrives_against(ph.direction, n)
        && (take == ALL_PHOTONS || photon_half(ph) == take)) {
        sum += KERNEL == KERNEL_CONE ? ph.power * (1.0 - sqrt(d2) / r) : ph.power;
        contributing += 1u;
    }
    visited += 1u;
}

// The grid gather's reach for a radius (photon::gather_reach in Rust).
float gather_reach(float r) {
    return r * GATHER_REACH_SCALE + GATHER_REACH_MARGIN;
}

// The slots of the map that hold every photon within r of p, for the
// naive gather (the whole map) and the sorted one (the sorted range of the
// r-slab).
uvec2 slab_range(vec3 p, float r) {
    if (GATHER_MODE == GATHER_SORTED) {
        float key = p[params.sort_axis];
        return uvec2(lower_bound(key - r, params.photon_count),
                     upper_bound(key + r, params.photon_count));
    }
    return uvec2(0u, params.photon_count);
}

// The grid gather's rows of cells (y, z) within reach of a query, walked
// one at a time (`next_row_range`): in each, the cells that the ball's
// chord there spans in x (photon::Grid::row_ranges in Rust, the same
// arithmetic). Cells are in linear order, x fastest, so a row's are one
// contiguous range of the map.
struct GridRows {
    ivec2 lo;
    ivec2 hi;
    // The next row (y, z).
    ivec2 at;
    float reach;
};

GridRows grid_rows(vec3 p, float r) {
    GridRows rows;
    rows.reach = gather_reach(r);
    grid_rows_near(p, params.grid_min, params.inv_cell_size, params.grid_dims, rows.reach,
                   rows.lo, rows.hi);
    rows.at = rows.lo;
    return rows;
}

// The next row's range of slots (empty if the ball misses the row); false
// once every row has been walked.
bool next_row_range(inout GridRows rows, vec3 p, out uvec2 range) {
    range = uvec2(0u);
    if (rows.at.y > rows.hi.y) {
        return false;
    }
    ivec2 row = rows.at;
    rows.at.x += 1;
    if (rows.at.x > rows.hi.x) {
        rows.at = ivec2(rows.lo.x, rows.at.y + 1);
    }
    ivec3 last = ivec3(params.grid_dims) - 1;
    float gy = grid_row_gap(p.y, row.x, last.y, params.grid_min.y, params.cell_size.y);
    float gz = grid_row_gap(p.z, row.y, last.z, params.grid_min.z, params.cell_size.z);
    float h2 = rows.reach * rows.reach - gy * gy - gz * gz;
    if (h2 >= 0.0) {
        float h = sqrt(h2);
        int x0 = clamp(int(floor((p.x - h - params.grid_min.x) * params.inv_cell_size.x)), 0, last.x);
        int x1 = clamp(int(floor((p.x + h - params.grid_min.x) * params.inv_cell_size.x)), 0, last.x);
        uint first = grid_cell_index(ivec3(0, row), params.grid_dims);
        range = uvec2(cell_start(first + uint(x0)), cell_start(first + uint(x1) + 1u));
    }
    return true;
}

// Runs VISIT(slot) for every slot of the map that can hold a photon
// within r of p: in each row of cells the ball spans, the chord's range
// (grid gather), or the sorted range of its slab (the whole map for the
// naive gather) SCAN_CHUNK slots an unrolled iteration. GLSL has no
// closures, so the walk is a macro: photon_power_within and first_scan's
// second walk share it.
#define FOR_EACH_SLOT_WITHIN(p, r, VISIT)                                          \
    if (GATHER_MODE == GATHER_GRID) {                                              \
        GridRows walk_rows = grid_rows(p, r);                                      \
        uvec2 walk_range;                                                          \
        while (next_row_range(walk_rows, p, walk_range)) {                         \
            for (uint walk_slot = walk_range.x; walk_slot < walk_range.y; ++walk_slot) { \
                VISIT(walk_slot);                                                  \
            }                                                                      \
        }                                                                          \
    } else {                                                                       \
        uvec2 walk_range = slab_range(p, r);                                       \
        uint walk_slot = walk_range.x;                                             \
        for (; walk_slot + SCAN_CHUNK <= walk_range.y; walk_slot += SCAN_CHUNK) {  \
            [[unroll]] for (uint walk_k = 0u; walk_k < SCAN_CHUNK; ++walk_k) {     \
                VISIT(walk_slot + walk_k);                                         \
            }                                                                      \
        }                                                                          \
        for (; walk_slot < walk_range.y; ++walk_slot) {                            \
            VISIT(walk_slot);                                                      \
        }                                                                          \
    }

// The kernel-weighted power of the photons within r of p (the box kernel's
// plain sum, or Jensen's cone K = 1 - d / r), unnormalised, over the map or
// one half of it (`take`, whose photons then count twice).
vec3 photon_power_within(vec3 p, vec3 n, float r, uint take) {
    vec3 sum = vec3(0.0);
#define POWER_VISIT(slot) visit(slot, p, n, r, take, sum)
    FOR_EACH_SLOT_WITHIN(p, r, POWER_VISIT)
#undef POWER_VISIT
    return take == ALL_PHOTONS ? sum : 2.0 * sum;
}

// Irradiance from the photons near p (W/m^2 per channel): the density
// estimate sum Phi_i K(|p - p_i| / r) / (pi r^2), with the box kernel (the
// paper's count, K = 1) or Jensen's cone filter (K = 1 - d / r, normalised
// by 1 / (1 - 2/3)).
vec3 gather_photons(vec3 p, vec3 n) {
    float r = params.gather_radius;
    return photon_power_within(p, n, r, ALL_PHOTONS) * (kernel_norm() / (PI * r * r));
}

// The half of the map SPPM's first radius is picked from; the pass that
// picks it gathers from the other.
#define RADIUS_HALF 0u
#define GATHER_HALF 1u

// What SPPM's first scan at a visible point finds (src/render/sppm.rs
// `first_gather`, its twin): the pixel's first radius, picked from
// RADIUS_HALF; the pass's box-kernel power, each half's gathered within
// the radius the other half picked (GATHER_HALF's within the pixel's,
// RADIUS_HALF's within GATHER_HALF's own pick, scaled to the pixel's disc);
// the photons within those radii (the gather counts); and the photons the
// statistics count for it, the two halves' mean (RADIUS_HALF's scaled to
// the pixel's disc too): one half's worth, so that the radii shrink after
// the first pass as when it gathered one half (counting both slows the
// shrink, and views the gather alone carries lose by it).
struct FirstGather {
    float radius;
    vec3 power;
    uint found;
    float photons;
};

// How many of first_scan's balls (squared radii eps2 2^-j, j <
// SPPM_RADIUS_STEPS) hold a point at squared distance d2 < eps2, exactly,
// from the exponents and mantissas (m in [0.5, 1)): d2 < eps2 2^-j when
// j < e(eps2) - e(d2) + (m(d2) < m(eps2) ? 1 : 0). One count, not a
// compare a ball.
int balls_holding(float d2, float eps2) {
    int steps = int(SPPM_RADIUS_STEPS);
    // Within the smallest ball (also d2 = 0, whose exponent says nothing).
    if (d2 < ldexp(eps2, -steps)) {
        return steps;
    }
    int e_d;
    int e_eps;
    float m_d = frexp(d2, e_d);
    float m_eps = frexp(eps2, e_eps);
    return min(e_eps - e_d + (m_d < m_eps ? 1 : 0), steps);
}

// first_scan counts in chunks of at most FIRST_CHUNK photons, each ring's
// count an 8-bit field (four a word, three words: SPPM_RADIUS_STEPS <= 12,
// held in src/render/sppm.rs), so that the counters take three registers
// a half, not ten: on lavapipe's SIMD that is most of the scan's cost.
#define FIRST_CHUNK (15u * SCAN_CHUNK)

// first_scan's first walk: files photon i under the innermost of its balls
// it lies in (its ring), each half's by number, in 8-bit fields.
void first_visit(uint i, vec3 p, vec3 n, float eps2, inout uvec3 radius_bins,
                 inout uvec3 gather_bins) {
    Photon ph = photon(i);
    vec3 d = ph.position - p;
    float d2 = dot(d, d);
    if (ph.flags == PHOTON_STORED && d2 < eps2 && arrives_against(ph.direction, n)) {
        int bin = balls_holding(d2, eps2) - 1;
        uint one = 1u << (8u * (uint(bin) & 3u));
        uint word = uint(bin) >> 2;
        uvec3 add = uvec3(word == 0u ? one : 0u, word == 1u ? one : 0u, word == 2u ? one : 0u);
        if (photon_half(ph) == RADIUS_HALF) {
            radius_bins += add;
        } else {
            gather_bins += add;
        }
    }
    visited += 1u;
}

// first_scan's second walk: photon i's power and number, if it lies in the
// ball its half is gathered within (squared radii: RADIUS_HALF's within
// `radius_ball2`, GATHER_HALF's within `gather_ball2`).
void cross_visit(uint i, vec3 p, vec3 n, float radius_ball2, float gather_ball2,
                 inout vec3 radius_power, inout uint radius_count, inout vec3 gather_power,
                 inout uint gather_count) {
    Photon ph = photon(i);
    vec3 d = ph.position - p;
    float d2 = dot(d, d);
    if (ph.flags == PHOTON_STORED && arrives_against(ph.direction, n)) {
        bool radius_half = photon_half(ph) == RADIUS_HALF;
        if (d2 < (radius_half ? radius_ball2 : gather_ball2)) {
            if (radius_half) {
                radius_power += ph.power;
                radius_count += 1u;
            } else {
                gather_power += ph.power;
                gather_count += 1u;
            }
        }
    }
    visited += 1u;
}

// Adds the rings' 8-bit counts into `within` and `found` and clears them.
void flush_rings(inout uvec3 radius_bins, inout uvec3 gather_bins,
                 inout uint within[SPPM_RADIUS_STEPS], inout uint found[SPPM_RADIUS_STEPS]) {
    [[unroll]] for (uint j = 0u; j < SPPM_RADIUS_STEPS; ++j) {
        within[j] += (radius_bins[j >> 2] >> (8u * (j & 3u))) & 0xffu;
        found[j] += (gather_bins[j >> 2] >> (8u * (j & 3u))) & 0xffu;
    }
    radius_bins = uvec3(0u);
    gather_bins = uvec3(0u);
}

// SPPM's first radius at a visible point, grown while the light around
// it looks flat (src/render/sppm.rs `first_radius`, its twin), and what the
// pass gathers within it: one scan of the ball of radius eps =
// params.gather_radius counts the photons within each of the radii r_j =
// eps 2^(-j/2), j < SPPM_RADIUS_STEPS. From the smallest ball out, each
// ring between r_j and r_(j-1) has the ball's area, so its count of
// RADIUS_HALF's photons and the ball's estimate the same number where the
// density is flat; the first ring whose count differs from its ball's by
// more than SPPM_RADIUS_KAPPA standard deviations stops the growth, and that
// ball is the radius (eps if none does). A caustic line or cusp stops it;
// flat light lets it grow. The other half's photons in the chosen ball are
// a gather independent of the choice; the same rule over GATHER_HALF's
// counts picks a ball for RADIUS_HALF's photons, so that the pass gathers
// the whole map and every photon by a radius its own half did not pick
// (a radius picked by the photons it counts leans toward them). The
// caller counts `found` as contributing.
FirstGather first_scan(vec3 p, vec3 n) {
    float eps = params.gather_radius;
    float eps2 = eps * eps;
    uint within[SPPM_RADIUS_STEPS];
    uint found[SPPM_RADIUS_STEPS];
    [[unroll]] for (uint j = 0u; j < SPPM_RADIUS_STEPS; ++j) {
        within[j] = 0u;
        found[j] = 0u;
    }
    uvec3 radius_bins = uvec3(0u);
    uvec3 gather_bins = uvec3(0u);
    uint pending = 0u;
    if (GATHER_MODE == GATHER_GRID) {
        // The counts are flushed once FIRST_CHUNK photons have been filed
        // since the last flush, across rows, and at the end.
        GridRows rows = grid_rows(p, eps);
        uvec2 range;
        bool more = next_row_range(rows, p, range);
        while (more) {
            uint end = min(range.y, range.x + (FIRST_CHUNK - pending));
            for (uint i = range.x; i < end; ++i) {
                first_visit(i, p, n, eps2, radius_bins, gather_bins);
            }
            pending += end - range.x;
            range.x = end;
            if (range.x == range.y) {
                more = next_row_range(rows, p, range);
            }
            if (pending == FIRST_CHUNK || !more) {
                flush_rings(radius_bins, gather_bins, within, found);
                pending = 0u;
            }
        }
    } else {
        uvec2 range = slab_range(p, eps);
        for (uint start = range.x; start < range.y; start += FIRST_CHUNK) {
            uint end = min(range.y, start + FIRST_CHUNK);
            uint i = start;
            for (; i + SCAN_CHUNK <= end; i += SCAN_CHUNK) {
                [[unroll]] for (uint k = 0u; k < SCAN_CHUNK; ++k) {
                    first_visit(i + k, p, n, eps2, radius_bins, gather_bins);
                }
            }
            for (; i < end; ++i) {
                first_visit(i, p, n, eps2, radius_bins, gather_bins);
            }
            flush_rings(radius_bins, gather_bins, within, found);
        }
    }
    // From rings to balls: ball j holds rings j, j + 1, ...
    [[unroll]] for (int j = int(SPPM_RADIUS_STEPS) - 2; j >= 0; --j) {
        within[j] += within[j + 1];
        found[j] += found[j + 1];
    }
    // The ball each half's counts pick: `stop` from RADIUS_HALF's (the
    // pixel's radius), `other` from GATHER_HALF's.
    uint stop = 0u;
    uint other = 0u;
    [[unroll]] for (uint j = SPPM_RADIUS_STEPS - 1u; j > 0u; --j) {
        float ball = float(within[j]);
        float ring = float(within[j - 1u]) - ball;
        if (stop == 0u && abs(ring - ball) > SPPM_RADIUS_KAPPA * sqrt(ring + ball + 1.0)) {
            stop = j;
        }
        float other_ball = float(found[j]);
        float other_ring = float(found[j - 1u]) - other_ball;
        if (other == 0u
            && abs(other_ring - other_ball)
                   > SPPM_RADIUS_KAPPA * sqrt(other_ring + other_ball + 1.0)) {
            other = j;
        }
    }
    // The second walk, over the larger of the two balls: GATHER_HALF's
    // photons within the pixel's ball, RADIUS_HALF's within the other.
    float gather_ball2 = eps2 * exp2(-float(stop));
    float radius_ball2 = eps2 * exp2(-float(other));
    float reach = sqrt(max(gather_ball2, radius_ball2));
    vec3 radius_power = vec3(0.0);
    vec3 gather_power = vec3(0.0);
    uint radius_count = 0u;
    uint gather_count = 0u;
#define CROSS_VISIT(slot)                                                              \
    cross_visit(slot, p, n, radius_ball2, gather_ball2, radius_power, radius_count, gather_power, \
                gather_count)
    FOR_EACH_SLOT_WITHIN(p, reach, CROSS_VISIT)
#undef CROSS_VISIT
    // The pixel's disc over the other ball's (ball j's area is eps2 2^-j).
    float scale = exp2(float(other) - float(stop));
    return FirstGather(sqrt(gather_ball2), gather_power + scale * radius_power,
                       gather_count + radius_count,
                       0.5 * (float(gather_count) + scale * float(radius_count)));
}

#endif
