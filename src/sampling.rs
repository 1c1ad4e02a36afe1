//! Random numbers as the shaders draw them (glsl/random.glsl): a PCG stream
//! keyed by (seed, index), and Owen-scrambled Sobol points (Burley 2020).
//! The CPU reference and the host's per-pass seeds use these twins.

pub fn pcg_hash(v: u32) -> u32 {
    let state = v.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
    let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277_803_737);
    (word >> 22) ^ word
}

/// `rng_init` / `rng_next` in glsl/random.glsl.
pub struct Rng(u32);

impl Rng {
    pub fn new(seed: u32, index: u32) -> Self {
        Rng(rng_init(seed, index))
    }

    /// Uniform in [0, 1), 24 bits.
    pub fn next_f32(&mut self) -> f32 {
        self.0 = self.0.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
        let state = self.0;
        let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277_803_737);
        let word = (word >> 22) ^ word;
        (word >> 8) as f32 * (1.0 / 16_777_216.0)
    }
}

/// The state a stream keyed by (seed, index) starts from.
pub fn rng_init(seed: u32, index: u32) -> u32 {
    pcg_hash(index ^ pcg_hash(seed))
}

/// A hash in which bit k of the result depends only on bits 0..=k of x.
fn laine_karras_permutation(mut x: u32, seed: u32) -> u32 {
    x = x.wrapping_add(seed);
    x ^= x.wrapping_mul(0x6c50_b47c);
    x ^= x.wrapping_mul(0xb82f_1e52);
    x ^= x.wrapping_mul(0xc7af_e638);
    x ^= x.wrapping_mul(0x8d22_f6e6);
    x
}

/// Owen scrambling of x as a binary fraction, most significant bit first.
fn nested_uniform_scramble(x: u32, seed: u32) -> u32 {
    laine_karras_permutation(x.reverse_bits(), seed).reverse_bits()
}

/// The Sobol sequence's second dimension (direction numbers
/// v(k+1) = v(k) ^ (v(k) >> 1) from v(1) = 1/2; the first is the bit
/// reversal).
fn sobol_second(index: u32) -> u32 {
    let mut v = 0x8000_0000u32;
    let mut x = 0;
    for k in 0..32 {
        if (index >> k) & 1 == 1 {
            x ^= v;
        }
        v ^= v >> 1;
    }
    x
}

/// Point `index` of the 2-D Sobol sequence, index-shuffled and
/// Owen-scrambled by `seed`, in [0, 1)²: every aligned block of 2^m
/// indices is a (0, m, 2)-net, one point in each elementary box.
pub fn sobol_2d(index: u32, seed: u32) -> [f32; 2] {
    let i = nested_uniform_scramble(index, pcg_hash(seed));
    let x = laine_karras_permutation(i, pcg_hash(seed ^ 0x5bd1_e995)).reverse_bits();
    [unit(x), unit(scrambled_second(i, seed))]
}

/// The Sobol second coordinate of `index`, Owen-scrambled by `seed`
/// (`scrambled_second` in glsl/random.glsl).
fn scrambled_second(index: u32, seed: u32) -> u32 {
    nested_uniform_scramble(sobol_second(index), pcg_hash(seed ^ 0x68e3_1da4))
}

/// A 32-bit fraction's top 24 bits in [0, 1).
fn unit(v: u32) -> f32 {
    (v >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// Point `slot` of `count` in [0, 1)², the points in the order of x: x is
/// stratified, (slot + jitter) / count, and y is the Owen-scrambled Sobol
/// second coordinate of the index whose first (van der Corput) coordinate
/// is slot's stratum, the reverse of slot's m bits (2^m ≥ count). For
/// count = 2^m the points are a (0, m, 2)-net, y scrambled by `seed`.
/// Consecutive slots are neighbours in x, so that a SIMD device's lanes
/// trace nearby rays and store nearby photons (a point set in the order of
/// Sobol's index leaves every lane in another part of the light's cone).
pub fn ordered_sobol_2d(slot: u32, count: u32, seed: u32) -> [f32; 2] {
    let m = if count > 1 {
        32 - (count - 1).leading_zeros()
    } else {
        0
    };
    let index = if m > 0 {
        slot.reverse_bits() >> (32 - m)
    } else {
        0
    };
    let jitter = unit(pcg_hash(slot ^ pcg_hash(seed ^ 0x5bd1_e995)));
    let below_one = 1.0 - f32::EPSILON / 2.0;
    let x = ((slot as f32 + jitter) / count as f32).min(below_one);
    [x, unit(scrambled_second(index, seed))]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every prefix of 2^m points, for each seed, has one point in each
    /// elementary box of area 2^-m (all shapes 2^a × 2^(m-a)).
    #[test]
    fn sobol_prefixes_are_nets() {
        for seed in [0u32, 1, 7, 0xdead_beef] {
            for m in 0..=10u32 {
                let points: Vec<[f32; 2]> = (0..1u32 << m).map(|i| sobol_2d(i, seed)).collect();
                assert_net(&points, m, &format!("seed {seed}"));
            }
        }
    }

    /// One point in each elementary box of area 1/n among n = 2^m points.
    fn assert_net(points: &[[f32; 2]], m: u32, what: &str) {
        let n = 1u32 << m;
        for a in 0..=m {
            let (cx, cy) = (1u32 << a, 1u32 << (m - a));
            let mut seen = vec![false; n as usize];
            for p in points {
                let cell = ((p[1] * cy as f32) as u32 * cx + (p[0] * cx as f32) as u32) as usize;
                assert!(!seen[cell], "{what}, 2^{m} points, boxes {cx}x{cy}");
                seen[cell] = true;
            }
        }
    }

    /// The ordered points: nets for 2^m of them, whatever the seed; any
    /// count has one point in each x stratum, in slot order (within f32
    /// rounding), and its y in
    /// [0, 1) spread as the net's (each half of [0, 1) within one point).
    #[test]
    fn ordered_points_are_nets_in_the_order_of_x() {
        for seed in [0u32, 1, 7, 0xdead_beef] {
            for m in 0..=10u32 {
                let points: Vec<_> = (0..1u32 << m)
                    .map(|s| ordered_sobol_2d(s, 1 << m, seed))
                    .collect();
                assert_net(&points, m, &format!("seed {seed}"));
            }
            for count in [3u32, 5, 100, 384, 1000, 147_456] {
                let points: Vec<_> = (0..count)
                    .map(|s| ordered_sobol_2d(s, count, seed))
                    .collect();
                for (s, p) in points.iter().enumerate() {
                    assert!((0.0..1.0).contains(&p[0]) && (0.0..1.0).contains(&p[1]));
                    // Within f32 rounding of its own stratum.
                    let t = p[0] as f64 * count as f64 - s as f64;
                    let tol = 2.0 * f32::EPSILON as f64 * s.max(1) as f64 + 1e-3;
                    assert!(
                        (-tol..1.0 + tol).contains(&t),
                        "count {count}: slot {s} at {t}"
                    );
                }
                let low = points.iter().filter(|p| p[1] < 0.5).count() as i64;
                assert!(
                    (2 * low - count as i64).abs() <= 1,
                    "count {count}: {low} below 1/2"
                );
            }
        }
    }

    /// Different seeds give different points (independent passes).
    #[test]
    fn seeds_decorrelate() {
        let a: Vec<_> = (0..64).map(|i| sobol_2d(i, 1)).collect();
        let b: Vec<_> = (0..64).map(|i| sobol_2d(i, 2)).collect();
        assert!(a.iter().zip(&b).filter(|(p, q)| p == q).count() < 2);
    }
}
