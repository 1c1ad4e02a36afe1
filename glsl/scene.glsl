// Scene intersection and materials: the scene's primitives (rects, planes,
// boxes, spheres) and the water surface, the zero level of
// phi(x, y, z) = z - h(x, y) over the water's extent.

#ifndef CAUSTICS_SCENE_GLSL
#define CAUSTICS_SCENE_GLSL

#include "common.glsl"

#extension GL_EXT_control_flow_attributes : require

// What the scene holds, fixed when the pipeline is made, so that the driver
// drops every path the scene cannot take: on a SIMD CPU device (lavapipe) a
// branch that no invocation takes still costs its whole body. The default
// (everything) is right for any scene.
layout(constant_id = 0) const uint SCENE_FEATURES = 0xffffffffu;

bool scene_has(uint feature) {
    return (SCENE_FEATURES & feature) != 0u;
}

// The scene's counts, fixed the same way, so that the loops over lights,
// primitives and waves have constant bounds: lavapipe loads a scene value
// that a loop reads once per SIMD lane on every iteration. ~0u, the default
// (right for any scene): the scene's own count.
layout(constant_id = 6) const uint LIGHT_COUNT = ~0u;
layout(constant_id = 7) const uint PRIMITIVE_COUNT = ~0u;
layout(constant_id = 8) const uint WAVE_COUNT = ~0u;

bool is_shape(Primitive prim, uint shape) {
    return scene_has(FEATURE_SHAPE(shape)) && prim.shape == shape;
}

// A uniform block for the scalars, read outside the hot loops: on a GPU the
// fastest loads, but on lavapipe every read is a bounds-checked load per
// SIMD lane, constant offset or not (std140 and std430 agree on Scene's
// layout, which tests/layout.rs checks).
layout(std140, binding = 0) uniform SceneBuffer { Scene scene; };

uint light_count() {
    return LIGHT_COUNT != ~0u ? LIGHT_COUNT : scene.light_count;
}

uint primitive_count() {
    return PRIMITIVE_COUNT != ~0u ? PRIMITIVE_COUNT : scene.primitive_count;
}

uint wave_count() {
    return WAVE_COUNT != ~0u ? WAVE_COUNT : scene.wave_count;
}

// The same buffer as texels, for the arrays: on lavapipe an index that is
// not a constant (a loop's counter, a hit's material) is a different value
// in every SIMD lane as far as the compiler knows, so `scene.waves[i]`
// would be a load per lane and member; a texel fetch loads each lane's 16
// bytes whole. Each kernel that includes this file names the binding.
layout(binding = SCENE_TEXELS_BINDING) uniform usamplerBuffer scene_texels;

vec4 scene_texel(uint at) {
    return uintBitsToFloat(texelFetch(scene_texels, int(at)));
}

Light light_at(uint l) {
    uint at = SCENE_LIGHTS_TEXEL + LIGHT_TEXELS * l;
    uvec4 a = texelFetch(scene_texels, int(at));
    uvec4 b = texelFetch(scene_texels, int(at + 1u));
    uvec4 c = texelFetch(scene_texels, int(at + 2u));
    vec4 n = scene_texel(at + 3u);
    uvec4 e = texelFetch(scene_texels, int(at + 4u));
    uvec4 p = texelFetch(scene_texels, int(at + 5u));
    return Light(uintBitsToFloat(a.xyz), a.w, uintBitsToFloat(b.xyz), b.w, uintBitsToFloat(c.xyz),
                 c.w, n.xyz, n.w, uintBitsToFloat(e.xyz), e.w, uintBitsToFloat(p.xyz), p.w);
}

Material material_at(uint m) {
    uint at = SCENE_MATERIALS_TEXEL + MATERIAL_TEXELS * m;
    uvec4 a = texelFetch(scene_texels, int(at));
    vec4 b = scene_texel(at + 1u);
    vec4 c = scene_texel(at + 2u);
    uvec4 d = texelFetch(scene_texels, int(at + 3u));
    return Material(uintBitsToFloat(a.xyz), a.w, b.xyz, b.w, c.xyz, c.w, uintBitsToFloat(d.x),
                    d.y, d.z, d.w);
}

Wave wave_at(uint i) {
    vec4 w = scene_texel(SCENE_WAVES_TEXEL + i);
    return Wave(w.x, w.y, w.z, w.w);
}

Primitive primitive_at(uint i) {
    int at = int(SCENE_PRIMITIVES_TEXEL + PRIMITIVE_TEXELS * i);
    uvec4 a = texelFetch(scene_texels, at);
    uvec4 b = texelFetch(scene_texels, at + 1);
    uvec4 c = texelFetch(scene_texels, at + 2);
    uvec4 n = texelFetch(scene_texels, at + 3);
    return Primitive(uintBitsToFloat(a.xyz), a.w, uintBitsToFloat(b.xyz), b.w,
                     uintBitsToFloat(c.xyz), uintBitsToFloat(c.w), uintBitsToFloat(n.xyz), n.w);
}

// Hit.material: an index into scene.materials, or one of these.
#define HIT_NONE 0xffffffffu
#define HIT_WATER 0xfffffffeu

struct Hit {
    float t;
    vec3 position;
    vec3 normal;    // geometric: outward for boxes and spheres, up for water
    uint material;
};

// When the pipeline knows the wave count, every invocation copies the waves
// into private memory once (load_scene_arrays, which each kernel that
// includes this file calls first), and the loops over them are unrolled:
// the wave sum is then arithmetic only, where a texel fetch per wave and
// evaluation of phi cost the camera walk about a tenth on lavapipe.
// Otherwise (the default count) they are read from the scene at every
// evaluation.
const uint WAVE_SLOTS = (WAVE_COUNT == ~0u || WAVE_COUNT == 0u) ? 1u : WAVE_COUNT;
Wave local_waves[WAVE_SLOTS];
// The same for the primitives (each ray's tests: another 8 % of the walk).
const uint PRIMITIVE_SLOTS =
    (PRIMITIVE_COUNT == ~0u || PRIMITIVE_COUNT == 0u) ? 1u : PRIMITIVE_COUNT;
Primitive local_primitives[PRIMITIVE_SLOTS];

void load_scene_arrays() {
    if (WAVE_COUNT != ~0u) {
        [[unroll]] for (uint i = 0u; i < WAVE_COUNT; ++i) {
            local_waves[i] = wave_at(i);
        }
    }
    if (PRIMITIVE_COUNT != ~0u) {
        [[unroll]] for (uint i = 0u; i < PRIMITIVE_COUNT; ++i) {
            local_primitives[i] = primitive_at(i);
        }
    }
}

Primitive primitive(uint i) {
    if (PRIMITIVE_COUNT != ~0u) {
        return local_primitives[i];
    }
    return primitive_at(i);
}

Wave wave(uint i) {
    if (WAVE_COUNT != ~0u) {
        return local_waves[i];
    }
    return wave_at(i);
}

float water_height(vec2 p) {
    float h = scene.water_rest_height;
    [[unroll]] for (uint i = 0u; i < wave_count(); ++i) {
        Wave w = wave(i);
        h += w.amplitude * sin(w.kx * p.x + w.ky * p.y + w.phase);
    }
    return h;
}

vec2 water_gradient(vec2 p) {
    vec2 g = vec2(0.0);
    [[unroll]] for (uint i = 0u; i < wave_count(); ++i) {
        Wave w = wave(i);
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

// The part [t0, t1] of the ray that lies in the slab that can hold the
// water surface (the extent in x, y, rest height +- the amplitudes).
vec2 water_span(vec3 o, vec3 d, float t_max) {
    float reach = scene.water_amplitude_sum + 1.0e-4;
    vec3 lo = vec3(scene.water_min, scene.water_rest_height - reach);
    vec3 hi = vec3(scene.water_max, scene.water_rest_height + reach);
    vec2 span = box_interval(o, d, lo, hi);
    return vec2(max(span.x, 0.0), min(span.y, t_max));
}

// The water along the ray's part `span` in the water's slab: whether phi
// changes sign there and, unless `any_crossing` (a shadow ray, which asks
// only that), the first root.
//
// The first stretch where phi changes sign is found by marching: a ray
// steeper than the surface can slope crosses it at most once in the slab
// (phi' = d.z - grad h . d.xy keeps the sign of d.z), so its first step goes
// straight to the slab's far side. So does the first step of a shadow ray:
// opposite signs at the two ends settle it. Any other ray is marched: the
// step |phi|/L never jumps over a root because phi is L-Lipschitz along the
// ray with L = |d.z| + slope_bound * |d.xy|. The root is then refined by the
// Illinois variant of regula falsi (superlinear, keeps the bracket) until
// |phi| < ROOT_TOLERANCE, at most REFINE_STEPS times.
//
// One loop with one evaluation of phi an iteration serves the start, the
// march and the refinement: on a SIMD device each call site of phi is its
// own copy of the wave sum, and lanes that are marching and lanes that are
// refining share every iteration instead of waiting for each other.
bool water_root(vec3 o, vec3 d, vec2 span, bool any_crossing, out float t_root) {
    const int START = 0, MARCH = 1, REFINE = 2;
    t_root = 0.0;
    float t_end = span.y;
    float slope = scene.water_slope_bound * length(d.xy);
    bool monotonic = abs(d.z) > slope;
    float lipschitz = abs(d.z) + slope;
    bool to_end = monotonic || any_crossing;
    int phase = START;
    int side = 0;   // the Illinois method's last retained end
    float t0 = span.x, f0 = 0.0, t1 = 0.0, f1 = 0.0;
    [[dont_unroll]] for (int i = 0; i < 1 + MARCH_STEPS + REFINE_STEPS; ++i) {
        float t = phase == START ? t0
                : phase == MARCH ? (to_end ? t_end : min(t0 + max(abs(f0) / lipschitz, MARCH_MIN_STEP), t_end))
                                 : (t0 * f1 - t1 * f0) / (f1 - f0);
        float f = phi(o + t * d);
        if (phase == START) {
            if (monotonic && (f > 0.0) == (d.z > 0.0)) {
                return false;  // phi only moves away from zero (a ray leaving the surface)
            }
            f0 = f;
            phase = MARCH;
        } else if (phase == MARCH) {
            if ((f0 > 0.0) != (f > 0.0)) {
                if (any_crossing) {
                    return true;
                }
                t1 = t;
                f1 = f;
                phase = REFINE;
                side = 0;
                i = MARCH_STEPS;  // REFINE_STEPS evaluations left
            } else if (monotonic || (t >= t_end && !to_end) || i == MARCH_STEPS) {
                return false;
            } else {
                if (!to_end) {
                    t0 = t;
                    f0 = f;
                }
                to_end = false;  // the ends agree: march from the start
            }
        } else {
            t_root = t;
            if (abs(f) < ROOT_TOLERANCE) {
                return true;
            }
            if ((f > 0.0) == (f1 > 0.0)) {
                t1 = t;
                f1 = f;
                if (side == -1) {
                    f0 *= 0.5;
                }
                side = -1;
            } else {
                t0 = t;
                f0 = f;
                if (side == 1) {
                    f1 *= 0.5;
                }
                side = 1;
            }
        }
    }
    return phase == REFINE;
}

bool has_water() {
    return scene_has(FEATURE_WATER) && scene.has_water != 0u;
}

// The water along a ray: the first root of phi in (0, t_max).
bool intersect_water(vec3 o, vec3 d, float t_max, out float t_hit) {
    t_hit = t_max;
    if (!has_water()) {
        return false;
    }
    vec2 span = water_span(o, d, t_max);
    if (span.x >= span.y || !water_root(o, d, span, false, t_hit)) {
        t_hit = t_max;
        return false;
    }
    return t_hit > 0.0;
}

// The nearest t in (0, t_best) where the ray meets the primitive, with the
// geometric normal there; false if none.
bool intersect_primitive(Primitive prim, vec3 o, vec3 d, float t_best, out float t, out vec3 n) {
    t = t_best;
    n = vec3(0.0, 0.0, 1.0);
    if (is_shape(prim, SHAPE_RECT) || is_shape(prim, SHAPE_PLANE)) {
        float denom = dot(d, prim.n);
        if (abs(denom) < 1.0e-12) {
            return false;
        }
        float th = dot(prim.a - o, prim.n) / denom;
        if (th <= 0.0 || th >= t_best) {
            return false;
        }
        if (is_shape(prim, SHAPE_RECT)) {
            vec3 q = o + th * d - prim.a;
            float u = dot(q, prim.b);
            float v = dot(q, prim.c);
            if (abs(u) > 0.5 || abs(v) > 0.5) {
                return false;
            }
        }
        t = th;
        n = prim.n;
        return true;
    }
    if (is_shape(prim, SHAPE_BOX)) {
        vec2 span = box_interval(o, d, prim.a, prim.b);
        if (span.x > span.y) {
            return false;
        }
        float th = span.x > 0.0 ? span.x : span.y;
        if (th <= 0.0 || th >= t_best) {
            return false;
        }
        // The face hit: the axis where the point sits on the box's boundary.
        vec3 p = o + th * d;
        vec3 centre = 0.5 * (prim.a + prim.b);
        vec3 half_size = 0.5 * (prim.b - prim.a);
        vec3 rel = (p - centre) / half_size;
        vec3 a = abs(rel);
        int axis = a.x >= a.y && a.x >= a.z ? 0 : (a.y >= a.z ? 1 : 2);
        t = th;
        n = vec3(0.0);
        n[axis] = rel[axis] >= 0.0 ? 1.0 : -1.0;
        return true;
    }
    if (!is_shape(prim, SHAPE_SPHERE)) {
        return false;
    }
    vec3 oc = o - prim.a;
    float b = dot(oc, d);
    float c = dot(oc, oc) - prim.radius * prim.radius;
    float disc = b * b - c;
    if (disc < 0.0) {
        return false;
    }
    float s = sqrt(disc);
    float th = -b - s > 0.0 ? -b - s : -b + s;
    if (th <= 0.0 || th >= t_best) {
        return false;
    }
    t = th;
    n = (o + th * d - prim.a) / prim.radius;
    return true;
}

Hit intersect_scene(vec3 o, vec3 d, float t_max) {
    Hit hit;
    hit.t = t_max;
    hit.material = HIT_NONE;
    hit.position = vec3(0.0);
    hit.normal = vec3(0.0, 0.0, 1.0);
    [[unroll]] for (uint i = 0u; i < primitive_count(); ++i) {
        Primitive prim = primitive(i);
        float t;
        vec3 n;
        if (intersect_primitive(prim, o, d, hit.t, t, n)) {
            hit.t = t;
            hit.normal = n;
            hit.material = prim.material;
        }
    }
    float t_water;
    if (intersect_water(o, d, hit.t, t_water)) {
        hit.t = t_water;
        hit.material = HIT_WATER;
    }
    if (hit.material != HIT_NONE) {
        hit.position = o + hit.t * d;
        if (scene_has(FEATURE_WATER) && hit.material == HIT_WATER) {
            hit.normal = water_normal(hit.position.xy);
        }
    }
    return hit;
}

// Whether the water blocks the segment [0, t_max] of the ray: whether phi
// changes sign along it. It needs no phi at all when the segment crosses the
// slab from its bottom to its top face (phi <= 0 below the slab, >= 0 above
// it).
bool water_occludes(vec3 o, vec3 d, float t_max) {
    if (!has_water()) {
        return false;
    }
    vec2 span = water_span(o, d, t_max);
    if (span.x >= span.y) {
        return false;
    }
    // Halfway between the surface's bounds and the slab's faces (1e-4 out),
    // so rounding of the entry and exit points cannot matter.
    float reach = scene.water_amplitude_sum + 0.5e-4;
    float z0 = o.z + span.x * d.z;
    float z1 = o.z + span.y * d.z;
    float bottom = scene.water_rest_height - reach;
    float top = scene.water_rest_height + reach;
    if (min(z0, z1) <= bottom && max(z0, z1) >= top) {
        return true;
    }
    float t_root;
    return water_root(o, d, span, true, t_root);
}

// Whether anything lies on the segment from `from` to `to` (a shadow ray).
bool occluded(vec3 from, vec3 to) {
    vec3 d = to - from;
    float dist = length(d);
    d /= dist;
    float t_max = dist * (1.0 - 1.0e-4);
    if (water_occludes(from, d, t_max)) {
        return true;
    }
    [[unroll]] for (uint i = 0u; i < primitive_count(); ++i) {
        float t;
        vec3 n;
        if (intersect_primitive(primitive(i), from, d, t_max, t, n)) {
            return true;
        }
    }
    return false;
}

uint material_kind(uint material) {
    return material == HIT_WATER ? MATERIAL_DIELECTRIC : material_at(material).kind;
}

// Whether a hit's material is of `kind` (never, if the scene has none).
bool is_material(uint kind, uint hit_kind) {
    return scene_has(FEATURE_MATERIAL(kind)) && hit_kind == kind;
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

// A dielectric interface (the water, or a glass surface in air) as seen by a
// ray travelling along d.
struct Interface {
    vec3 normal;     // facing the incoming ray
    float eta;       // n_incident / n_transmitted
    float cos_i;
    float reflectance;
};

Interface dielectric_interface(vec3 d, Hit hit) {
    float ior = hit.material == HIT_WATER ? scene.water_ior : material_at(hit.material).ior;
    Interface f;
    bool entering = dot(d, hit.normal) < 0.0;
    f.normal = entering ? hit.normal : -hit.normal;
    f.eta = entering ? 1.0 / ior : ior;
    f.cos_i = clamp(-dot(d, f.normal), 0.0, 1.0);
    f.reflectance = fresnel_dielectric(f.cos_i, f.eta);
    return f;
}

// The normal on the side the ray came from.
vec3 facing_normal(vec3 d, vec3 n) {
    return dot(d, n) < 0.0 ? n : -n;
}

vec3 diffuse_albedo(Hit hit) {
    Material m = material_at(hit.material);
    if (!scene_has(FEATURE_TILES) || m.tile_size <= 0.0) {
        return m.color;
    }
    // Tiles with grout lines on the two axes across the normal, so
    // refraction shows as bent lines.
    vec3 a = abs(hit.normal);
    vec2 q = a.z >= a.x && a.z >= a.y ? hit.position.xy
                                      : (a.x >= a.y ? hit.position.yz : hit.position.xz);
    vec2 cell = q / m.tile_size;
    vec2 f = fract(cell);
    float edge = m.grout_width / m.tile_size;
    if (any(lessThan(f, vec2(edge * 0.5))) || any(greaterThan(f, vec2(1.0 - edge * 0.5)))) {
        return m.grout_color;
    }
    ivec2 c = ivec2(floor(cell));
    return ((c.x + c.y) & 1) == 0 ? m.color : m.tile_color;
}

#endif
