#version 460
// Pass 1: one photon per invocation, traced from the light through the water
// until its first diffuse hit. Caustic photons (at least one specular event
// before the diffuse hit) are stored; everything else leaves a sentinel.

#include "scene.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(std430, binding = 1) writeonly buffer PhotonMap { Photon photons[]; };
// [stored, escaped, direct, exhausted]
layout(std430, binding = 2) buffer PhotonCounters { uint counters[4]; };

layout(push_constant) uniform Push { PhotonPassParams params; };

vec3 uniform_sphere(float u, float v) {
    float z = 1.0 - 2.0 * u;
    float r = sqrt(max(0.0, 1.0 - z * z));
    float a = 2.0 * PI * v;
    return vec3(r * cos(a), r * sin(a), z);
}

// Cosine-weighted direction around n.
vec3 cosine_hemisphere(vec3 n, float u, float v) {
    float r = sqrt(u);
    float a = 2.0 * PI * v;
    vec3 t = normalize(abs(n.x) < 0.9 ? cross(n, vec3(1.0, 0.0, 0.0)) : cross(n, vec3(0.0, 1.0, 0.0)));
    vec3 b = cross(n, t);
    return normalize(r * cos(a) * t + r * sin(a) * b + sqrt(max(0.0, 1.0 - u)) * n);
}

void finish(uint index, uint flags, vec3 position, vec3 direction) {
    Photon p;
    p.position = flags == PHOTON_STORED ? position : vec3(SENTINEL_COORD);
    p.flags = flags;
    p.direction = direction;
    p.power = flags == PHOTON_STORED ? params.photon_power : 0.0;
    photons[index] = p;
    atomicAdd(counters[flags], 1u);
}

void main() {
    uvec2 id = gl_GlobalInvocationID.xy;
    uint side = params.map_side;
    if (id.x >= side || id.y >= side) {
        return;
    }
    uint index = id.y * side + id.x;
    uint rng = rng_init(params.seed, index);

    Light light = scene.light;
    vec3 origin;
    vec3 dir;
    float u0 = rng_next(rng);
    float u1 = rng_next(rng);
    if (light.kind == LIGHT_RECT) {
        float u2 = rng_next(rng);
        float u3 = rng_next(rng);
        origin = light.position + (u0 - 0.5) * light.edge_u + (u1 - 0.5) * light.edge_v;
        dir = cosine_hemisphere(light.normal, u2, u3);
    } else {
        origin = light.position;
        dir = uniform_sphere(u0, u1);
    }

    bool specular = false;
    for (uint bounce = 0u; bounce < params.max_bounces; ++bounce) {
        Hit hit = intersect_scene(origin, dir, INF);
        if (hit.material == MAT_NONE) {
            finish(index, PHOTON_ESCAPED, origin, dir);
            return;
        }
        if (hit.material == MAT_WATER) {
            Interface f = water_interface(dir, hit.normal);
            // Russian roulette on the Fresnel reflectance keeps every photon
            // at the same power.
            if (rng_next(rng) < f.reflectance) {
                dir = reflect(dir, f.normal);
                origin = hit.position + SURFACE_EPSILON * f.normal;
            } else {
                dir = normalize(refract(dir, f.normal, f.eta));
                origin = hit.position - SURFACE_EPSILON * f.normal;
            }
            specular = true;
            continue;
        }
        // Diffuse: a caustic photon is stored; direct light is pass 2's job.
        finish(index, specular ? PHOTON_STORED : PHOTON_DIRECT, hit.position, dir);
        return;
    }
    finish(index, PHOTON_EXHAUSTED, origin, dir);
}
