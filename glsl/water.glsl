// The water: the height field, its gradient, and the root finder that
// intersects phi = z - h(x, y) exactly (march with a slope bound, then
// Illinois refinement).
// A part of scene.glsl, which includes it after the scene's data.

#ifndef CAUSTICS_WATER_GLSL
#define CAUSTICS_WATER_GLSL

#include "water_grid.glsl"

bool water_is_grid() {
    return scene_has(FEATURE_WATER_GRID);
}

float water_height(vec2 p) {
    if (water_is_grid()) {
        return scene.water_rest_height + grid_height(p);
    }
    float h = scene.water_rest_height;
    [[unroll]] for (uint i = 0u; i < wave_count(); ++i) {
        Wave w = wave(i);
        h += w.amplitude * sin(w.kx * p.x + w.ky * p.y + w.phase);
    }
    return h;
}

vec2 water_gradient(vec2 p) {
    if (water_is_grid()) {
        return grid_gradient(p);
    }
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

// The surface stays within rest +- this.
float water_amplitude() {
    return water_is_grid() ? grid_amplitude_bound() : scene.water_amplitude_sum;
}

// A bound on |grad h|, which makes phi Lipschitz along a ray.
float water_slope() {
    return water_is_grid() ? grid_slope_bound() : scene.water_slope_bound;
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
    float reach = water_amplitude() + 1.0e-4;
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
    float slope = water_slope() * length(d.xy);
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

#endif
