// Pass 2's camera walk: Whitted ray tracing from the camera to trace depth
// D. Rays that leave the scene add the sky; the diffuse hits each path tree
// ends in are collected in `diffuse` for shading.

#ifndef CAUSTICS_CAMERA_WALK_GLSL
#define CAUSTICS_CAMERA_WALK_GLSL

#include "scene.glsl"
#include "gather_stages.glsl"

// The walk follows one ray in registers and keeps only the siblings it has
// not yet followed on a stack: at a dielectric it goes on along the
// refracted ray and leaves the reflected one waiting (the order a stack of
// both children would pop them in), a third of the stack traffic. A node
// at level L leaves at most L siblings waiting, so TRACE_DEPTH slots always
// suffice.
const int STACK_SIZE = int(TRACE_DEPTH);
#define MIN_PATH_WEIGHT 1.0e-4

struct PathNode {
    vec3 origin;
    uint level;   // specular events so far
    vec3 dir;
    vec3 weight;
    bool spectral;  // weight holds the path's wavelength's (path_lambda)
};

// The wavelength (nm) of this pixel's camera path in this pass, taken by
// the branches that meet a dispersive interface (0: the scene has none).
float path_lambda = 0.0;

// The weight on from a dispersive interface: the path's wavelength's
// colour, once.
vec3 spectral_node_weight(PathNode node, Hit hit, out bool spectral) {
    spectral = node.spectral;
    if (scene_has(FEATURE_DISPERSION) && !node.spectral && dispersion_of(hit.material) != 0u) {
        spectral = true;
        return node.weight * spectral_weight(path_lambda);
    }
    return node.weight;
}

bool worth_tracing(vec3 w) {
    return max(w.x, max(w.y, w.z)) > MIN_PATH_WEIGHT;
}

// The path's diffuse hits, in the order the walk met them (the resolve sums
// them in this order, so images are bit-for-bit repeatable).
struct DiffuseHit {
    vec3 position;
    vec3 normal;
    vec3 weight;
};
// The private arrays here are indexed only by constants, each access a
// select over every slot: on lavapipe an index that differs between SIMD
// lanes (as a stack top or a count does) makes every access a loop over the
// lanes and the members.
DiffuseHit diffuse[MAX_DIFFUSE_HITS];
uint diffuse_count = 0u;
// The camera ray itself (no specular vertex before) met a diffuse surface:
// then that hit is diffuse[0] and the path's only one.
bool direct_view = false;

void add_diffuse_hit(vec3 position, vec3 normal, vec3 weight) {
    DiffuseHit hit = DiffuseHit(position, normal, weight);
    [[unroll]] for (uint k = 0u; k < MAX_DIFFUSE_HITS; ++k) {
        if (k == diffuse_count) {
            diffuse[k] = hit;
        }
    }
    diffuse_count = min(diffuse_count + 1u, MAX_DIFFUSE_HITS);
}

DiffuseHit diffuse_hit(uint i) {
    DiffuseHit hit = diffuse[0];
    [[unroll]] for (uint k = 1u; k < MAX_DIFFUSE_HITS; ++k) {
        if (k == i) {
            hit = diffuse[k];
        }
    }
    return hit;
}

// SPPM: the pixel's visible point, the hit whose path weighs most (the
// first of equals); its photons set the pixel's radius.
uint primary_hit() {
    uint best = 0u;
    float most = -1.0;
    for (uint i = 0u; i < diffuse_count; ++i) {
        vec3 w = diffuse_hit(i).weight;
        float m = max(w.x, max(w.y, w.z));
        if (m > most) {
            most = m;
            best = i;
        }
    }
    return best;
}

// Radiance paths: at a dielectric both the reflected and the refracted ray
// are followed, weighted by Fresnel; a diffuse hit ends its branch. Returns
// the sky's share.
vec3 walk_radiance(vec3 origin, vec3 dir) {
    PathNode waiting[STACK_SIZE];
    int top = -1;
    PathNode node = PathNode(origin, 0u, dir, vec3(1.0), false);
    vec3 sky = vec3(0.0);
    bool walking = true;
    while (walking) {
        Hit hit = intersect_scene(node.origin, node.dir, INF);
        bool followed = false;  // node is now one of its children
        if (hit.material == HIT_NONE) {
            sky += node.weight * escaped_radiance(node.dir);
        } else {
            uint kind = material_kind(hit.material);
            if (kind != MATERIAL_DIFFUSE && node.level >= TRACE_DEPTH) {
                // trace depth exhausted
            } else if (is_material(MATERIAL_MIRROR, kind)) {
                vec3 n = mirror_normal(node.dir, hit);
                vec3 rw = node.weight * material_at(hit.material).color;
                if (worth_tracing(rw)) {
                    node = PathNode(
                        hit.position + SURFACE_EPSILON * facing_geometric(node.dir, hit),
                        node.level + 1u, reflect(node.dir, n), rw, node.spectral);
                    followed = true;
                }
            } else if (is_material(MATERIAL_DIELECTRIC, kind)) {
                bool spectral;
                vec3 weight = spectral_node_weight(node, hit, spectral);
                Interface f = dielectric_interface(node.dir, hit, spectral ? path_lambda : 0.0);
                float reflected = f.reflectance;
                PathNode r = PathNode(hit.position + SURFACE_EPSILON * f.geometric, node.level + 1u,
                                      reflect(node.dir, f.normal), weight * reflected, spectral);
                bool follow_r = worth_tracing(r.weight);
                // Radiance crossing into the camera's medium scales by
                // (n_camera / n_other)^2 = eta^2.
                vec3 tw = weight * (1.0 - reflected) * f.eta * f.eta;
                if (reflected < 1.0 && worth_tracing(tw)) {
                    if (follow_r && top + 1 < STACK_SIZE) {
                        ++top;
                        [[unroll]] for (int k = 0; k < STACK_SIZE; ++k) {
                            if (k == top) {
                                waiting[k] = r;
                            }
                        }
                    }
                    node = PathNode(hit.position - SURFACE_EPSILON * f.geometric, node.level + 1u,
                                    normalize(refract(node.dir, f.normal, f.eta)), tw, spectral);
                    followed = true;
                } else if (follow_r) {
                    node = r;
                    followed = true;
                }
            } else {
                add_diffuse_hit(hit.position, diffuse_normal(node.dir, hit),
                                node.weight * diffuse_albedo(hit) / PI);
                direct_view = direct_view || node.level == 0u;
            }
        }
        if (!followed) {
            if (top >= 0) {
                [[unroll]] for (int k = 0; k < STACK_SIZE; ++k) {
                    if (k == top) {
                        node = waiting[k];
                    }
                }
                --top;
            } else {
                walking = false;
            }
        }
    }
    return sky;
}

// The irradiance AOV: the first diffuse surface along the ray, following
// refraction through dielectrics (reflection where it is total) and mirrors,
// up to the trace depth; none if it is not reached.
void walk_irradiance(vec3 origin, vec3 dir) {
    vec3 weight = vec3(1.0);
    float lambda = 0.0;
    for (uint level = 0u; level <= TRACE_DEPTH; ++level) {
        Hit hit = intersect_scene(origin, dir, INF);
        if (hit.material == HIT_NONE) {
            return;
        }
        uint kind = material_kind(hit.material);
        if (kind == MATERIAL_DIFFUSE) {
            add_diffuse_hit(hit.position, diffuse_normal(dir, hit), weight);
            direct_view = level == 0u;
            return;
        }
        if (is_material(MATERIAL_MIRROR, kind)) {
            origin = hit.position + SURFACE_EPSILON * facing_geometric(dir, hit);
            dir = reflect(dir, mirror_normal(dir, hit));
            continue;
        }
        if (picks_wavelength(hit, lambda)) {
            lambda = path_lambda;
            weight *= spectral_weight(lambda);
        }
        Interface f = dielectric_interface(dir, hit, lambda);
        if (f.reflectance >= 1.0) {
            dir = reflect(dir, f.normal);
            origin = hit.position + SURFACE_EPSILON * f.geometric;
        } else {
            dir = normalize(refract(dir, f.normal, f.eta));
            origin = hit.position - SURFACE_EPSILON * f.geometric;
        }
    }
}

// Where in the pixel this pass's camera ray goes through: the centre in
// pass 0 (a one-pass render is today's frame), then the pixel's own
// Owen-scrambled Sobol sequence over the passes, so the average over passes
// is the pixel's box-filtered value and its edges are anti-aliased.
vec2 pixel_sample(uvec2 pixel) {
    if (params.pass_index == 0u) {
        return vec2(0.5);
    }
    return sobol_2d(params.pass_index - 1u, rng_init(params.seed, pixel.y * params.width + pixel.x));
}

// The pixel's wavelength number in this pass: its own scrambled Sobol
// sequence over the passes (so the passes stratify the spectrum), apart
// from the one its camera point takes.
float path_wavelength_sample(uvec2 pixel) {
    uint seed = rng_init(params.seed ^ WAVELENGTH_SALT, pixel.y * params.width + pixel.x);
    return sobol_2d(params.pass_index, seed).x;
}

// The camera path through a pixel: fills `diffuse` and returns the sky's
// share of its radiance (0 for the irradiance output).
vec3 walk_camera_path(uvec2 pixel) {
    Camera cam = scene.camera;
    vec2 ndc = (vec2(pixel) + pixel_sample(pixel)) / vec2(params.width, params.height) * 2.0 - 1.0;
    vec3 offset = ndc.x * cam.half_width * cam.right - ndc.y * cam.half_height * cam.up;
    vec3 origin = cam.origin;
    vec3 dir = cam.forward;
    if (cam.kind == CAMERA_ORTHOGRAPHIC) {
        origin += offset;
    } else {
        dir = normalize(dir + offset);
    }
    if (scene_has(FEATURE_DISPERSION)) {
        path_lambda = sample_wavelength(path_wavelength_sample(pixel));
    }
    if (OUTPUT_KIND == OUTPUT_IRRADIANCE) {
        walk_irradiance(origin, dir);
        return vec3(0.0);
    }
    return walk_radiance(origin, dir);
}

// Light tracing's target in this pixel this pass (glsl/splat.comp), after
// the walk: its first hit if the camera ray met a diffuse surface first,
// with the surface area the pixel sees there. A pinhole pixel of extent a
// (at unit distance) spans the solid angle a cos^3(theta) around a ray
// theta off the axis, so at distance d it sees a cos^3(theta) d^2 / cos(s)
// of a surface tilted by s to the ray; an orthographic pixel a / cos(s).
SplatTarget splat_target() {
    SplatTarget t = SplatTarget(vec3(0.0), 0u, vec3(0.0), 0.0, vec3(0.0), 0u);
    if (!direct_view) {
        return t;
    }
    DiffuseHit d = diffuse[0];
    Camera cam = scene.camera;
    float extent = 4.0 * cam.half_width * cam.half_height / float(params.width * params.height);
    float footprint;
    if (cam.kind == CAMERA_ORTHOGRAPHIC) {
        footprint = extent / max(abs(dot(d.normal, cam.forward)), 1.0e-3);
    } else {
        vec3 v = d.position - cam.origin;
        float d2 = dot(v, v);
        vec3 dir = v * inversesqrt(d2);
        float c = dot(dir, cam.forward);
        footprint = extent * c * c * c * d2 / max(abs(dot(d.normal, dir)), 1.0e-3);
    }
    vec3 weight = OUTPUT_KIND == OUTPUT_IRRADIANCE ? vec3(1.0) : d.weight;
    return SplatTarget(d.position, 1u, d.normal, footprint, weight, 0u);
}

#endif
