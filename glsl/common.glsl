// Structs shared with Rust (src/scene/layout.rs, src/photon/mod.rs,
// src/render/params.rs), std430. One definition per side; tests/layout.rs
// checks every offset against this file's compiled SPIR-V.

#ifndef CAUSTICS_COMMON_GLSL
#define CAUSTICS_COMMON_GLSL

#define MAX_WAVES 16
#define PI 3.14159265358979
#define INF 1.0e30

// Photon flags: 0 is a stored caustic photon; the rest are sentinels.
#define PHOTON_STORED 0u
#define PHOTON_ESCAPED 1u
#define PHOTON_DIRECT 2u
#define PHOTON_EXHAUSTED 3u
// Sentinel coordinate: far outside any scene, so it sorts last on every axis
// and no gather point is ever within epsilon of it.
#define SENTINEL_COORD 1.0e30

#define LIGHT_POINT 0u
#define LIGHT_RECT 1u

#define GATHER_NAIVE 0u
#define GATHER_SORTED 1u

struct Camera {
    vec3 origin;
    float tan_half_fov_y;
    vec3 forward;
    float aspect;
    vec3 right;
    float _pad0;
    vec3 up;
    float _pad1;
};

struct Light {
    vec3 position;  // point: position; rect: centre
    uint kind;
    vec3 edge_u;    // rect: full edge vectors; the rect is centre +- edge/2
    float power;    // total emitted power, W
    vec3 edge_v;
    float _pad0;
    vec3 normal;    // rect: the side it emits into
    float _pad1;
    vec3 color;     // relative spectrum, multiplies power per channel
    float _pad2;
};

struct Wave {
    float amplitude;
    float kx;
    float ky;
    float phase;    // phase - omega(k) * t, evaluated on the CPU for the frame's time
};

struct Scene {
    Camera camera;
    Light light;
    vec3 tile_albedo_a;
    float tile_size;
    vec3 tile_albedo_b;
    float grout_width;
    vec3 grout_albedo;
    float ambient_irradiance;
    vec3 wall_albedo;
    float pool_half_size;
    vec3 sky_radiance;
    float wall_height;
    vec3 bounds_min;
    float water_rest_height;
    vec3 bounds_max;
    float water_ior;
    float water_amplitude_sum;  // sum |A|: the surface stays within rest +- this
    float water_slope_bound;    // sum |A| |k|: bound on |grad h|
    uint wave_count;
    uint _pad0;
    Wave waves[MAX_WAVES];
};

struct Photon {
    vec3 position;
    uint flags;
    vec3 direction;  // incident direction of travel, unit
    float power;     // W
};

struct PhotonPassParams {
    uint map_side;
    uint seed;
    uint max_bounces;
    float photon_power;
};

struct GatherParams {
    uint width;
    uint height;
    uint trace_depth;
    uint gather_mode;
    uint photon_count;   // naive: every slot; sorted: the valid (stored) count
    uint sort_axis;
    float gather_radius;
    float photon_power;
};

// ---- Random numbers: a PCG stream keyed by (seed, photon index) ----------

uint pcg_hash(uint v) {
    uint state = v * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}

uint rng_init(uint seed, uint index) {
    return pcg_hash(index ^ pcg_hash(seed));
}

// Uniform in [0, 1), 24 bits.
float rng_next(inout uint state) {
    state = state * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    word = (word >> 22u) ^ word;
    return float(word >> 8u) * (1.0 / 16777216.0);
}

#endif
