// A photon's incident direction, octahedral in 32 bits, and the side test
// the gather needs (photon::encode_direction in Rust).
// A part of common.glsl, which includes it.

#ifndef CAUSTICS_PHOTON_ENCODING_GLSL
#define CAUSTICS_PHOTON_ENCODING_GLSL

// Octahedral encoding of a unit vector into two snorm16.
vec2 sign_not_zero(vec2 v) {
    return vec2(v.x >= 0.0 ? 1.0 : -1.0, v.y >= 0.0 ? 1.0 : -1.0);
}

uint encode_direction(vec3 d) {
    vec2 p = d.xy / (abs(d.x) + abs(d.y) + abs(d.z));
    if (d.z < 0.0) {
        p = (1.0 - abs(p.yx)) * sign_not_zero(p);
    }
    return packSnorm2x16(p);
}

// Whether the octahedral direction `bits` points against n. The gather needs
// only the sign of the dot product, so it takes the vector before
// normalisation, times 32767 (integer components, so exact): no division
// per component and no normalisation per photon visited (decode_direction
// in src/photon/mod.rs decodes the unit vector; Photon::arrives_against is
// this test).
bool arrives_against(uint bits, vec3 n) {
    vec2 p = vec2(clamp(ivec2(int(bits << 16) >> 16, int(bits) >> 16), -32767, 32767));
    vec3 d = vec3(p, 32767.0 - abs(p.x) - abs(p.y));
    if (d.z < 0.0) {
        d.xy = (32767.0 - abs(d.yx)) * sign_not_zero(d.xy);
    }
    return dot(d, n) < 0.0;
}

#endif
