//! Progressive photon mapping (Knaus & Zwicker 2011): pass i traces a fresh
//! photon map and a fresh camera sample in every pixel and gathers with
//! radius r_i, where r_{i+1}² = r_i² (i + α) / (i + 1) and r_1 = ε; the
//! image is the mean of the passes, summed on the device. Each pass's
//! estimate has a bias that shrinks with r_i and a variance that grows more
//! slowly than its weight in the mean falls, so the mean converges to the
//! exact answer with no limit on the photons traced in all.

use super::stats::Timings;
use crate::sampling::pcg_hash;

/// Knaus and Zwicker's α: how much of the radius each pass keeps; 2/3 is
/// their recommendation (the asymptotically optimal trade of noise and
/// bias for a smooth density).
pub const DEFAULT_ALPHA: f32 = 2.0 / 3.0;

/// The seed of every random number of pass `pass` (photons, camera
/// samples, shadow rays): the render's own in pass 0, so a one-pass render
/// is the ordinary frame, and a hash of (seed, pass) after it.
pub fn pass_seed(seed: u32, pass: u32) -> u32 {
    if pass == 0 {
        seed
    } else {
        pcg_hash(seed ^ pcg_hash(pass))
    }
}

/// The gather radius of pass `pass` (from 0) for a first radius ε.
pub fn pass_radius(epsilon: f32, alpha: f32, pass: u32) -> f32 {
    // r_{i+1}² / r_i² = (i + α) / (i + 1), i from 1; in f64 so that ten
    // thousand passes lose nothing to rounding.
    let mut r2 = epsilon as f64 * epsilon as f64;
    for i in 1..=pass {
        r2 *= (i as f64 + alpha as f64) / (i as f64 + 1.0);
    }
    r2.sqrt() as f32
}

/// When a progressive render stops: after `passes`, or once another pass
/// would end past `seconds`, whichever comes first (at least one pass).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Budget {
    pub passes: Option<u32>,
    pub seconds: Option<f64>,
}

impl Budget {
    pub fn passes(passes: u32) -> Self {
        Self {
            passes: Some(passes),
            seconds: None,
        }
    }

    /// Whether a pass after `done` passes in `elapsed_s` seconds (a pass
    /// taking `pass_s` on average) still fits.
    pub fn allows_another(&self, done: u32, elapsed_s: f64, pass_s: f64) -> bool {
        if done == 0 {
            return true;
        }
        if self.passes.is_some_and(|n| done >= n) {
            return false;
        }
        match self.seconds {
            Some(s) => elapsed_s + pass_s <= s,
            None => self.passes.is_some(),
        }
    }
}

/// What the passes so far add up to, on the host.
#[derive(Clone, Debug, Default)]
pub(super) struct PassTotals {
    /// [stored, escaped, direct, exhausted] over all passes.
    pub fates: [u64; 4],
    pub timings: Timings,
    pub download_bytes: u64,
    pub upload_bytes: u64,
}
