#version 460
// Pass 1: one photon per invocation, traced from a light through mirrors and
// dielectrics (the water, glass) to its first diffuse hit. Caustic photons
// (at least one specular event before the diffuse hit) are stored;
// everything else leaves a sentinel.

#include "scene.glsl"

layout(local_size_x = WORKGROUP_SIDE, local_size_y = WORKGROUP_SIDE) in;

// PHOTON_TEXELS a photon (photon_texel).
layout(std430, binding = BINDING_OWN + 0) writeonly buffer PhotonMap { uvec4 photon_words[]; };
// [stored, escaped, direct, exhausted, invocations cut short by the loop
// limit]
layout(std430, binding = BINDING_OWN + 1) buffer PhotonCounters { uint counters[5]; };
// Aimed emission: the marked cells of every light's projection map.
layout(std430, binding = BINDING_OWN + 2) readonly buffer EmitCells { uint emit_cells[]; };

layout(push_constant) uniform Push { PhotonPassParams params; };

vec3 uniform_sphere(float u, float v) {
    float z = 1.0 - 2.0 * u;
    float r = sqrt(max(0.0, 1.0 - z * z));
    float a = 2.0 * PI * v;
    return vec3(r * cos(a), r * sin(a), z);
}


// Aimed emission: a direction uniform over the light's marked cells. u.x
// picks the cell and its fraction within the cell's share places the
// direction in z, u.y in phi: the cell's photons keep the 2-D net's
// stratification (a random z would leave only phi stratified, and a
// gather disc's count as noisy as independent photons').
vec3 aimed_direction(Light light, vec2 u) {
    float t = u.x * float(light.emit_cell_count);
    uint k = min(uint(t), light.emit_cell_count - 1u);
    float within = min(t - float(k), 0.99999994);
    uint cell = emit_cells[light.emit_cell_offset + k];
    uint iz = cell / EMIT_PHI_CELLS;
    uint iphi = cell % EMIT_PHI_CELLS;
    float z = 1.0 - 2.0 * (float(iz) + within) / float(EMIT_Z_CELLS);
    float phi = 2.0 * PI * (float(iphi) + u.y) / float(EMIT_PHI_CELLS);
    float r = sqrt(max(0.0, 1.0 - z * z));
    return vec3(r * cos(phi), r * sin(phi), z);
}

// The two numbers in [0, 1)^2 that pick the direction of photon `index`
// from light `j` (stream 0) or a rect or sky light's point of emission
// (stream 1), keyed by the pass's seed, the light and the stream, so each
// light is stratified over its own photons whatever their count, and passes
// are independent. Directions come in the order of their first number
// (ordered_sobol_2d), so neighbouring invocations trace neighbouring rays;
// points come from the index-shuffled sequence, so that a photon's point
// and direction are not tied. `emission_pair` in src/reference/photon.rs.
vec2 emission_pair(Light light, uint j, uint index, uint stream) {
    uint seed = rng_init(params.seed ^ EMISSION_SALT, 2u * j + stream);
    uint slot = index - light.photon_begin;
    return stream == 0u ? ordered_sobol_2d(slot, light.photon_end - light.photon_begin, seed)
                        : sobol_2d(slot, seed);
}

void finish(uint index, uint flags, vec3 position, vec3 direction, vec3 power) {
    bool stored = flags == PHOTON_STORED;
    Photon p;
    p.position = stored ? position : vec3(SENTINEL_COORD);
    p.flags = flags;
    p.power = stored ? power : vec3(0.0);
    p.direction = encode_direction(direction);
    photon_words[PHOTON_TEXELS * index] = photon_texel(p, 0u);
    photon_words[PHOTON_TEXELS * index + 1u] = photon_texel(p, 1u);
    atomicAdd(counters[flags], 1u);
    if (loop_limit_reached(params.loop_probe) != 0u) {
        atomicAdd(counters[4], 1u);
    }
}

// The light that emits photon `index`: each owns a contiguous range of the
// map, sized by its share of the total power.
uint light_of(uint index) {
    uint j = 0u;
    [[dont_unroll]] while (j + 1u < light_count() && index >= light_at(j).photon_end) {
        ++j;
    }
    return j;
}

// How a photon's path ended: its fate and what the map keeps of it.
struct PhotonEnd {
    uint flags;
    vec3 position;
    vec3 direction;
    vec3 power;
};

// Photon `index` from its light to its end.
PhotonEnd trace_photon(uint index) {
    uint rng = rng_init(params.seed, index);

    uint j = light_of(index);
    Light light = light_at(j);
    vec3 origin;
    vec3 dir;
    vec3 power = light.photon_power;
    bool aimed = scene_has(FEATURE_AIMED) && light.emit_cell_count > 0u;
    if (scene_has(FEATURE_LIGHT(LIGHT_RECT)) && light.kind == LIGHT_RECT) {
        vec2 at = emission_pair(light, j, index, 1u);
        origin = light.position + (at.x - 0.5) * light.edge_u + (at.y - 0.5) * light.edge_v;
        vec2 u = emission_pair(light, j, index, 0u);
        if (aimed) {
            dir = aimed_direction(light, u);
            float cos_theta = dot(dir, light.normal);
            if (cos_theta <= 0.0) {
                return PhotonEnd(PHOTON_ESCAPED, origin, dir, power);  // behind a one-sided light
            }
            power *= cos_theta;
        } else {
            dir = cosine_hemisphere(light.normal, u.x, u.y);
        }
    } else if (scene_has(FEATURE_LIGHT(LIGHT_SKY)) && light.kind == LIGHT_SKY) {
        // A direction above the horizon, uniform by solid angle (pdf
        // 1 / 2pi), through a point of the ball's cross-section across it,
        // upstream; every photon carries L times that area times 2pi / N.
        // A map's sky draws the direction from the map instead.
        vec2 u = emission_pair(light, j, index, 0u);
        vec3 toward;
        if (light.map_texel != SKY_MAP_NONE) {
            // A map's direction by its luminance: the photon carries L / pdf
            // of it times the area over N (photon_power: the area over N).
            SkySample s = sky_map_sample(light.map_texel, u);
            toward = s.direction;
            if (s.pdf <= 0.0) {
                return PhotonEnd(PHOTON_ESCAPED, light.position, -toward, vec3(0.0));  // a pole
            }
            power *= s.radiance / s.pdf;
        } else {
            float sin_t = sqrt(max(0.0, 1.0 - u.x * u.x));
            float phi = 2.0 * PI * u.y;
            toward = vec3(sin_t * cos(phi), sin_t * sin(phi), u.x);
        }
        vec2 at = emission_pair(light, j, index, 1u);
        float r = sqrt(at.x) * light.ball_radius;
        float a = 2.0 * PI * at.y;
        vec3 t = normalize(abs(toward.x) < 0.9 ? cross(toward, vec3(1.0, 0.0, 0.0))
                                              : cross(toward, vec3(0.0, 1.0, 0.0)));
        vec3 b = cross(toward, t);
        origin = light.position + 2.0 * light.ball_radius * toward + r * (cos(a) * t + sin(a) * b);
        dir = -toward;
    } else if (scene_has(FEATURE_LIGHT(LIGHT_SUN)) && light.kind == LIGHT_SUN) {
        // A point of the disc upstream (uniform by area), a direction of
        // the cone; every photon carries the same irradiance times area.
        vec2 at = emission_pair(light, j, index, 1u);
        float r = sqrt(at.x);
        float phi = 2.0 * PI * at.y;
        origin = light.position + r * (cos(phi) * light.edge_u + sin(phi) * light.edge_v);
        dir = sun_ray_direction(light, emission_pair(light, j, index, 0u));
    } else {
        origin = light.position;
        vec2 u = emission_pair(light, j, index, 0u);
        dir = aimed ? aimed_direction(light, u) : uniform_sphere(u.x, u.y);
    }

    bool specular = false;
    float lambda = 0.0;  // nm, once the photon meets a dispersive interface
    for (uint bounce = 0u; bounce < params.max_bounces; ++bounce) {
        Hit hit = intersect_scene(origin, dir, INF);
        if (hit.material == HIT_NONE) {
            return PhotonEnd(PHOTON_ESCAPED, origin, dir, power);
        }
        uint kind = material_kind(hit.material);
        if (is_material(MATERIAL_DIELECTRIC, kind)) {
            if (picks_wavelength(hit, lambda)) {
                lambda = sample_wavelength(rng_next(rng));
                power *= spectral_weight(lambda);
            }
            Interface f = dielectric_interface(dir, hit, lambda);
            // Russian roulette on the Fresnel reflectance keeps the photon's
            // power: the expected flux splits as R : 1 - R.
            if (rng_next(rng) < f.reflectance) {
                dir = reflect(dir, f.normal);
                origin = hit.position + SURFACE_EPSILON * f.geometric;
            } else {
                dir = normalize(refract(dir, f.normal, f.eta));
                origin = hit.position - SURFACE_EPSILON * f.geometric;
            }
            specular = true;
            continue;
        }
        if (is_material(MATERIAL_MIRROR, kind)) {
            power *= material_at(hit.material).color;
            origin = hit.position + SURFACE_EPSILON * facing_geometric(dir, hit);
            dir = reflect(dir, mirror_normal(dir, hit));
            specular = true;
            continue;
        }
        // Diffuse: a caustic photon is stored; direct light is pass 2's job
        // unless the map is asked to hold it too.
        bool store = specular || params.store_direct != 0u;
        return PhotonEnd(store ? PHOTON_STORED : PHOTON_DIRECT, hit.position, dir, power);
    }
    return PhotonEnd(PHOTON_EXHAUSTED, origin, dir, power);
}

void main() {
    load_scene_arrays();
    uvec2 id = gl_GlobalInvocationID.xy;
    uint side = params.map_side;
    if (id.x >= side || id.y >= side) {
        return;
    }
    uint index = id.y * side + id.x;
    // One call site of finish: on a SIMD device each is its own copy.
    PhotonEnd end = trace_photon(index);
    finish(index, end.flags, end.position, end.direction, end.power);
}
