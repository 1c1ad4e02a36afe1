// What a diffuse hit of a camera path sends along it: direct light by shadow
// rays to the lights (anything specular blocks them: light through the
// water or off a mirror arrives as photons), plus the photon estimate and
// the ambient light, times the path's weight.

#ifndef CAUSTICS_SHADING_GLSL
#define CAUSTICS_SHADING_GLSL

#include "scene.glsl"
#include "gather_stages.glsl"


// The random numbers of a shading point's shadow rays: keyed by the point
// itself, so the fused and the staged pass 2 draw the same ones.
uint shading_rng(vec3 p) {
    uvec3 b = floatBitsToUint(p);
    return rng_init(params.pass_seed, b.x ^ pcg_hash(b.y ^ pcg_hash(b.z)));
}

// A sky map's irradiance at `from` (normal n) by multiple importance
// sampling: the even columns of the grid's cells draw directions from the
// map, the odd ones cosine-weighted, each strategy's cells a grid of its
// own over the whole unit square (their centres in pass 0, random points
// later); each sample that reaches the sky adds L cos / (n p_map + n p_cos),
// the balance heuristic's weight, n samples each.
vec3 sky_map_irradiance(uint map, vec3 from, vec3 n, float reach, bool jitter, inout uint rng) {
    const int columns = RECT_LIGHT_SAMPLES / 2;
    const float each = float(RECT_LIGHT_SAMPLES * columns);
    vec3 e = vec3(0.0);
    [[dont_unroll]] for (int i = 0; i < RECT_LIGHT_SAMPLES; ++i) {
        [[dont_unroll]] for (int j = 0; j < RECT_LIGHT_SAMPLES; ++j) {
            vec2 u = vec2(0.5);
            if (jitter) {
                u = vec2(rng_next(rng), rng_next(rng));
            }
            vec2 s = (vec2(j / 2, i) + u) / vec2(columns, RECT_LIGHT_SAMPLES);
            SkySample sky;
            if ((j & 1) == 0) {
                sky = sky_map_sample(map, s);
            } else {
                sky = sky_map_lookup(map, cosine_hemisphere(n, s.x, s.y));
            }
            float cos_theta = dot(n, sky.direction);
            float weight = each * (sky.pdf + max(cos_theta, 0.0) / PI);
            if (cos_theta > 0.0 && weight > 0.0 && !occluded(from, from + reach * sky.direction)) {
                e += sky.radiance * (cos_theta / weight);
            }
        }
    }
    return e;
}

// Direct irradiance from the lights (W/m^2 per channel).
vec3 direct_irradiance(vec3 p, vec3 n) {
    vec3 e = vec3(0.0);
    vec3 from = p + SURFACE_EPSILON * n;
    uint rng = shading_rng(p);
    [[dont_unroll]] for (uint l = 0u; l < light_count(); ++l) {
        Light light = light_at(l);
        if (scene_has(FEATURE_LIGHT(LIGHT_POINT)) && light.kind == LIGHT_POINT) {
            vec3 to_light = light.position - p;
            float r2 = dot(to_light, to_light);
            float cos_theta = dot(n, to_light) * inversesqrt(r2);
            if (cos_theta > 0.0 && !occluded(from, light.position)) {
                e += light.emission * (cos_theta / r2);
            }
            continue;
        }
        if (scene_has(FEATURE_LIGHT(LIGHT_SUN)) && light.kind == LIGHT_SUN) {
            // One direction of the cone: its axis in pass 0, a random one
            // in later passes (the average over passes integrates the disc).
            vec3 w = -light.normal;
            if (params.pass_index != 0u && light.cone_cos < 1.0) {
                w = -sun_ray_direction(light, vec2(rng_next(rng), rng_next(rng)));
            }
            float cos_theta = dot(n, w);
            // Out past the disc its photons leave, upstream of the scene.
            float reach = 2.0 * length(light.position - p);
            if (cos_theta > 0.0 && !occluded(from, from + reach * w)) {
                e += light.emission * cos_theta;
            }
            continue;
        }
        bool jitter = params.pass_index != 0u;
        if (scene_has(FEATURE_LIGHT(LIGHT_SKY)) && light.kind == LIGHT_SKY) {
            float reach = 2.0 * (light.ball_radius + length(light.position - p));
            if (light.map_texel != SKY_MAP_NONE) {
                e += light.emission * sky_map_irradiance(light.map_texel, from, n, reach, jitter, rng);
                continue;
            }
            // Cosine-weighted directions, one in each cell of a grid (the
            // cells' centres in pass 0, random points later): each that
            // reaches the sky adds L pi / samples.
            float seen = 0.0;
            [[dont_unroll]] for (int i = 0; i < RECT_LIGHT_SAMPLES; ++i) {
                [[dont_unroll]] for (int j = 0; j < RECT_LIGHT_SAMPLES; ++j) {
                    vec2 u = vec2(0.5);
                    if (jitter) {
                        u = vec2(rng_next(rng), rng_next(rng));
                    }
                    vec2 s = (vec2(i, j) + u) / float(RECT_LIGHT_SAMPLES);
                    vec3 w = cosine_hemisphere(n, s.x, s.y);
                    if (w.z > 0.0 && !occluded(from, from + reach * w)) {
                        seen += 1.0;
                    }
                }
            }
            e += light.emission * (PI * seen / float(RECT_LIGHT_SAMPLES * RECT_LIGHT_SAMPLES));
            continue;
        }
        if (!scene_has(FEATURE_LIGHT(LIGHT_RECT))) {
            continue;
        }
        // A one-sided Lambertian rectangle, one sample in each cell of a
        // grid: the cells' centres in pass 0 (noise-free), a random point
        // of each cell in later passes, so the average over passes
        // integrates the light's area.
        float sum = 0.0;
        [[dont_unroll]] for (int i = 0; i < RECT_LIGHT_SAMPLES; ++i) {
            [[dont_unroll]] for (int j = 0; j < RECT_LIGHT_SAMPLES; ++j) {
                vec2 u = vec2(0.5);
                if (jitter) {
                    u = vec2(rng_next(rng), rng_next(rng));
                }
                vec2 s = (vec2(i, j) + u) / float(RECT_LIGHT_SAMPLES) - 0.5;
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

// The radiance a hit of weight `weight` with irradiance E (direct plus
// gathered) sends along its path; for the irradiance output, E itself.
vec3 hit_radiance(vec3 weight, vec3 irradiance) {
    return OUTPUT_KIND == OUTPUT_IRRADIANCE ? irradiance
                                            : weight * (irradiance + scene.ambient_irradiance);
}

// The weight a hit's gathered irradiance takes on its way along the path
// (SPPM keeps it apart from the rest of hit_radiance's sum).
vec3 photon_weight(vec3 weight) {
    return OUTPUT_KIND == OUTPUT_IRRADIANCE ? vec3(1.0) : weight;
}

#endif
