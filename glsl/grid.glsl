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

// The rows of cells (y, z) a photon at p is filed in, lo.x ..= hi.x in y
// and lo.y ..= hi.y in z: every row whose span comes within `reach` of p.
// Rows are more than 2 reach across, so that is at most two a side; and a
// query within reach of the photon lies in one of them (the arithmetic is
// monotone in p), so a query reads only its own row.
void grid_rows_of(vec3 p, vec3 grid_min, vec3 inv_cell_size, uvec3 dims, float reach,
                  out ivec2 lo, out ivec2 hi) {
    ivec2 last = ivec2(dims.yz) - 1;
    lo = clamp(ivec2(floor((p.yz - reach - grid_min.yz) * inv_cell_size.yz)), ivec2(0), last);
    hi = clamp(ivec2(floor((p.yz + reach - grid_min.yz) * inv_cell_size.yz)), ivec2(0), last);
}

#endif
