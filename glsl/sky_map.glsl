// A sky light's equirectangular map in the asset texels (src/scene/sky_map.rs
// packs it and says how its texels map to directions; its twins are
// `sky_map::sample` and `sky_map::lookup`): the radiance toward a direction,
// and directions drawn by luminance through the cumulative tables.
// A part of scene.glsl.

#ifndef CAUSTICS_SKY_MAP_GLSL
#define CAUSTICS_SKY_MAP_GLSL

struct SkySample {
    vec3 direction;  // toward the sky
    vec3 radiance;   // the map's texel, W/(m^2 sr)
    float pdf;       // per steradian; 0 at a pole
};

struct SkyMapHeader {
    uint width;
    uint height;
    vec2 rotation;  // cos, sin
};

SkyMapHeader sky_map_header(uint at) {
    uvec4 h = texelFetch(asset_texels, int(at));
    return SkyMapHeader(h.x, h.y, uintBitsToFloat(h.zw));
}

// Texel (c, r): its radiance, and its density over the unit square in w.
vec4 sky_map_texel(uint at, SkyMapHeader m, uint c, uint r) {
    return uintBitsToFloat(texelFetch(asset_texels, int(at + SKY_MAP_HEADER_TEXELS + r * m.width + c)));
}

float sky_map_cdf(uint at, SkyMapHeader m, uint i) {
    uint base = at + SKY_MAP_HEADER_TEXELS + m.width * m.height;
    uvec4 t = texelFetch(asset_texels, int(base + i / 4u));
    uint k = i % 4u;
    // By selects: a vector indexed by a per-lane value goes through memory
    // on lavapipe.
    return uintBitsToFloat(k == 0u ? t.x : k == 1u ? t.y : k == 2u ? t.z : t.w);
}

// In the table of n + 1 values from `first`, the bin holding u (x) and
// where in it u falls (y).
vec2 sky_map_search(uint at, SkyMapHeader m, uint first, uint n, float u) {
    uint lo = 0u;
    uint hi = n;
    [[dont_unroll]] while (hi - lo > 1u) {
        uint mid = (lo + hi) / 2u;
        if (sky_map_cdf(at, m, first + mid) <= u) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    float c0 = sky_map_cdf(at, m, first + lo);
    float c1 = sky_map_cdf(at, m, first + lo + 1u);
    float along = c1 > c0 ? (u - c0) / (c1 - c0) : 0.5;
    return vec2(float(lo), clamp(along, 0.0, 1.0));
}

// dw = 2 pi^2 sin(theta) du dv.
float sky_map_solid_angle_pdf(float density, float sin_theta) {
    return sin_theta > 0.0 ? density / (2.0 * PI * PI * sin_theta) : 0.0;
}

// A direction by the map's luminance at u in [0, 1)^2.
SkySample sky_map_sample(uint at, vec2 u) {
    SkyMapHeader m = sky_map_header(at);
    vec2 row = sky_map_search(at, m, 0u, m.height, u.y);
    uint r = uint(row.x);
    vec2 col = sky_map_search(at, m, m.height + 1u + r * (m.width + 1u), m.width, u.x);
    uint c = uint(col.x);
    float theta = PI * (row.x + row.y) / float(m.height);
    float phi = PI * (1.0 - 2.0 * (col.x + col.y) / float(m.width));
    float sin_t = sin(theta);
    vec2 local = vec2(cos(phi), sin(phi)) * sin_t;
    vec2 turned = vec2(m.rotation.x * local.x - m.rotation.y * local.y,
                       m.rotation.y * local.x + m.rotation.x * local.y);
    vec4 t = sky_map_texel(at, m, c, r);
    return SkySample(vec3(turned, cos(theta)), t.xyz, sky_map_solid_angle_pdf(t.w, sin_t));
}

// The radiance toward d (unit) and the density sky_map_sample draws it with.
SkySample sky_map_lookup(uint at, vec3 d) {
    SkyMapHeader m = sky_map_header(at);
    vec2 local = vec2(m.rotation.x * d.x + m.rotation.y * d.y, -m.rotation.y * d.x + m.rotation.x * d.y);
    // atan(0, 0) is undefined: the poles take azimuth 0.
    float phi = local == vec2(0.0) ? 0.0 : atan(local.y, local.x);
    float u = (PI - phi) / (2.0 * PI);
    float z = clamp(d.z, -1.0, 1.0);
    float v = acos(z) / PI;
    uint c = min(uint(u * float(m.width)), m.width - 1u);
    uint r = min(uint(v * float(m.height)), m.height - 1u);
    vec4 t = sky_map_texel(at, m, c, r);
    return SkySample(d, t.xyz, sky_map_solid_angle_pdf(t.w, sqrt(max(0.0, 1.0 - z * z))));
}

#endif
