// Scene intersection and materials: the pool (floor, four walls) and the
// water surface, the zero level of phi(x, y, z) = z - h(x, y).

#ifndef CAUSTICS_SCENE_GLSL
#define CAUSTICS_SCENE_GLSL

#include "common.glsl"

#extension GL_EXT_control_flow_attributes : require

layout(std430, binding = 0) readonly buffer SceneBuffer { Scene scene; };

#define MAT_NONE 0u
#define MAT_FLOOR 1u
#define MAT_WALL 2u
#define MAT_WATER 3u

// Offset along the normal when a ray leaves a surface, in scene units.
#define SURFACE_EPSILON 1.0e-4
#define MARCH_STEPS 160
#define BISECTION_STEPS 24
#define MARCH_MIN_STEP 1.0e-3

struct Hit {
    float t;
    vec3 position;
    vec3 normal;    // diffuse: facing the incoming ray; water: up (into the air)
    uint material;
};

float water_height(vec2 p) {
    float h = scene.water_rest_height;
    [[dont_unroll]] for (uint i = 0u; i < scene.wave_count; ++i) {
        Wave w = scene.waves[i];
        h += w.amplitude * sin(w.kx * p.x + w.ky * p.y + w.phase);
    }
    return h;
}

vec2 water_gradient(vec2 p) {
    vec2 g = vec2(0.0);
    [[dont_unroll]] for (uint i = 0u; i < scene.wave_count; ++i) {
        Wave w = scene.waves[i];
        g += w.amplitude * cos(w.kx * p.x + w.ky * p.y + w.phase) * vec2(w.kx, w.ky);
    }
    return g;
}

vec3 water_normal(vec2 p) {
    vec2 g = water_gradient(p);
    return normalize(vec3(-g, 1.0));
}

float phi(vec3 p) {
    return p.z - water_height(p.xy);
}

// Slab test against the box [lo, hi]: the ray's [t_enter, t_exit].
vec2 box_interval(vec3 o, vec3 d, vec3 lo, vec3 hi) {
    vec3 inv = 1.0 / d;
    vec3 t0 = (lo - o) * inv;
    vec3 t1 = (hi - o) * inv;
    vec3 tmin = min(t0, t1);
    vec3 tmax = max(t0, t1);
    return vec2(max(max(tmin.x, tmin.y), tmin.z), min(min(tmax.x, tmax.y), tmax.z));
}

// Ray-march phi inside the slab that can hold the surface. The step |phi|/L
// never jumps over a root because phi is L-Lipschitz along the ray with
// L = |d.z| + slope_bound * |d.xy|; a sign change is refined by bisection.
bool intersect_water(vec3 o, vec3 d, float t_max, out float t_hit) {
    float half_size = scene.pool_half_size;
    float reach = scene.water_amplitude_sum + 1.0e-4;
    vec3 lo = vec3(-half_size, -half_size, scene.water_rest_height - reach);
    vec3 hi = vec3(half_size, half_size, scene.water_rest_height + reach);
    vec2 span = box_interval(o, d, lo, hi);
    float t0 = max(span.x, 0.0);
    float t_end = min(span.y, t_max);
    if (t0 >= t_end) {
        return false;
    }
    float lipschitz = abs(d.z) + scene.water_slope_bound * length(d.xy);
    float f0 = phi(o + t0 * d);
    [[dont_unroll]] for (int i = 0; i < MARCH_STEPS; ++i) {
        float t1 = min(t0 + max(abs(f0) / lipschitz, MARCH_MIN_STEP), t_end);
        float f1 = phi(o + t1 * d);
        if ((f0 > 0.0) != (f1 > 0.0)) {
            [[dont_unroll]] for (int j = 0; j < BISECTION_STEPS; ++j) {
                float tm = 0.5 * (t0 + t1);
                float fm = phi(o + tm * d);
                if ((fm > 0.0) == (f0 > 0.0)) {
                    t0 = tm;
                    f0 = fm;
                } else {
                    t1 = tm;
                }
            }
            t_hit = 0.5 * (t0 + t1);
            return t_hit > 0.0;
        }
        if (t1 >= t_end) {
            return false;
        }
        t0 = t1;
        f0 = f1;
    }
    return false;
}

// Axis-aligned rectangle in the plane coord[axis] = value, bounded on the
// other two axes; double-sided.
void intersect_plane(vec3 o, vec3 d, int axis, float value, vec2 lo, vec2 hi, uint material,
                     inout Hit hit) {
    if (abs(d[axis]) < 1.0e-12) {
        return;
    }
    float t = (value - o[axis]) / d[axis];
    if (t <= 0.0 || t >= hit.t) {
        return;
    }
    vec3 p = o + t * d;
    int a = (axis + 1) % 3;
    int b = (axis + 2) % 3;
    vec2 q = vec2(p[a], p[b]);
    if (any(lessThan(q, lo)) || any(greaterThan(q, hi))) {
        return;
    }
    vec3 n = vec3(0.0);
    n[axis] = d[axis] > 0.0 ? -1.0 : 1.0;
    hit.t = t;
    hit.position = p;
    hit.normal = n;
    hit.material = material;
}

Hit intersect_scene(vec3 o, vec3 d, float t_max) {
    Hit hit;
    hit.t = t_max;
    hit.material = MAT_NONE;
    hit.position = vec3(0.0);
    hit.normal = vec3(0.0, 0.0, 1.0);
    float s = scene.pool_half_size;
    float top = scene.wall_height;
    // Floor z = 0 (bounded on x, y), walls x = +-s (y, z), y = +-s (z, x).
    intersect_plane(o, d, 2, 0.0, vec2(-s, -s), vec2(s, s), MAT_FLOOR, hit);
    intersect_plane(o, d, 0, -s, vec2(-s, 0.0), vec2(s, top), MAT_WALL, hit);
    intersect_plane(o, d, 0, s, vec2(-s, 0.0), vec2(s, top), MAT_WALL, hit);
    intersect_plane(o, d, 1, -s, vec2(0.0, -s), vec2(top, s), MAT_WALL, hit);
    intersect_plane(o, d, 1, s, vec2(0.0, -s), vec2(top, s), MAT_WALL, hit);
    float t_water;
    if (intersect_water(o, d, hit.t, t_water)) {
        hit.t = t_water;
        hit.position = o + t_water * d;
        hit.normal = water_normal(hit.position.xy);
        hit.material = MAT_WATER;
    }
    return hit;
}

// Unpolarised Fresnel reflectance of a dielectric interface.
// cos_i > 0 on the incident side, eta = n_incident / n_transmitted.
float fresnel_dielectric(float cos_i, float eta) {
    float sin2_t = eta * eta * max(0.0, 1.0 - cos_i * cos_i);
    if (sin2_t >= 1.0) {
        return 1.0;  // total internal reflection
    }
    float cos_t = sqrt(1.0 - sin2_t);
    float rs = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    float rp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    return 0.5 * (rs * rs + rp * rp);
}

// The water interface as seen by a ray travelling along d.
struct Interface {
    vec3 normal;     // facing the incoming ray
    float eta;       // n_incident / n_transmitted
    float cos_i;
    float reflectance;
};

Interface water_interface(vec3 d, vec3 up_normal) {
    Interface f;
    bool from_air = dot(d, up_normal) < 0.0;
    f.normal = from_air ? up_normal : -up_normal;
    f.eta = from_air ? 1.0 / scene.water_ior : scene.water_ior;
    f.cos_i = clamp(-dot(d, f.normal), 0.0, 1.0);
    f.reflectance = fresnel_dielectric(f.cos_i, f.eta);
    return f;
}

vec3 diffuse_albedo(Hit hit) {
    if (hit.material == MAT_WALL) {
        return scene.wall_albedo;
    }
    // Floor tiles with grout lines, so refraction shows as bent lines.
    vec2 cell = hit.position.xy / scene.tile_size;
    vec2 f = fract(cell);
    float edge = scene.grout_width / scene.tile_size;
    if (any(lessThan(f, vec2(edge * 0.5))) || any(greaterThan(f, vec2(1.0 - edge * 0.5)))) {
        return scene.grout_albedo;
    }
    ivec2 c = ivec2(floor(cell));
    return ((c.x + c.y) & 1) == 0 ? scene.tile_albedo_a : scene.tile_albedo_b;
}

#endif
