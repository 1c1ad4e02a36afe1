// Stochastic progressive photon mapping's per-pixel statistics (Hachisuka
// & Jensen 2009): what a pixel keeps across passes and how a pass updates
// it. Its twin on the host is src/render/sppm.rs.

#ifndef CAUSTICS_SPPM_GLSL
#define CAUSTICS_SPPM_GLSL

#include "gather_stages.glsl"

// The pixel's statistics as this pass finds them: none in the render's
// first pass (whatever an earlier render left in the buffer).
PixelStatistics sppm_before(PixelStatistics stored) {
    if (params.first_pass != 0u) {
        return PixelStatistics(vec3(0.0), 0.0, 0.0, 0u, 0u, 0u);
    }
    return stored;
}

// After a pass that found `found` photons within the pixel's radius r at
// its visible point and gathered `flux` at its visible points: N' = N +
// alpha M, R'^2 = R^2 N' / (N + M), tau' = (tau + Phi) R'^2 / R^2. A pass
// that found none leaves N and R (and adds what other hits gathered).
PixelStatistics sppm_update(PixelStatistics s, float r, vec3 flux, float found) {
    float photons = s.photons + params.alpha * found;
    float shrink = found > 0.0 ? photons / (s.photons + found) : 1.0;
    s.flux = (s.flux + flux) * shrink;
    s.photons = photons;
    s.radius = r * sqrt(shrink);
    return s;
}

#endif
