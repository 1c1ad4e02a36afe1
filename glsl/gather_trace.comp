#version 460
// Pass 2: Whitted ray tracing from the camera to trace depth D. At the water
// both the reflected and the refracted ray are followed, weighted by Fresnel;
// at a diffuse hit, direct light (shadow ray) plus the caustic photons within
// the gather radius, found by a full scan or in the sorted range.

#include "scene.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(std430, binding = 1) readonly buffer PhotonMap { Photon photons[]; };
layout(binding = 2, rgba32f) uniform writeonly image2D radiance_image;
// Per pixel: (photons tested, gather queries).
layout(std430, binding = 3) writeonly buffer GatherCounts { uvec2 gather_counts[]; };

layout(push_constant) uniform Push { GatherParams params; };

#define STACK_SIZE 8
#define RECT_LIGHT_SAMPLES 4  // per edge: a fixed 4x4 grid, so images are noise-free
#define MIN_PATH_WEIGHT 1.0e-4

uint visited_total = 0u;
uint query_total = 0u;

bool photon_contributes(Photon ph, vec3 p, vec3 n, float r2) {
    vec3 d = ph.position - p;
    // Only photons that arrived at the side the normal faces: keeps a wall's
    // photons out of the floor next to it.
    return dot(d, d) < r2 && dot(ph.direction, n) < 0.0;
}

// First index in [0, count) whose sort coordinate is >= key.
uint lower_bound(float key, uint count) {
    uint lo = 0u;
    uint hi = count;
    while (lo < hi) {
        uint mid = (lo + hi) >> 1;
        if (photons[mid].position[params.sort_axis] < key) {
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
        if (photons[mid].position[params.sort_axis] <= key) {
            lo = mid + 1u;
        } else {
            hi = mid;
        }
    }
    return lo;
}

// Irradiance from caustic photons at p (W/m^2): the box-kernel density
// estimate photon_power * #{|p - p_i| < r} / (pi r^2), the paper's count.
float gather_photons(vec3 p, vec3 n) {
    float r = params.gather_radius;
    float r2 = r * r;
    uint begin = 0u;
    uint end = params.photon_count;
    if (params.gather_mode == GATHER_SORTED) {
        float key = p[params.sort_axis];
        begin = lower_bound(key - r, params.photon_count);
        end = upper_bound(key + r, params.photon_count);
    }
    uint found = 0u;
    for (uint i = begin; i < end; ++i) {
        Photon ph = photons[i];
        if (ph.flags == PHOTON_STORED && photon_contributes(ph, p, n, r2)) {
            found += 1u;
        }
    }
    visited_total += end - begin;
    query_total += 1u;
    return params.photon_power * float(found) / (PI * r2);
}

bool visible(vec3 from, vec3 to) {
    vec3 d = to - from;
    float dist = length(d);
    Hit h = intersect_scene(from, d / dist, dist * (1.0 - 1.0e-4));
    return h.material == MAT_NONE;
}

// Direct irradiance from the light (W/m^2 per unit of light colour). The
// water blocks shadow rays: light through it arrives as photons.
float direct_irradiance(vec3 p, vec3 n) {
    Light light = scene.light;
    vec3 from = p + SURFACE_EPSILON * n;
    if (light.kind == LIGHT_POINT) {
        vec3 to_light = light.position - p;
        float r2 = dot(to_light, to_light);
        float cos_theta = dot(n, to_light) * inversesqrt(r2);
        if (cos_theta <= 0.0 || !visible(from, light.position)) {
            return 0.0;
        }
        float intensity = light.power / (4.0 * PI);  // W/sr
        return intensity * cos_theta / r2;
    }
    // Lambertian one-sided rectangle of radiance power / (pi * area).
    float area = length(cross(light.edge_u, light.edge_v));
    float radiance = light.power / (PI * area);
    float e = 0.0;
    for (int i = 0; i < RECT_LIGHT_SAMPLES; ++i) {
        for (int j = 0; j < RECT_LIGHT_SAMPLES; ++j) {
            vec2 s = (vec2(i, j) + 0.5) / float(RECT_LIGHT_SAMPLES) - 0.5;
            vec3 q = light.position + s.x * light.edge_u + s.y * light.edge_v;
            vec3 w = q - p;
            float r2 = dot(w, w);
            w *= inversesqrt(r2);
            float cos_p = dot(n, w);
            float cos_l = -dot(light.normal, w);
            if (cos_p > 0.0 && cos_l > 0.0 && visible(from, q)) {
                e += radiance * cos_p * cos_l / r2;
            }
        }
    }
    return e * area / float(RECT_LIGHT_SAMPLES * RECT_LIGHT_SAMPLES);
}

struct PathNode {
    vec3 origin;
    uint level;   // specular events so far
    vec3 dir;
    vec3 weight;
};

vec3 trace(vec3 origin, vec3 dir) {
    PathNode stack[STACK_SIZE];
    int top = 0;
    stack[0] = PathNode(origin, 0u, dir, vec3(1.0));
    vec3 radiance = vec3(0.0);
    while (top >= 0) {
        PathNode node = stack[top--];
        Hit hit = intersect_scene(node.origin, node.dir, INF);
        if (hit.material == MAT_NONE) {
            radiance += node.weight * scene.sky_radiance;
            continue;
        }
        if (hit.material == MAT_WATER) {
            if (node.level >= params.trace_depth) {
                continue;  // trace depth exhausted
            }
            Interface f = water_interface(node.dir, hit.normal);
            float reflected = f.reflectance;
            vec3 rw = node.weight * reflected;
            if (max(rw.x, max(rw.y, rw.z)) > MIN_PATH_WEIGHT && top + 1 < STACK_SIZE) {
                stack[++top] = PathNode(hit.position + SURFACE_EPSILON * f.normal, node.level + 1u,
                                        reflect(node.dir, f.normal), rw);
            }
            if (reflected < 1.0) {
                // Radiance crossing into the camera's medium scales by
                // (n_camera / n_other)^2 = eta^2.
                vec3 tw = node.weight * (1.0 - reflected) * f.eta * f.eta;
                if (max(tw.x, max(tw.y, tw.z)) > MIN_PATH_WEIGHT && top + 1 < STACK_SIZE) {
                    stack[++top] = PathNode(hit.position - SURFACE_EPSILON * f.normal, node.level + 1u,
                                            normalize(refract(node.dir, f.normal, f.eta)), tw);
                }
            }
            continue;
        }
        vec3 albedo = diffuse_albedo(hit);
        float irradiance = direct_irradiance(hit.position, hit.normal) +
                           gather_photons(hit.position, hit.normal);
        radiance += node.weight * albedo / PI *
                    (irradiance * scene.light.color + scene.ambient_irradiance);
    }
    return radiance;
}

void main() {
    uvec2 pixel = gl_GlobalInvocationID.xy;
    if (pixel.x >= params.width || pixel.y >= params.height) {
        return;
    }
    Camera cam = scene.camera;
    vec2 ndc = (vec2(pixel) + 0.5) / vec2(params.width, params.height) * 2.0 - 1.0;
    vec3 dir = normalize(cam.forward + ndc.x * cam.tan_half_fov_y * cam.aspect * cam.right -
                         ndc.y * cam.tan_half_fov_y * cam.up);
    vec3 radiance = trace(cam.origin, dir);
    imageStore(radiance_image, ivec2(pixel), vec4(radiance, 1.0));
    gather_counts[pixel.y * params.width + pixel.x] = uvec2(visited_total, query_total);
}
