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

// Which of two halves of the map a photon is in: a bit of its position
// and direction that has nothing to do with where it is (the mantissas'
// last bits), so each half is a thinning of the map at half its density,
// independent of the other. SPPM picks a pixel's first radius from one
// half and gathers that pass from the other, so the radius owes nothing
// to the photons it is then counted by (the same photons for both bias
// the estimate up: a ball grown until it holds K holds more than its
// share). Light tracing bins the halves apart, so that the weight one
// half sets can be applied to the other's value.
uint photon_half(Photon ph) {
    uvec3 b = floatBitsToUint(ph.position);
    return (b.x ^ b.y ^ b.z ^ ph.direction) & 1u;
}

// A photon as the map's texels: PHOTON_TEXELS (two) whole vectors in the
// Photon layout, position and flags, then power and direction (tests/layout.rs
// holds Photon's offsets to it). The photon pass stores them and the gathers
// fetch them so: on lavapipe a struct's store or load at a per-lane address
// loops over the lanes once per member.
uvec4 photon_texel(Photon ph, uint k) {
    return k == 0u ? uvec4(floatBitsToUint(ph.position), ph.flags)
                   : uvec4(floatBitsToUint(ph.power), ph.direction);
}

Photon photon_from_texels(uvec4 first, uvec4 second) {
    return Photon(uintBitsToFloat(first.xyz), first.w, uintBitsToFloat(second.xyz), second.w);
}

#endif
