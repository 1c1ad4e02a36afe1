//! Light as wavelengths, for dispersion: an index of refraction that depends
//! on the wavelength (Sellmeier's equation, the measured glasses and water
//! people expect, or n_d with an Abbe number), and the linear-sRGB weight a
//! photon or camera path takes when it picks a wavelength.
//!
//! A path is white (RGB) until it first meets a dispersive interface; there
//! it takes a wavelength λ, uniform over [`LAMBDA_MIN_NM`, `LAMBDA_MAX_NM`],
//! and its weight is multiplied by [`spectral_weights`]'s bin of λ. The
//! weights average to 1 in each channel, so the expected colour of white
//! light is white and scenes without dispersion trace exactly as before.

use crate::abi::{SPECTRUM_BINS, SPECTRUM_LAMBDA_MAX, SPECTRUM_LAMBDA_MIN};
use glam::Vec3;

pub const LAMBDA_MIN_NM: f32 = SPECTRUM_LAMBDA_MIN;
pub const LAMBDA_MAX_NM: f32 = SPECTRUM_LAMBDA_MAX;
/// The Fraunhofer lines that define n_d and the Abbe number V_d.
pub const LAMBDA_D_NM: f32 = 587.56;
pub const LAMBDA_F_NM: f32 = 486.13;
pub const LAMBDA_C_NM: f32 = 656.27;

/// An index of refraction as a function of wavelength.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Ior {
    /// The same for every wavelength: no dispersion.
    Constant(f32),
    /// n²(λ) = 1 + Σ bᵢ λ² / (λ² − cᵢ), λ in µm (unused terms 0).
    Sellmeier { b: [f32; 4], c: [f32; 4] },
}

impl From<f32> for Ior {
    fn from(n: f32) -> Self {
        Ior::Constant(n)
    }
}

/// Measured materials by name, each a Sellmeier fit: (name, b, c, source).
#[allow(clippy::excessive_precision)] // the sources' digits, as published
pub const NAMED_MATERIALS: &[(&str, [f32; 4], [f32; 4], &str)] = &[
    (
        "water",
        [5.684_028e-1, 1.726_177e-1, 2.086_190e-2, 1.130_749e-1],
        [5.101_830e-3, 1.821_154e-2, 2.620_722e-2, 1.069_793e1],
        "Daimon & Masumura 2007, distilled water at 20 °C",
    ),
    (
        "bk7",
        [1.039_612_1, 0.231_792_34, 1.010_469_5, 0.0],
        [0.006_000_699, 0.020_017_914, 103.560_65, 0.0],
        "Schott N-BK7 data sheet",
    ),
    (
        "fused-silica",
        [0.696_166_3, 0.407_942_6, 0.897_479_4, 0.0],
        [0.004_679_148, 0.013_512_063, 97.934_00, 0.0],
        "Malitson 1965, fused silica at 20 °C",
    ),
    (
        "sf11",
        [1.737_597, 0.313_747_35, 1.898_781, 0.0],
        [0.013_188_707, 0.062_306_814, 155.236_29, 0.0],
        "Schott N-SF11 data sheet (a dense flint)",
    ),
    (
        "diamond",
        [0.3306, 4.3356, 0.0, 0.0],
        [0.030_625, 0.011_236, 0.0, 0.0],
        "Peter 1923",
    ),
];

/// Why an index cannot be built.
#[derive(Debug, PartialEq)]
pub enum IorError {
    UnknownName(String),
    /// The Abbe number is outside what one Sellmeier term can give this n_d.
    Abbe {
        n_d: f32,
        abbe: f32,
        range: (f32, f32),
    },
    /// An Abbe number with an index of 1 or less, which disperses nothing.
    AbbeWithoutIndex {
        n_d: f32,
    },
    /// A Sellmeier fit that gives no real index from 1 to 10 over the visible.
    Sellmeier(String),
}

impl std::fmt::Display for IorError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            IorError::UnknownName(name) => write!(
                f,
                "no material named {name:?}; known: {}",
                NAMED_MATERIALS
                    .iter()
                    .map(|m| m.0)
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
            IorError::Abbe { n_d, abbe, range } => write!(
                f,
                "an Abbe number of {abbe} cannot go with ior {n_d}: give one from {:.1} to {:.1}",
                range.0, range.1
            ),
            IorError::AbbeWithoutIndex { n_d } => write!(
                f,
                "an Abbe number needs an ior above 1 (it is {n_d}: such a medium does not \
                 disperse); give a larger ior, or leave out abbe"
            ),
            IorError::Sellmeier(why) => write!(f, "{why}"),
        }
    }
}

impl Ior {
    pub fn named(name: &str) -> Result<Ior, IorError> {
        NAMED_MATERIALS
            .iter()
            .find(|m| m.0 == name)
            .map(|m| Ior::Sellmeier { b: m.1, c: m.2 })
            .ok_or_else(|| IorError::UnknownName(name.to_string()))
    }

    /// Sellmeier coefficients (up to four terms), checked to give an index
    /// from 1 to 10 across the visible.
    pub fn sellmeier(b: &[f32], c: &[f32]) -> Result<Ior, IorError> {
        if b.is_empty() || b.len() > 4 || b.len() != c.len() {
            return Err(IorError::Sellmeier(format!(
                "sellmeier needs `b` and `c` of the same length, 1 to 4 terms (got {} and {})",
                b.len(),
                c.len()
            )));
        }
        let (mut bb, mut cc) = ([0.0; 4], [0.0; 4]);
        bb[..b.len()].copy_from_slice(b);
        cc[..c.len()].copy_from_slice(c);
        let ior = Ior::Sellmeier { b: bb, c: cc };
        // λ² − c must not cross 0 over the visible (and a little beyond).
        let lo_um2 = (LAMBDA_MIN_NM * 1e-3).powi(2) * 0.98;
        let hi_um2 = (LAMBDA_MAX_NM * 1e-3).powi(2) * 1.02;
        if let Some(&ci) = cc.iter().find(|&&ci| (lo_um2..=hi_um2).contains(&ci)) {
            return Err(IorError::Sellmeier(format!(
                "sellmeier term c = {ci} µm² puts a resonance inside the visible \
                 (0.14 to 0.61 µm²); resonances lie below 0.14 or beyond it"
            )));
        }
        for i in 0..=40 {
            let lambda = LAMBDA_MIN_NM + (LAMBDA_MAX_NM - LAMBDA_MIN_NM) * i as f32 / 40.0;
            let n = ior.at(lambda);
            if !(1.0..=10.0).contains(&n) {
                return Err(IorError::Sellmeier(format!(
                    "these sellmeier coefficients give n = {n} at {lambda} nm; an index \
                     must be from 1 to 10"
                )));
            }
        }
        Ok(ior)
    }

    /// n_d with an Abbe number V_d = (n_d − 1) / (n_F − n_C), as the one
    /// Sellmeier term that has both (solved here).
    pub fn from_abbe(n_d: f32, abbe: f32) -> Result<Ior, IorError> {
        let one_term = |c: f64| -> Ior {
            let l2 = (LAMBDA_D_NM as f64 * 1e-3).powi(2);
            let b = (n_d as f64 * n_d as f64 - 1.0) * (l2 - c) / l2;
            Ior::Sellmeier {
                b: [b as f32, 0.0, 0.0, 0.0],
                c: [c as f32, 0.0, 0.0, 0.0],
            }
        };
        // V falls as the resonance c moves toward the visible.
        let (c_lo, c_hi) = (1e-6_f64, 0.1_f64);
        if n_d <= 1.0 {
            return Err(IorError::AbbeWithoutIndex { n_d });
        }
        let range = (one_term(c_hi).abbe(), one_term(c_lo).abbe().min(1.0e4));
        if !(range.0..=range.1).contains(&abbe) {
            return Err(IorError::Abbe { n_d, abbe, range });
        }
        let (mut lo, mut hi) = (c_lo, c_hi);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if one_term(mid).abbe() > abbe {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Ok(one_term(0.5 * (lo + hi)))
    }

    /// The index at `lambda_nm`.
    pub fn at(&self, lambda_nm: f32) -> f32 {
        match *self {
            Ior::Constant(n) => n,
            Ior::Sellmeier { b, c } => sellmeier(&b, &c, lambda_nm),
        }
    }

    pub fn is_dispersive(&self) -> bool {
        matches!(self, Ior::Sellmeier { .. })
    }

    /// The index at the helium d line (a constant's own value).
    pub fn n_d(&self) -> f32 {
        self.at(LAMBDA_D_NM)
    }

    /// V_d = (n_d − 1) / (n_F − n_C); infinite without dispersion.
    pub fn abbe(&self) -> f32 {
        (self.n_d() - 1.0) / (self.at(LAMBDA_F_NM) - self.at(LAMBDA_C_NM))
    }
}

/// n(λ) from Sellmeier coefficients (λ in nm, coefficients for µm), in the
/// order of operations `sellmeier_ior` in glsl/spectrum.glsl uses.
pub fn sellmeier(b: &[f32; 4], c: &[f32; 4], lambda_nm: f32) -> f32 {
    let l = lambda_nm * 1.0e-3;
    let l2 = l * l;
    let mut n2 = 1.0;
    for i in 0..4 {
        n2 += b[i] * l2 / (l2 - c[i]);
    }
    n2.sqrt()
}

/// CIE 1931 2° colour-matching functions, by the multi-lobe Gaussian fit of
/// Wyman, Sloan and Shirley (2013, JCGT 2(2)), within about 1 % of the table.
pub fn cie_xyz(lambda_nm: f32) -> Vec3 {
    let g = |mu: f32, s1: f32, s2: f32| {
        let t = (lambda_nm - mu) / if lambda_nm < mu { s1 } else { s2 };
        (-0.5 * t * t).exp()
    };
    Vec3::new(
        1.056 * g(599.8, 37.9, 31.0) + 0.362 * g(442.0, 16.0, 26.7) - 0.065 * g(501.1, 20.4, 26.2),
        0.821 * g(568.8, 46.9, 40.5) + 0.286 * g(530.9, 16.3, 31.1),
        1.217 * g(437.0, 11.8, 36.0) + 0.681 * g(459.0, 26.0, 13.8),
    )
}

/// CIE XYZ to linear sRGB (D65).
pub fn xyz_to_linear_srgb(xyz: Vec3) -> Vec3 {
    Vec3::new(
        3.240_454_2 * xyz.x - 1.537_138_5 * xyz.y - 0.498_531_4 * xyz.z,
        -0.969_266 * xyz.x + 1.876_010_8 * xyz.y + 0.041_556 * xyz.z,
        0.055_643_4 * xyz.x - 0.204_025_9 * xyz.y + 1.057_225_2 * xyz.z,
    )
}

/// Planck's spectral radiance at `lambda_nm` and `kelvin`, up to a constant.
fn planck(lambda_nm: f64, kelvin: f64) -> f64 {
    // c2 = hc/k, m·K.
    const C2: f64 = 1.438_776_877e-2;
    let l = lambda_nm * 1e-9;
    1.0 / (l.powi(5) * ((C2 / (l * kelvin)).exp() - 1.0))
}

/// The colour of a black body at `kelvin` in the renderer's linear sRGB,
/// by the same spectral weights a dispersive path takes (so equal energy,
/// near 5500 K, is white), scaled to a luminance of 1.
pub fn blackbody_rgb(kelvin: f32) -> Vec3 {
    let weights = spectral_weights();
    let mut rgb = glam::DVec3::ZERO;
    for (k, w) in weights.iter().enumerate() {
        let lambda = LAMBDA_MIN_NM as f64
            + (LAMBDA_MAX_NM - LAMBDA_MIN_NM) as f64 * (k as f64 + 0.5) / weights.len() as f64;
        rgb +=
            glam::DVec3::new(w[0] as f64, w[1] as f64, w[2] as f64) * planck(lambda, kelvin as f64);
    }
    let luminance = 0.2126 * rgb.x + 0.7152 * rgb.y + 0.0722 * rgb.z;
    (rgb / luminance).as_vec3()
}

/// Lumens per watt of a black body at `kelvin` over the renderer's band
/// (LAMBDA_MIN_NM to LAMBDA_MAX_NM): 683 lm/W times the mean of V(λ) = ȳ
/// under its spectrum. The renderer's watts are that band's.
pub fn luminous_efficacy(kelvin: f32) -> f32 {
    const STEPS: usize = 400;
    let (mut lumens, mut watts) = (0.0f64, 0.0f64);
    for s in 0..STEPS {
        let lambda = LAMBDA_MIN_NM as f64
            + (LAMBDA_MAX_NM - LAMBDA_MIN_NM) as f64 * (s as f64 + 0.5) / STEPS as f64;
        let b = planck(lambda, kelvin as f64);
        lumens += cie_xyz(lambda as f32).y as f64 * b;
        watts += b;
    }
    (683.0 * lumens / watts) as f32
}

/// The wavelength a uniform number u in [0, 1) picks.
pub fn sample_wavelength(u: f32) -> f32 {
    LAMBDA_MIN_NM + (LAMBDA_MAX_NM - LAMBDA_MIN_NM) * u
}

/// The bin of `lambda_nm` in [`spectral_weights`].
pub fn spectrum_bin(lambda_nm: f32) -> usize {
    let width = (LAMBDA_MAX_NM - LAMBDA_MIN_NM) / SPECTRUM_BINS as f32;
    (((lambda_nm - LAMBDA_MIN_NM) / width).max(0.0) as usize).min(SPECTRUM_BINS as usize - 1)
}

/// The linear-sRGB weight of a path that picked a wavelength in each bin:
/// the colour-matching functions' mean over the bin in sRGB, clipped at 0
/// (spectral colours lie outside the sRGB gamut; a negative weight would
/// make negative pixels), each channel divided by its mean over the whole
/// range, so that every channel's weights average to exactly 1 (white light
/// stays white, on average).
pub fn spectral_weights() -> [[f32; 4]; SPECTRUM_BINS as usize] {
    const STEPS: usize = 32;
    let bins = SPECTRUM_BINS as usize;
    let width = (LAMBDA_MAX_NM - LAMBDA_MIN_NM) as f64 / bins as f64;
    let mut rgb = vec![[0.0f64; 3]; bins];
    for (k, bin) in rgb.iter_mut().enumerate() {
        for s in 0..STEPS {
            let lambda =
                LAMBDA_MIN_NM as f64 + width * (k as f64 + (s as f64 + 0.5) / STEPS as f64);
            let c = xyz_to_linear_srgb(cie_xyz(lambda as f32));
            for (acc, v) in bin.iter_mut().zip([c.x, c.y, c.z]) {
                *acc += v.max(0.0) as f64 / STEPS as f64;
            }
        }
    }
    let mut mean = [0.0f64; 3];
    for bin in &rgb {
        for ch in 0..3 {
            mean[ch] += bin[ch] / bins as f64;
        }
    }
    let mut out = [[0.0f32; 4]; SPECTRUM_BINS as usize];
    for (o, bin) in out.iter_mut().zip(&rgb) {
        for ch in 0..3 {
            o[ch] = (bin[ch] / mean[ch]) as f32;
        }
    }
    out
}

#[cfg(test)]
mod blackbody_tests {
    use super::*;

    /// The renderer's white is equal energy (`spectral_weights`), which a
    /// black body at about 5500 K is closest to; 3000 K is warm, 10000 K
    /// cool; at the sun's 5778 K, nearly flat over the band, a watt makes
    /// 683 lm times V's equivalent width (~106 nm) over the band's 400 nm:
    /// about 180 lm.
    #[test]
    fn black_bodies_have_their_colours_and_efficacies() {
        let white = blackbody_rgb(5500.0);
        assert!(
            (white.max_element() / white.min_element()) < 1.15,
            "{white}"
        );
        let warm = blackbody_rgb(3000.0);
        assert!(warm.x > warm.y && warm.y > warm.z, "{warm}");
        let cool = blackbody_rgb(10000.0);
        assert!(cool.z > cool.x, "{cool}");
        let k = luminous_efficacy(5778.0);
        eprintln!("5500 K {white}, 3000 K {warm}, 10000 K {cool}, 5778 K {k} lm/W");
        assert!((170.0..220.0).contains(&k), "{k} lm/W");
    }
}
