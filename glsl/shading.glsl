// What a diffuse hit of a camera path sends along it: direct light by shadow
// rays to the lights (anything specular blocks them: light through the
// water or off a mirror arrives as photons), plus the photon estimate and
// the ambient light, times the path's weight.

#ifndef CAUSTICS_SHADING_GLSL
#define CAUSTICS_SHADING_GLSL

#include "scene.glsl"
#include "gather_stages.glsl"

#define RECT_LIGHT_SAMPLES 4  // per edge: a fixed 4x4 grid, so images are noise-free

// Direct irradiance from the lights (W/m^2 per channel).
vec3 direct_irradiance(vec3 p, vec3 n) {
    vec3 e = vec3(0.0);
    vec3 from = p + SURFACE_EPSILON * n;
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

// The radiance a hit of weight `weight` with irradiance E (direct plus
// gathered) sends along its path; for the irradiance output, E itself.
vec3 hit_radiance(vec3 weight, vec3 irradiance) {
    return OUTPUT_KIND == OUTPUT_IRRADIANCE ? irradiance
                                            : weight * (irradiance + scene.ambient_irradiance);
}

#endif
