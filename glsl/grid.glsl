// The grid gather's cells and rows (photon::Grid in Rust, with the same
// arithmetic), and the sort key that orders floats as uints.
// A part of common.glsl, which includes it.

#ifndef CAUSTICS_GRID_GLSL
#define CAUSTICS_GRID_GLSL

// A float as a uint in the same order (negative floats flip entirely,
// positive ones flip the sign bit).
uint ordered_bits(float f) {
    uint bits = floatBitsToUint(f);
    return (bits & 0x80000000u) != 0u ? ~bits : bits | 0x80000000u;
}

// The grid cell holding p; points outside the grid belong to the nearest
// boundary cell.
ivec3 grid_cell_coords(vec3 p, vec3 grid_min, vec3 inv_cell_size, uvec3 dims) {
    return clamp(ivec3(floor((p - grid_min) * inv_cell_size)), ivec3(0), ivec3(dims) - 1);
}

// A cell's linear index (x fastest).
uint grid_cell_index(ivec3 c, uvec3 dims) {
    return (uint(c.z) * dims.y + uint(c.y)) * dims.x + uint(c.x);
}

// The rows of cells (y, z) within `reach` of p: lo.x ..= hi.x in y and
// lo.y ..= hi.y in z (photon::Grid::rows_near in Rust, the same arithmetic).
// Each photon is filed once, in its own cell; a query reads the x range
// its ball spans in each of these rows.
void grid_rows_near(vec3 p, vec3 grid_min, vec3 inv_cell_size, uvec3 dims, float reach,
                    out ivec2 lo, out ivec2 hi) {
    ivec2 last = ivec2(dims.yz) - 1;
    lo = clamp(ivec2(floor((p.yz - reach - grid_min.yz) * inv_cell_size.yz)), ivec2(0), last);
    hi = clamp(ivec2(floor((p.yz + reach - grid_min.yz) * inv_cell_size.yz)), ivec2(0), last);
}

// How far q is from row k's span along one axis (0 within it). The first
// and last rows reach on outward: they hold the photons clamped into them.
float grid_row_gap(float q, int k, int last, float grid_min, float cell_size) {
    float below = k == 0 ? 0.0 : grid_min + float(k) * cell_size - q;
    float above = k == last ? 0.0 : q - (grid_min + float(k + 1) * cell_size);
    return max(max(below, above), 0.0);
}

#endif
