#version 460
// Pass 2: Whitted ray tracing from the camera to trace depth D; at a diffuse
// hit, direct light (shadow rays) plus the photons within the gather radius,
// found by a full scan or in the sorted range. Writes radiance, or the
// irradiance AOV.

#include "scene.glsl"

layout(local_size_x = 8, local_size_y = 8) in;

layout(std430, binding = 1) readonly buffer PhotonMap { Photon photons[]; };
layout(binding = 2, rgba32f) uniform writeonly image2D radiance_image;
// Per pixel: (photons tested, gather queries, photons within the radius,
// 1 if the loop limit was reached).
layout(std430, binding = 3) writeonly buffer GatherCounts { uvec4 gather_counts[]; };
// Grid gather: cell c holds the map's slots [cell_starts[c], cell_starts[c + 1]).
layout(std430, binding = 4) readonly buffer CellStarts { uint cell_starts[]; };

layout(push_constant) uniform Push { GatherParams params; };

// The pass's modes (GatherConstants in src/render/params.rs), fixed when the
// pipeline is made so that only the chosen paths are compiled in.
layout(constant_id = 1) const uint GATHER_MODE = GATHER_SORTED;
layout(constant_id = 2) const uint KERNEL = KERNEL_BOX;
layout(constant_id = 3) const uint OUTPUT_KIND = OUTPUT_RADIANCE;
// 1: no shadow rays; the direct light is in the photon map.
layout(constant_id = 4) const uint DIRECT_FROM_PHOTONS = 0u;
// Specular bounces followed along a camera path, 1 to 4.
layout(constant_id = 5) const uint TRACE_DEPTH = 4u;

// Sized by the trace depth, because on lavapipe a larger private array costs
// every invocation: the walk's stack never holds more than TRACE_DEPTH + 1
// nodes (each level leaves at most one sibling waiting), and a path tree
// ends in at most 2^TRACE_DEPTH diffuse hits (its leaves).
const int STACK_SIZE = int(TRACE_DEPTH) + 1;
const int MAX_DIFFUSE_HITS = 1 << TRACE_DEPTH;
// A full scan takes its photons SCAN_CHUNK at a time (an unrolled chunk is
// one iteration of the loop), to stay under lavapipe's loop limit (see
// loop_limit_reached in common.glsl), which reports it if it is met anyway.
#define SCAN_CHUNK 16u
#define RECT_LIGHT_SAMPLES 4  // per edge: a fixed 4x4 grid, so images are noise-free
#define MIN_PATH_WEIGHT 1.0e-4

uint visited_total = 0u;
uint query_total = 0u;
uint contributing_total = 0u;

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

// Adds photon i's share of the density estimate at p.
void visit(uint i, vec3 p, vec3 n, float r, inout vec3 sum) {
    Photon ph = photons[i];
    vec3 d = ph.position - p;
    float d2 = dot(d, d);
    // Only photons that arrived at the side the normal faces: keeps a wall's
    // photons out of the floor next to it.
    if (ph.flags == PHOTON_STORED && d2 < r * r && dot(decode_direction(ph.direction), n) < 0.0) {
        sum += KERNEL == KERNEL_CONE ? ph.power * (1.0 - sqrt(d2) / r) : ph.power;
        contributing_total += 1u;
    }
    visited_total += 1u;
}

// Irradiance from the photons near p (W/m^2 per channel): the density
// estimate sum Phi_i K(|p - p_i| / r) / (pi r^2), with the box kernel (the
// paper's count, K = 1) or Jensen's cone filter (K = 1 - d / r, normalised
// by 1 / (1 - 2/3)). The photons come from a full scan, the sorted range of
// the ε-slab, or the grid cells the ε-ball overlaps.
vec3 gather_photons(vec3 p, vec3 n) {
    float r = params.gather_radius;
    vec3 sum = vec3(0.0);
    if (GATHER_MODE == GATHER_GRID) {
        // The cell range is widened a little so that no rounding difference
        // from the sort's own cell arithmetic can drop a photon at the edge.
        float reach = r * 1.0001 + 1.0e-6;
        ivec3 last = ivec3(params.grid_dims) - 1;
        vec3 lo = (p - reach - params.grid_min) * params.inv_cell_size;
        vec3 hi = (p + reach - params.grid_min) * params.inv_cell_size;
        ivec3 c0 = clamp(ivec3(floor(lo)), ivec3(0), last);
        ivec3 c1 = clamp(ivec3(floor(hi)), ivec3(0), last);
        // Photons outside the grid sit in its boundary cells, where the
        // cell box does not bound them: cull only when the ball is inside the
        // grid.
        bool cull = all(greaterThanEqual(lo, vec3(0.0))) && all(lessThan(hi, vec3(params.grid_dims)));
        // Cells are in linear order, x fastest, so the cells a row (y, z)
        // holds within the ball are one contiguous range of the map: find
        // the ball's x extent over the row, then scan that range.
        for (int z = c0.z; z <= c1.z; ++z) {
            float z_min = params.grid_min.z + float(z) * params.cell_size;
            float dz = cull ? p.z - clamp(p.z, z_min, z_min + params.cell_size) : 0.0;
            for (int y = c0.y; y <= c1.y; ++y) {
                float y_min = params.grid_min.y + float(y) * params.cell_size;
                float dy = cull ? p.y - clamp(p.y, y_min, y_min + params.cell_size) : 0.0;
                float w2 = reach * reach - dy * dy - dz * dz;
                if (w2 < 0.0) {
                    continue;  // the ball does not reach this row
                }
                float w = cull ? sqrt(w2) : reach;
                int x0 = clamp(int(floor((p.x - w - params.grid_min.x) * params.inv_cell_size)), 0, last.x);
                int x1 = clamp(int(floor((p.x + w - params.grid_min.x) * params.inv_cell_size)), 0, last.x);
                uint row = (uint(z) * params.grid_dims.y + uint(y)) * params.grid_dims.x;
                uint end = cell_starts[row + uint(x1) + 1u];
                for (uint i = cell_starts[row + uint(x0)]; i < end; ++i) {
                    visit(i, p, n, r, sum);
                }
            }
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
    query_total += 1u;
    float norm = KERNEL == KERNEL_CONE ? 3.0 : 1.0;
    return sum * (norm / (PI * r * r));
}

// Direct irradiance from the lights (W/m^2 per channel). Anything specular
// blocks shadow rays: light through the water or off a mirror arrives as
// photons.
vec3 direct_irradiance(vec3 p, vec3 n) {
    vec3 e = vec3(0.0);
    if (DIRECT_FROM_PHOTONS != 0u) {
        return e;
    }
    vec3 from = p + SURFACE_EPSILON * n;
    [[dont_unroll]] for (uint l = 0u; l < scene.light_count; ++l) {
        Light light = scene.lights[l];
        if (scene_has(FEATURE_LIGHT(LIGHT_POINT)) && light.kind == LIGHT_POINT) {
            vec3 to_light = light.position - p;
            float r2 = dot(to_light, to_light);
            float cos_theta = dot(n, to_light) * inversesqrt(r2);
            if (cos_theta > 0.0 && !occluded(from, light.position)) {
                e += light.emission * (cos_theta / r2);
            }
            continue;
        }
        if (!scene_has(FEATURE_LIGHT(LIGHT_RECT))) {
            continue;
        }
        // A one-sided Lambertian rectangle, on a fixed grid of samples so
        // images are noise-free.
        float sum = 0.0;
        [[dont_unroll]] for (int i = 0; i < RECT_LIGHT_SAMPLES; ++i) {
            [[dont_unroll]] for (int j = 0; j < RECT_LIGHT_SAMPLES; ++j) {
                vec2 s = (vec2(i, j) + 0.5) / float(RECT_LIGHT_SAMPLES) - 0.5;
                vec3 q = light.position + s.x * light.edge_u + s.y * light.edge_v;
                vec3 w = q - p;
                float r2 = dot(w, w);
                w *= inversesqrt(r2);
                float cos_p = dot(n, w);
                float cos_l = -dot(light.normal, w);
                if (cos_p > 0.0 && cos_l > 0.0 && !occluded(from, q)) {
                    sum += cos_p * cos_l / r2;
                }
            }
        }
        e += light.emission * (sum * light.area / float(RECT_LIGHT_SAMPLES * RECT_LIGHT_SAMPLES));
    }
    return e;
}

struct PathNode {
    vec3 origin;
    uint level;   // specular events so far
    vec3 dir;
    vec3 weight;
};

bool worth_tracing(vec3 w) {
    return max(w.x, max(w.y, w.z)) > MIN_PATH_WEIGHT;
}

// A diffuse hit waiting to be shaded: the radiance it sends along the path
// is weight * (direct + gathered + ambient irradiance).
struct DiffuseHit {
    vec3 position;
    vec3 normal;    // facing the path
    vec3 weight;    // path weight * albedo / pi
};

// Radiance along a camera ray: Whitted tracing to trace depth D. At a
// dielectric both the reflected and the refracted ray are followed, weighted
// by Fresnel; at a diffuse hit, direct light plus the gathered photons.
// The walk only collects the diffuse hits; they are shaded after it, so that
// on a SIMD device the shading (shadow rays and gather, the costly part) runs
// once per diffuse hit rather than once per node walked.
vec3 trace_radiance(vec3 origin, vec3 dir) {
    PathNode stack[STACK_SIZE];
    int top = 0;
    stack[0] = PathNode(origin, 0u, dir, vec3(1.0));
    vec3 radiance = vec3(0.0);
    DiffuseHit diffuse[MAX_DIFFUSE_HITS];
    int diffuse_count = 0;
    while (top >= 0) {
        PathNode node = stack[top--];
        Hit hit = intersect_scene(node.origin, node.dir, INF);
        if (hit.material == HIT_NONE) {
            radiance += node.weight * scene.sky_radiance;
            continue;
        }
        uint kind = material_kind(hit.material);
        if (kind != MATERIAL_DIFFUSE && node.level >= TRACE_DEPTH) {
            continue;  // trace depth exhausted
        }
        if (is_material(MATERIAL_MIRROR, kind)) {
            vec3 n = facing_normal(node.dir, hit.normal);
            vec3 rw = node.weight * scene.materials[hit.material].color;
            if (worth_tracing(rw) && top + 1 < STACK_SIZE) {
                stack[++top] = PathNode(hit.position + SURFACE_EPSILON * n, node.level + 1u,
                                        reflect(node.dir, n), rw);
            }
            continue;
        }
        if (is_material(MATERIAL_DIELECTRIC, kind)) {
            Interface f = dielectric_interface(node.dir, hit);
            float reflected = f.reflectance;
            vec3 rw = node.weight * reflected;
            if (worth_tracing(rw) && top + 1 < STACK_SIZE) {
                stack[++top] = PathNode(hit.position + SURFACE_EPSILON * f.normal, node.level + 1u,
                                        reflect(node.dir, f.normal), rw);
            }
            if (reflected < 1.0) {
                // Radiance crossing into the camera's medium scales by
                // (n_camera / n_other)^2 = eta^2.
                vec3 tw = node.weight * (1.0 - reflected) * f.eta * f.eta;
                if (worth_tracing(tw) && top + 1 < STACK_SIZE) {
                    stack[++top] = PathNode(hit.position - SURFACE_EPSILON * f.normal, node.level + 1u,
                                            normalize(refract(node.dir, f.normal, f.eta)), tw);
                }
            }
            continue;
        }
        if (diffuse_count < MAX_DIFFUSE_HITS) {
            diffuse[diffuse_count++] = DiffuseHit(hit.position, facing_normal(node.dir, hit.normal),
                                                  node.weight * diffuse_albedo(hit) / PI);
        }
    }
    for (int i = 0; i < diffuse_count; ++i) {
        DiffuseHit d = diffuse[i];
        vec3 irradiance = direct_irradiance(d.position, d.normal) + gather_photons(d.position, d.normal);
        radiance += d.weight * (irradiance + scene.ambient_irradiance);
    }
    return radiance;
}

// The irradiance AOV: E (W/m^2) at the first diffuse surface along the ray,
// following refraction through dielectrics (reflection where it is total)
// and mirrors, up to the trace depth; 0 if none is reached.
vec3 trace_irradiance(vec3 origin, vec3 dir) {
    for (uint level = 0u; level <= TRACE_DEPTH; ++level) {
        Hit hit = intersect_scene(origin, dir, INF);
        if (hit.material == HIT_NONE) {
            return vec3(0.0);
        }
        uint kind = material_kind(hit.material);
        if (kind == MATERIAL_DIFFUSE) {
            vec3 n = facing_normal(dir, hit.normal);
            return direct_irradiance(hit.position, n) + gather_photons(hit.position, n);
        }
        if (is_material(MATERIAL_MIRROR, kind)) {
            vec3 n = facing_normal(dir, hit.normal);
            dir = reflect(dir, n);
            origin = hit.position + SURFACE_EPSILON * n;
            continue;
        }
        Interface f = dielectric_interface(dir, hit);
        if (f.reflectance >= 1.0) {
            dir = reflect(dir, f.normal);
            origin = hit.position + SURFACE_EPSILON * f.normal;
        } else {
            dir = normalize(refract(dir, f.normal, f.eta));
            origin = hit.position - SURFACE_EPSILON * f.normal;
        }
    }
    return vec3(0.0);
}

void main() {
    uvec2 pixel = gl_GlobalInvocationID.xy;
    if (pixel.x >= params.width || pixel.y >= params.height) {
        return;
    }
    Camera cam = scene.camera;
    vec2 ndc = (vec2(pixel) + 0.5) / vec2(params.width, params.height) * 2.0 - 1.0;
    vec3 offset = ndc.x * cam.half_width * cam.right - ndc.y * cam.half_height * cam.up;
    vec3 origin = cam.origin;
    vec3 dir = cam.forward;
    if (cam.kind == CAMERA_ORTHOGRAPHIC) {
        origin += offset;
    } else {
        dir = normalize(dir + offset);
    }
    vec3 value = OUTPUT_KIND == OUTPUT_IRRADIANCE ? trace_irradiance(origin, dir)
                                                         : trace_radiance(origin, dir);
    imageStore(radiance_image, ivec2(pixel), vec4(value, 1.0));
    gather_counts[pixel.y * params.width + pixel.x] =
        uvec4(visited_total, query_total, contributing_total, loop_limit_reached(params.loop_probe));
}
