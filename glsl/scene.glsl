// The scene as the shaders read it: its features and counts (fixed when
// the pipeline is made), the uniform block and its arrays as texels, the
// private copies of the arrays, and the hit record. Then its parts: the
// water (water.glsl), intersection (intersect.glsl), materials
// (materials.glsl).

#ifndef CAUSTICS_SCENE_GLSL
#define CAUSTICS_SCENE_GLSL

#include "common.glsl"

#extension GL_EXT_control_flow_attributes : require

// What the scene holds, fixed when the pipeline is made, so that the driver
// drops every path the scene cannot take: on a SIMD CPU device (lavapipe) a
// branch that no invocation takes still costs its whole body. The default
// (everything) is right for any scene.
layout(constant_id = SPEC_ID_SCENE_FEATURES) const uint SCENE_FEATURES = 0xffffffffu;

bool scene_has(uint feature) {
    return (SCENE_FEATURES & feature) != 0u;
}

// The scene's counts, fixed the same way, so that the loops over lights,
// primitives and waves have constant bounds: lavapipe loads a scene value
// that a loop reads once per SIMD lane on every iteration. ~0u, the default
// (right for any scene): the scene's own count.
layout(constant_id = SPEC_ID_LIGHT_COUNT) const uint LIGHT_COUNT = ~0u;
layout(constant_id = SPEC_ID_PRIMITIVE_COUNT) const uint PRIMITIVE_COUNT = ~0u;
layout(constant_id = SPEC_ID_WAVE_COUNT) const uint WAVE_COUNT = ~0u;

bool is_shape(Primitive prim, uint shape) {
    return scene_has(FEATURE_SHAPE(shape)) && prim.shape == shape;
}

// A uniform block for the scalars, read outside the hot loops: on a GPU the
// fastest loads, but on lavapipe every read is a bounds-checked load per
// SIMD lane, constant offset or not (std140 and std430 agree on Scene's
// layout, which tests/layout.rs checks).
layout(std140, binding = BINDING_SCENE) uniform SceneBuffer { Scene scene; };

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
// bytes whole.
layout(binding = BINDING_SCENE_TEXELS) uniform usamplerBuffer scene_texels;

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
    uvec4 k = texelFetch(scene_texels, int(at + 6u));
    return Light(uintBitsToFloat(a.xyz), a.w, uintBitsToFloat(b.xyz), b.w, uintBitsToFloat(c.xyz),
                 c.w, n.xyz, n.w, uintBitsToFloat(e.xyz), e.w, uintBitsToFloat(p.xyz), p.w,
                 uintBitsToFloat(k.x), uintBitsToFloat(k.y), uintBitsToFloat(k.z), k.w);
}

// What the scene's files hold: the meshes (mesh.glsl), then the sky maps
// (sky_map.glsl).
layout(binding = BINDING_ASSET_TEXELS) uniform usamplerBuffer asset_texels;

#include "sky_map.glsl"

// Cosine-weighted direction around n.
vec3 cosine_hemisphere(vec3 n, float u, float v) {
    float r = sqrt(u);
    float a = 2.0 * PI * v;
    vec3 t = normalize(abs(n.x) < 0.9 ? cross(n, vec3(1.0, 0.0, 0.0)) : cross(n, vec3(0.0, 1.0, 0.0)));
    vec3 b = cross(n, t);
    return normalize(r * cos(a) * t + r * sin(a) * b + sqrt(max(0.0, 1.0 - u)) * n);
}

// A direction of a sun's light (it travels along -toward-the-sun), uniform
// over the solid angle of its cone at u in [0, 1)^2: the axis itself for a
// directional light.
vec3 sun_ray_direction(Light light, vec2 u) {
    float cos_t = 1.0 - u.x * (1.0 - light.cone_cos);
    float sin_t = sqrt(max(0.0, 1.0 - cos_t * cos_t));
    float phi = 2.0 * PI * u.y;
    vec3 a = normalize(light.edge_u);
    vec3 b = normalize(light.edge_v);
    return normalize(cos_t * light.normal + sin_t * (cos(phi) * a + sin(phi) * b));
}

// What a ray leaving the scene along d sees: the sky colour, each sun
// whose disc it looks into (a directional light is seen by none), each
// constant sky light above the horizon and each sky map.
vec3 escaped_radiance(vec3 d) {
    vec3 l = scene.sky_radiance;
    if (scene_has(FEATURE_LIGHT(LIGHT_SUN)) || scene_has(FEATURE_LIGHT(LIGHT_SKY))) {
        [[dont_unroll]] for (uint i = 0u; i < light_count(); ++i) {
            Light light = light_at(i);
            if (light.kind == LIGHT_SUN && light.cone_solid_angle > 0.0 &&
                -dot(d, light.normal) >= light.cone_cos) {
                l += light.emission / light.cone_solid_angle;
            }
            if (light.kind == LIGHT_SKY && light.map_texel != SKY_MAP_NONE) {
                l += light.emission * sky_map_lookup(light.map_texel, d).radiance;
            } else if (light.kind == LIGHT_SKY && d.z > 0.0) {
                l += light.emission;
            }
        }
    }
    return l;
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

Plane plane_at(uint i) {
    vec4 p = scene_texel(SCENE_PLANES_TEXEL + i);
    return Plane(p.xyz, p.w);
}

Dispersion dispersion_at(uint i) {
    uint at = SCENE_DISPERSIONS_TEXEL + 2u * i;
    return Dispersion(scene_texel(at), scene_texel(at + 1u));
}

vec3 spectrum_weight_at(uint bin) {
    return scene_texel(SCENE_SPECTRUM_TEXEL + bin).xyz;
}

// Hit.material: an index into scene.materials, or one of these.
#define HIT_NONE 0xffffffffu
#define HIT_WATER 0xfffffffeu

struct Hit {
    float t;
    vec3 position;
    vec3 normal;    // geometric: outward for boxes, spheres and meshes, up for water
    vec3 shading;   // a smooth mesh's interpolated normal, on the normal's side; else the normal
    uint material;
};

// When the pipeline knows the wave count, every invocation copies the waves
// into private memory once (load_scene_arrays, which each kernel that
// includes this file calls first), and the loops over them are unrolled:
// the wave sum is then arithmetic only, where a SIMD CPU device (lavapipe)
// pays a lane-by-lane texel fetch per wave at every evaluation of phi.
// Otherwise (the default count) they are read from the scene at every
// evaluation.
const uint WAVE_SLOTS = (WAVE_COUNT == ~0u || WAVE_COUNT == 0u) ? 1u : WAVE_COUNT;
Wave local_waves[WAVE_SLOTS];
// The same for the primitives, which every ray tests.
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

#include "water.glsl"
#include "mesh.glsl"
#include "intersect.glsl"
#include "spectrum.glsl"
#include "materials.glsl"

#endif
