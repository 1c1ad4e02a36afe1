// Random numbers: PCG streams keyed by (seed, index) and Owen-scrambled
// Sobol points (src/sampling.rs is their Rust twin).
// A part of common.glsl, which includes it.

#ifndef CAUSTICS_RANDOM_GLSL
#define CAUSTICS_RANDOM_GLSL

uint pcg_hash(uint v) {
    uint state = v * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    return (word >> 22u) ^ word;
}


uint rng_init(uint seed, uint index) {
    return pcg_hash(index ^ pcg_hash(seed));
}

// Uniform in [0, 1), 24 bits.
float rng_next(inout uint state) {
    state = state * 747796405u + 2891336453u;
    uint word = ((state >> ((state >> 28u) + 4u)) ^ state) * 277803737u;
    word = (word >> 22u) ^ word;
    return float(word >> 8u) * (1.0 / 16777216.0);
}

// ---- Owen-scrambled Sobol points (Burley 2020, "Practical hash-based Owen
// scrambling") --------------------------------------------------------------
// Every prefix of 2^m points of a 2-D Sobol sequence is a (0, m, 2)-net: one
// point in each of its 2^m elementary boxes, so the points keep a jittered
// grid's low noise; Owen scrambling randomises them without the lattice a
// shifted grid leaves (its streaks follow the caustics), and the index
// shuffle makes each seed's points an independent draw. `sobol_2d` in
// src/reference/mod.rs.

// A hash in which bit k of the result depends only on bits 0..k of x.
uint laine_karras_permutation(uint x, uint seed) {
    x += seed;
    x ^= x * 0x6c50b47cu;
    x ^= x * 0xb82f1e52u;
    x ^= x * 0xc7afe638u;
    x ^= x * 0x8d22f6e6u;
    return x;
}

// Owen scrambling of x as a binary fraction (most significant bit first).
uint nested_uniform_scramble(uint x, uint seed) {
    return bitfieldReverse(laine_karras_permutation(bitfieldReverse(x), seed));
}

// The Sobol sequence's second dimension: direction numbers
// v(k+1) = v(k) ^ (v(k) >> 1) from v(1) = 1/2 (the first is bitfieldReverse).
uint sobol_second(uint index) {
    uint v = 0x80000000u;
    uint x = 0u;
    [[unroll]] for (uint k = 0u; k < 32u; ++k) {
        x ^= v & (0u - ((index >> k) & 1u));
        v ^= v >> 1;
    }
    return x;
}

// The Sobol second coordinate of `index`, Owen-scrambled by `seed`.
uint scrambled_second(uint index, uint seed) {
    return nested_uniform_scramble(sobol_second(index), pcg_hash(seed ^ 0x68e31da4u));
}

// Point `index` of the 2-D Sobol sequence, index-shuffled and Owen-scrambled
// by `seed`, in [0, 1)^2.
vec2 sobol_2d(uint index, uint seed) {
    uint i = nested_uniform_scramble(index, pcg_hash(seed));
    uint x = bitfieldReverse(laine_karras_permutation(i, pcg_hash(seed ^ 0x5bd1e995u)));
    return vec2(float(x >> 8u), float(scrambled_second(i, seed) >> 8u)) * (1.0 / 16777216.0);
}

// Point `slot` of `count` in [0, 1)^2, the points in the order of x: x is
// stratified, (slot + jitter) / count, and y is the Owen-scrambled Sobol
// second coordinate of the index whose first (van der Corput) coordinate
// is slot's stratum, the reverse of slot's m bits (2^m >= count). For
// count = 2^m the points are a (0, m, 2)-net, y scrambled by `seed`.
// Consecutive slots are neighbours in x, so that a SIMD device's lanes trace
// nearby rays and store nearby photons. `ordered_sobol_2d` in src/sampling.rs.
vec2 ordered_sobol_2d(uint slot, uint count, uint seed) {
    uint m = count > 1u ? uint(findMSB(count - 1u)) + 1u : 0u;
    uint index = m > 0u ? bitfieldReverse(slot) >> (32u - m) : 0u;
    float jitter = float(pcg_hash(slot ^ pcg_hash(seed ^ 0x5bd1e995u)) >> 8u) * (1.0 / 16777216.0);
    // The largest float below 1: rounding must not reach it.
    float x = min((float(slot) + jitter) / float(count), 0.99999994);
    return vec2(x, float(scrambled_second(index, seed) >> 8u) * (1.0 / 16777216.0));
}

#endif
