// Light tracing combined with SPPM's gather for the viewer's frame: the
// twin of src/render/splat.rs's `combine` (see there for why each step),
// which `Renderer::frame` runs on the host; tests/view.rs holds the two
// within a step of a byte. The kernel that includes this declares
// pixel_stats[], splat_sums[] and params (DisplayParams).

#ifndef CAUSTICS_SPLAT_COMBINE_GLSL
#define CAUSTICS_SPLAT_COMBINE_GLSL

#include "common.glsl"

// SPPM's photon estimate, tau / (passes pi R^2) (0 without a radius).
vec3 gather_estimate(uint i) {
    PixelStatistics s = pixel_stats[i];
    if (s.radius <= 0.0) {
        return vec3(0.0);
    }
    return s.flux * (1.0 / (float(params.passes) * PI * s.radius * s.radius));
}

bool splat_eligible(uint i) {
    return params.passes > 0u && splat_sums[i].direct_passes == params.passes
        && pixel_stats[i].radius > 0.0;
}

float channel_mean(vec3 v) {
    return (v.x + v.y + v.z) / 3.0;
}

struct SplatTerms {
    float gather;
    float splat;
    float gather_variance;
    float splat_variance;
};

SplatTerms splat_terms(uint i, uint half_index) {
    float g = channel_mean(gather_estimate(i));
    SplatSum p = splat_sums[i];
    vec3 value = half_index == 0u ? p.value : p.other_value;
    float photons = half_index == 0u ? p.photons : p.other_photons;
    float s = 2.0 * channel_mean(value) / float(params.passes);
    float larger = max(g, s);
    return SplatTerms(g, s, g * g / (pixel_stats[i].photons + 1.0),
                      larger * larger / (photons + 1.0));
}

// `raw_weight`: one half's weight at pixel (x, y) from its 3x3
// neighbourhood (0 where it has no light-tracing estimate).
float splat_raw_weight(uint x, uint y, uint half_index) {
    uint i = y * params.width + x;
    if (!splat_eligible(i)) {
        return 0.0;
    }
    float apart = 0.0;
    float noise = 0.0;
    float n = 0.0;
    for (uint ny = max(y, 1u) - 1u; ny <= min(y + 1u, params.height - 1u); ++ny) {
        for (uint nx = max(x, 1u) - 1u; nx <= min(x + 1u, params.width - 1u); ++nx) {
            uint j = ny * params.width + nx;
            if (splat_eligible(j)) {
                SplatTerms u = splat_terms(j, half_index);
                apart += (u.gather - u.splat) * (u.gather - u.splat);
                noise += u.gather_variance + u.splat_variance;
                n += 1.0;
            }
        }
    }
    SplatTerms t = splat_terms(i, half_index);
    float threshold = noise * (1.0 + SPLAT_BIAS_KAPPA * sqrt(2.0 / n));
    float bias2 = max((apart - threshold) / n, 0.0);
    float total = t.splat_variance + t.gather_variance + bias2;
    return total > 0.0 ? (t.gather_variance + bias2) / total : 0.0;
}

// `reach`: the pixels SPLAT_REACH_RADII gather radii span, 1 to
// SPLAT_MAX_REACH.
uint splat_reach(uint i) {
    float r = ceil(SPLAT_REACH_RADII * pixel_stats[i].radius / sqrt(splat_sums[i].footprint));
    return uint(clamp(r, 1.0, float(SPLAT_MAX_REACH)));
}

#endif
