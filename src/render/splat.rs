//! Light tracing beside SPPM's gather (`Splat::Direct`): where a pixel's
//! camera ray meets a diffuse surface first, each stored photon that lands
//! in the pixel is also binned into it (glsl/splat.comp), with no radius,
//! so that estimate S is unbiased and converges as 1/√photons. The gather's
//! G is far less noisy but blurred by its radius, which on sharp caustics
//! (lines a pixel wide) is most of its error. Each pixel takes
//! G + w (S − G), w from estimates of both variances (the photons each
//! counted) and of G's squared bias (how far G and S lie apart beyond their
//! noise): `combine`.
//!
//! The host's twin of glsl/splat.comp's binning (`bin`) and the combination
//! (`combine`, which glsl/splat_combine.glsl repeats for the viewer).

use crate::abi::{
    GpuCamera, Photon, PixelStatistics, SplatSum, SplatTarget, CAMERA_ORTHOGRAPHIC, LINEAR_GROUP,
    PHOTON_STORED, SPLAT_BIAS_KAPPA, SPLAT_MAX_REACH, SPLAT_PLANE_TOLERANCE, SPLAT_REACH_RADII,
    SPLAT_SPREAD_WEIGHT, SURFACE_EPSILON,
};
use crate::modes::Splat;
use glam::Vec3;

/// Fixed-point quanta a watt: the mean photon's power is 2^20 quanta, so a
/// pixel's 64-bit sum holds 2^44 mean photons and the least photon the
/// aimed emission sends keeps its digits.
pub fn quanta_per_watt(emitted_power: Vec3, photons_per_pass: u64) -> f32 {
    let mean_photon = emitted_power.max_element() / photons_per_pass.max(1) as f32;
    (1u32 << 20) as f32 / mean_photon.max(f32::MIN_POSITIVE)
}

/// The most quanta one photon adds (2^56, 2^36 mean photons' worth): the
/// device's conversion of the high word stays defined.
const MAX_QUANTA: f32 = 72_057_594_037_927_936.0;

/// Workgroups (x, y) of the binning over `photons` slots: rows of at most
/// 32768 groups, under every device's limit of 65535 a dimension.
pub fn dispatch_groups(photons: u32) -> (u32, u32) {
    let groups = photons.div_ceil(LINEAR_GROUP).max(1);
    let x = groups.min(1 << 15);
    (x, groups.div_ceil(x))
}

/// `pixel_of` in glsl/splat.comp: the pixel a point projects to.
pub fn pixel_of(camera: &GpuCamera, width: u32, height: u32, x: Vec3) -> Option<(u32, u32)> {
    let v = x - Vec3::from(camera.origin);
    let depth = v.dot(camera.forward.into());
    if depth <= 0.0 {
        return None;
    }
    let scale = if camera.kind == CAMERA_ORTHOGRAPHIC {
        1.0
    } else {
        1.0 / depth
    };
    let ndc = glam::Vec2::new(
        v.dot(camera.right.into()) / camera.half_width,
        -v.dot(camera.up.into()) / camera.half_height,
    ) * scale;
    let p = (ndc + 1.0) * 0.5 * glam::Vec2::new(width as f32, height as f32);
    let inside = p.x >= 0.0 && p.y >= 0.0 && p.x < width as f32 && p.y < height as f32;
    inside.then(|| ((p.x as u32).min(width - 1), (p.y as u32).min(height - 1)))
}

/// One pass's binning on the host, as glsl/splat.comp does it: per pixel
/// and half of the map (`Photon::half`), each channel's sum in quanta and
/// the photons binned.
pub fn bin(
    photons: &[Photon],
    targets: &[SplatTarget],
    camera: &GpuCamera,
    (width, height): (u32, u32),
    quanta_per_watt: f32,
) -> Vec<[([u64; 3], u32); 2]> {
    let mut sums = vec![[([0u64; 3], 0u32); 2]; targets.len()];
    for ph in photons.iter().filter(|p| p.flags == PHOTON_STORED) {
        let position = Vec3::from(ph.position);
        let Some((x, y)) = pixel_of(camera, width, height, position) else {
            continue;
        };
        let i = (y * width + x) as usize;
        let t = &targets[i];
        let normal = Vec3::from(t.normal);
        if t.direct == 0 || !ph.arrives_against(normal) {
            continue;
        }
        let off_plane = (position - Vec3::from(t.position)).dot(normal).abs();
        if off_plane > SPLAT_PLANE_TOLERANCE * t.footprint.sqrt() + SURFACE_EPSILON {
            continue;
        }
        let (sum, count) = &mut sums[i][ph.half() as usize];
        for (c, sum) in sum.iter_mut().enumerate() {
            let quanta = ((ph.power[c] * quanta_per_watt).min(MAX_QUANTA) + 0.5).floor();
            *sum += quanta as u64;
        }
        *count += 1;
    }
    sums
}

/// SPPM's photon share of each pixel after `passes` passes, as `splat`
/// has it: `combine`d with light tracing's, or the gather's alone
/// (`sppm::photon_estimate`). `Renderer::frame` and the merge of parts both
/// resolve a frame so.
pub fn photon_shares(
    splat: Splat,
    size: (u32, u32),
    passes: u32,
    stats: &[PixelStatistics],
    splats: &[SplatSum],
) -> Vec<[f32; 3]> {
    match splat {
        Splat::Direct => combine(size, passes, stats, splats),
        Splat::Off => stats
            .iter()
            .map(|s| super::sppm::photon_estimate(s, passes))
            .collect(),
    }
}

/// The photons' share of each pixel after `passes` passes: SPPM's estimate
/// G (`sppm::photon_estimate`) where the pixel has no light-tracing
/// estimate S in every pass, else G + w (S − G). The weight is the one that
/// would minimise the mix's error, (V_G + b²) / (V_S + V_G + b²), with G's
/// squared bias b² seen only where G and S lie apart beyond their noise
/// (SPLAT_BIAS_KAPPA), and where it is large (SPLAT_SPREAD_WEIGHT) taken
/// by every pixel within 1.5 gather radii (SPLAT_REACH_RADII): the photons a blurred line lends its
/// neighbours come back where the line's own pixel takes S, so the weight
/// must not fall off across them, or the mean rises
/// (docs/convergence/README.md has the rules tried).
///
/// Each half of the map's bins (`Photon::half`, each unbiased on its own,
/// at twice the variance) takes the weight the other half sets: a weight
/// set by the photons it weighs leans toward whichever way they happened to
/// fall (on a caustic line, the bright way).
pub fn combine(
    (width, height): (u32, u32),
    passes: u32,
    stats: &[PixelStatistics],
    splats: &[SplatSum],
) -> Vec<[f32; 3]> {
    let (w, h) = (width as usize, height as usize);
    let gathers: Vec<[f32; 3]> = stats
        .iter()
        .map(|s| super::sppm::photon_estimate(s, passes))
        .collect();
    let raw = [0, 1].map(|half| {
        let terms: Vec<Option<Terms>> = (0..w * h)
            .map(|i| Terms::of(&stats[i], &splats[i], gathers[i], half, passes))
            .collect();
        (0..w * h)
            .map(|i| raw_weight(&terms, (w, h), i))
            .collect::<Vec<f32>>()
    });
    let reaches: Vec<usize> = stats
        .iter()
        .zip(splats)
        .map(|(s, p)| reach(s.radius, p.footprint))
        .collect();
    let weights = raw.each_ref().map(|r| spread(r, (w, h), &reaches));
    (0..w * h)
        .map(|i| {
            let gather = gathers[i];
            let p = &splats[i];
            if !eligible(&stats[i], p, passes) {
                return gather;
            }
            let weight = [weights[0][i], weights[1][i]];
            let value = [p.value, p.other_value].map(|v| v.map(|c| 2.0 * c / passes as f32));
            [0, 1, 2].map(|c| {
                gather[c]
                    + 0.5 * weight[0] * (value[1][c] - gather[c])
                    + 0.5 * weight[1] * (value[0][c] - gather[c])
            })
        })
        .collect()
}

/// Whether a pixel has a light-tracing estimate to combine: its camera ray
/// met a diffuse surface first in every pass, and it has a radius.
fn eligible(s: &PixelStatistics, p: &SplatSum, passes: u32) -> bool {
    passes > 0 && p.direct_passes == passes && s.radius > 0.0
}

/// The pixels SPLAT_REACH_RADII gather radii span at a footprint, 1 to
/// SPLAT_MAX_REACH.
fn reach(radius: f32, footprint: f32) -> usize {
    (SPLAT_REACH_RADII * radius / footprint.sqrt())
        .ceil()
        .clamp(1.0, SPLAT_MAX_REACH as f32) as usize
}

/// Pixel i's weight from one half's terms (0 where it has none): G's bias
/// over its 3×3 neighbourhood as the squared distance of G from S beyond
/// their variances, counted only past SPLAT_BIAS_KAPPA standard deviations
/// of that sum (a mean of n squares of noise has a relative spread of
/// √(2/n)).
fn raw_weight(terms: &[Option<Terms>], (w, h): (usize, usize), i: usize) -> f32 {
    let Some(t) = &terms[i] else {
        return 0.0;
    };
    let (x, y) = (i % w, i / w);
    let (mut apart, mut noise, mut n) = (0.0f32, 0.0f32, 0.0f32);
    for ny in y.saturating_sub(1)..=(y + 1).min(h - 1) {
        for nx in x.saturating_sub(1)..=(x + 1).min(w - 1) {
            if let Some(u) = &terms[ny * w + nx] {
                apart += (u.gather - u.splat) * (u.gather - u.splat);
                noise += u.gather_variance + u.splat_variance;
                n += 1.0;
            }
        }
    }
    let threshold = noise * (1.0 + SPLAT_BIAS_KAPPA * (2.0 / n).sqrt());
    let bias2 = ((apart - threshold) / n).max(0.0);
    let total = t.splat_variance + t.gather_variance + bias2;
    if total > 0.0 {
        (t.gather_variance + bias2) / total
    } else {
        0.0
    }
}

/// Each pixel's own weight, or the largest of those of at least
/// SPLAT_SPREAD_WEIGHT within its reach (a square): only a bias that
/// outweighs the splat's noise spreads (spread, the weights of noise
/// alone add the splat's noise to gentle light). The rows' maxima for
/// each reach first, each from the last one's, then each pixel's column of
/// its own reach's: a few operations a pixel, not (2 reach + 1)².
fn spread(raw: &[f32], (w, h): (usize, usize), reaches: &[usize]) -> Vec<f32> {
    let spreading: Vec<f32> = raw
        .iter()
        .map(|&r| if r >= SPLAT_SPREAD_WEIGHT { r } else { 0.0 })
        .collect();
    let most = reaches.iter().copied().max().unwrap_or(1);
    let mut rows = vec![spreading.clone()];
    for reach in 1..=most {
        let before = &rows[reach - 1];
        let row_max: Vec<f32> = (0..w * h)
            .map(|i| {
                let x = i % w;
                let mut m = before[i];
                if x >= reach {
                    m = m.max(spreading[i - reach]);
                }
                if x + reach < w {
                    m = m.max(spreading[i + reach]);
                }
                m
            })
            .collect();
        rows.push(row_max);
    }
    (0..w * h)
        .map(|i| {
            let (x, y, reach) = (i % w, i / w, reaches[i]);
            (y.saturating_sub(reach)..=(y + reach).min(h - 1))
                .map(|ny| rows[reach][ny * w + x])
                .fold(raw[i], f32::max)
        })
        .collect()
}

/// One pixel's two estimates (their channels' mean, the splat's from one
/// half of the map, scaled to the whole) and their variances' estimates: a
/// sum of n photons of like power has a relative variance of 1/n; the
/// splat's is taken at the larger of the two values (where it has binned
/// few photons its own value says little).
struct Terms {
    gather: f32,
    splat: f32,
    gather_variance: f32,
    splat_variance: f32,
}

impl Terms {
    /// `gather`: the pixel's `sppm::photon_estimate`.
    fn of(
        s: &PixelStatistics,
        p: &SplatSum,
        gather: [f32; 3],
        half: usize,
        passes: u32,
    ) -> Option<Self> {
        if !eligible(s, p, passes) {
            return None;
        }
        let mean = |v: [f32; 3]| (v[0] + v[1] + v[2]) / 3.0;
        let gather = mean(gather);
        let (value, photons) = [(p.value, p.photons), (p.other_value, p.other_photons)][half];
        let splat = 2.0 * mean(value) / passes as f32;
        let larger = gather.max(splat);
        Some(Self {
            gather,
            splat,
            gather_variance: gather * gather / (s.photons + 1.0),
            splat_variance: larger * larger / (photons + 1.0),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stats(flux: f32, photons: f32, radius: f32) -> PixelStatistics {
        PixelStatistics {
            flux: [flux; 3],
            photons,
            radius,
            ..Default::default()
        }
    }

    /// Both halves at `value` (each half holds half the power and photons).
    fn splat(value: f32, photons: f32, passes: u32) -> SplatSum {
        let half = [0.5 * value * passes as f32; 3];
        SplatSum {
            value: half,
            photons: 0.5 * photons,
            other_value: half,
            other_photons: 0.5 * photons,
            direct_passes: passes,
            footprint: 0.01,
            ..Default::default()
        }
    }

    fn gather_value(s: &PixelStatistics, passes: u32) -> f32 {
        super::super::sppm::photon_estimate(s, passes)[0]
    }

    #[test]
    fn a_pixel_without_a_splat_every_pass_keeps_its_gather() {
        let s = [stats(1.0, 100.0, 0.1)];
        let mut p = [splat(50.0, 4.0, 3)];
        p[0].direct_passes = 2;
        let out = combine((1, 1), 3, &s, &p);
        assert_eq!(out[0][0], gather_value(&s[0], 3));
    }

    #[test]
    fn agreeing_estimates_lean_on_the_less_noisy() {
        // Both say the same: no bias seen, so the weight is the variances'.
        let s = vec![stats(1.0, 400.0, 0.1); 9];
        let g = gather_value(&s[0], 4);
        let p = vec![splat(g, 16.0, 4); 9];
        let out = combine((3, 3), 4, &s, &p);
        assert!((out[4][0] - g).abs() < 1e-6 * g);
    }

    #[test]
    fn a_gather_far_from_the_splat_gives_way_to_it() {
        // A line the gather blurs: its value a tenth of the splat's, far
        // beyond both noises, so the pixel takes mostly the splat.
        let s = vec![stats(1.0, 400.0, 0.1); 9];
        let g = gather_value(&s[0], 4);
        let p = vec![splat(10.0 * g, 400.0, 4); 9];
        let out = combine((3, 3), 4, &s, &p)[4][0];
        assert!(out > 9.5 * g && out <= 10.0 * g, "{out} {g}");
    }

    #[test]
    fn weights_spread_as_the_largest_within_each_reach() {
        let (w, h) = (23, 17);
        let mut state = 7u32;
        let mut next = || {
            state = crate::sampling::pcg_hash(state);
            state as f32 / u32::MAX as f32
        };
        let raw: Vec<f32> = (0..w * h).map(|_| next()).collect();
        let reaches: Vec<usize> = (0..w * h)
            .map(|_| 1 + (next() * 8.0) as usize % 8)
            .collect();
        let spread = spread(&raw, (w, h), &reaches);
        for i in 0..w * h {
            let (x, y, r) = ((i % w) as i64, (i / w) as i64, reaches[i] as i64);
            let mut want = raw[i];
            for ny in (y - r).max(0)..=(y + r).min(h as i64 - 1) {
                for nx in (x - r).max(0)..=(x + r).min(w as i64 - 1) {
                    let v = raw[(ny * w as i64 + nx) as usize];
                    if v >= SPLAT_SPREAD_WEIGHT {
                        want = want.max(v);
                    }
                }
            }
            assert_eq!(spread[i], want, "pixel {i}");
        }
    }

    #[test]
    fn bins_add_up_in_fixed_point_on_the_target_plane_only() {
        let camera = GpuCamera {
            origin: [0.0, 0.0, 1.0],
            kind: CAMERA_ORTHOGRAPHIC,
            forward: [0.0, 0.0, -1.0],
            half_width: 1.0,
            right: [1.0, 0.0, 0.0],
            half_height: 1.0,
            up: [0.0, 1.0, 0.0],
            _pad0: 0.0,
        };
        let target = SplatTarget {
            position: [0.5, 0.5, 0.0],
            direct: 1,
            normal: [0.0, 0.0, 1.0],
            footprint: 1.0,
            weight: [1.0; 3],
            _pad0: 0,
        };
        let down = crate::photon::encode_direction(Vec3::new(0.0, 0.0, -1.0));
        let photon = |x: f32, y: f32, z: f32| Photon {
            position: [x, y, z],
            flags: PHOTON_STORED,
            power: [0.25, 0.5, 1.0],
            direction: down,
        };
        // Pixel (1, 0) of a 2×2 image is x in [0, 1], y in [0, 1].
        let photons = [
            photon(0.5, 0.5, 0.0),
            photon(0.9, 0.1, 0.5),
            photon(0.9, 0.1, 2.0),
            photon(-0.5, 0.5, 0.0),
        ];
        let targets = [
            SplatTarget::default(),
            target,
            SplatTarget::default(),
            target,
        ];
        let sums = bin(&photons, &targets, &camera, (2, 2), 4.0);
        let both =
            |s: [([u64; 3], u32); 2]| ([0, 1, 2].map(|c| s[0].0[c] + s[1].0[c]), s[0].1 + s[1].1);
        assert_eq!(both(sums[1]), ([2, 4, 8], 2));
        assert_eq!(both(sums[0]), ([0; 3], 0));
    }
}
