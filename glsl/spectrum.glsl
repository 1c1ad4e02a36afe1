// Dispersion: a path picks a wavelength when it first meets a dispersive
// interface and from then on carries the linear-sRGB weight of that
// wavelength (src/spectrum.rs computes the weights; they average to 1 per
// channel). A part of scene.glsl.

#ifndef CAUSTICS_SPECTRUM_GLSL
#define CAUSTICS_SPECTRUM_GLSL

// 1 + the index of the material's (or the water's) dispersion; 0: none.
uint dispersion_of(uint material) {
    return material == HIT_WATER ? scene.water_dispersion : material_at(material).dispersion;
}

// n(lambda) from Sellmeier coefficients (lambda in nm, the fit in um), in
// the order of operations of `spectrum::sellmeier`.
float sellmeier_ior(Dispersion s, float lambda) {
    float l = lambda * 1.0e-3;
    float l2 = l * l;
    float n2 = 1.0;
    n2 += s.b.x * l2 / (l2 - s.c.x);
    n2 += s.b.y * l2 / (l2 - s.c.y);
    n2 += s.b.z * l2 / (l2 - s.c.z);
    n2 += s.b.w * l2 / (l2 - s.c.w);
    return sqrt(n2);
}

float sample_wavelength(float u) {
    return SPECTRUM_LAMBDA_MIN + (SPECTRUM_LAMBDA_MAX - SPECTRUM_LAMBDA_MIN) * u;
}

vec3 spectral_weight(float lambda) {
    float width = (SPECTRUM_LAMBDA_MAX - SPECTRUM_LAMBDA_MIN) / float(SPECTRUM_BINS);
    uint bin = min(uint(max((lambda - SPECTRUM_LAMBDA_MIN) / width, 0.0)), SPECTRUM_BINS - 1u);
    return spectrum_weight_at(bin);
}

// Whether a path at this hit must pick its wavelength now: the interface
// is dispersive and the path has none yet.
bool picks_wavelength(Hit hit, float lambda) {
    return scene_has(FEATURE_DISPERSION) && lambda == 0.0 && dispersion_of(hit.material) != 0u;
}

#endif
