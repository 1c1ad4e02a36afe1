//! Stochastic progressive photon mapping (Hachisuka & Jensen 2009) on the
//! host: the twin of glsl/sppm.glsl's update and of glsl/photon_gather.glsl's
//! first radius and first gather (tests hold the device to them), and each
//! pixel's photon share of the image, τ / (passes π R²).
//!
//! Each pixel keeps N (photons, fractional), R (radius) and τ (flux found
//! within R, rescaled to it) across passes. A pass finds M photons within R
//! at the pixel's visible point and gathers Φ there; then N' = N + αM,
//! R'² = R² N' / (N + M), τ' = (τ + Φ) R'² / R². Where photons arrive the
//! radius shrinks (the bias with it); where none do it stays.

use crate::abi::{PixelStatistics, SPPM_RADIUS_KAPPA, SPPM_RADIUS_STEPS};
use std::f32::consts::PI;

// glsl/photon_gather.glsl's first_scan counts each ring in an 8-bit field
// of three words.
const _: () = assert!(SPPM_RADIUS_STEPS <= 12);

/// `sppm_update`: the statistics after a pass that gathered `flux` within
/// `radius` and found `found` photons at the visible point.
pub fn update(
    s: PixelStatistics,
    radius: f32,
    flux: [f32; 3],
    found: f32,
    alpha: f32,
) -> PixelStatistics {
    let photons = s.photons + alpha * found;
    let shrink = if found > 0.0 {
        photons / (s.photons + found)
    } else {
        1.0
    };
    PixelStatistics {
        flux: [0, 1, 2].map(|c| (s.flux[c] + flux[c]) * shrink),
        photons,
        radius: radius * shrink.sqrt(),
        ..s
    }
}

/// `first_scan`'s radius: the ball grown while the light around the point looks
/// flat. From the squared distances of the photons within `eps` (those of
/// the half it picks from), the counts n_j within r_j = eps·2^(-j/2),
/// j < SPPM_RADIUS_STEPS. Going out from the smallest ball, the ring between
/// r_j and r_(j-1) has the ball's area, so where the density is flat both
/// counts are Poisson with one mean; the first ring whose count differs
/// from its ball's by more than κ √(n_ring + n_ball + 1) (κ =
/// SPPM_RADIUS_KAPPA) stops the growth, and its ball is the radius; eps if
/// none does. A caustic line or cusp next to the point stops it (a larger
/// ball would blur it, and a dim pixel beside a bright line would count the
/// line); flat light lets it grow to eps, with least noise.
pub fn first_radius(distances_squared: &[f32], eps: f32) -> f32 {
    ball_radius(first_ball(distances_squared, eps), eps)
}

/// The index j of `first_radius`'s ball, r_j = eps·2^(-j/2).
fn first_ball(distances_squared: &[f32], eps: f32) -> u32 {
    let within = |j: u32| {
        let ball2 = ball_radius2(j, eps);
        distances_squared.iter().filter(|&&d2| d2 < ball2).count() as f32
    };
    (1..SPPM_RADIUS_STEPS)
        .rev()
        .find(|&j| {
            let ball = within(j);
            let ring = within(j - 1) - ball;
            (ring - ball).abs() > SPPM_RADIUS_KAPPA * (ring + ball + 1.0).sqrt()
        })
        .unwrap_or(0)
}

/// Ball j's squared radius, eps²·2^-j (exact: a power of two's scaling).
fn ball_radius2(j: u32, eps: f32) -> f32 {
    eps * eps * (-(j as f32)).exp2()
}

fn ball_radius(j: u32, eps: f32) -> f32 {
    ball_radius2(j, eps).sqrt()
}

/// What SPPM's first pass gathers at a visible point (`first_scan`): the
/// pixel's radius is `first_radius` over one half of the map's photons
/// (`radius_half`); the other half's (`gather_half`) power within it, and
/// the first half's within the ball the other half's photons pick, scaled
/// to the pixel's disc (by the ratio of the two balls' areas). Every photon
/// is gathered by a radius its own half did not pick, which would lean
/// toward it, and the pass uses the whole map. Each slice holds one half's
/// photons within eps as (squared distance, power). Returns the radius, the
/// flux and the photons the statistics count (`update`'s `found`): the two
/// halves' mean, one half's worth, so that the radii shrink after the first
/// pass as when it gathered one half (counting both slowed the shrink, and
/// the view through the water, which the gather alone carries, lost at
/// every later pass).
pub fn first_gather(
    radius_half: &[(f32, [f32; 3])],
    gather_half: &[(f32, [f32; 3])],
    eps: f32,
) -> (f32, [f32; 3], f32) {
    let distances = |half: &[(f32, [f32; 3])]| half.iter().map(|p| p.0).collect::<Vec<_>>();
    let stop = first_ball(&distances(radius_half), eps);
    let other = first_ball(&distances(gather_half), eps);
    // Ball j's area is π eps² 2^-j.
    let scale = (other as f32 - stop as f32).exp2();
    let within = |half: &[(f32, [f32; 3])], j: u32| {
        let ball2 = ball_radius2(j, eps);
        let mut sum = ([0.0f32; 3], 0.0f32);
        for (d2, power) in half {
            if *d2 < ball2 {
                (0..3).for_each(|c| sum.0[c] += power[c]);
                sum.1 += 1.0;
            }
        }
        sum
    };
    let (gathered, found) = within(gather_half, stop);
    let (crossed, crossed_found) = within(radius_half, other);
    let flux = [0, 1, 2].map(|c| gathered[c] + scale * crossed[c]);
    (
        ball_radius(stop, eps),
        flux,
        0.5 * (found + scale * crossed_found),
    )
}

/// The photons' share of a pixel's value after `passes` passes (0 while it
/// has no radius: no visible point yet).
pub fn photon_estimate(s: &PixelStatistics, passes: u32) -> [f32; 3] {
    if s.radius <= 0.0 || passes == 0 {
        return [0.0; 3];
    }
    let scale = 1.0 / (passes as f32 * PI * s.radius * s.radius);
    s.flux.map(|c| c * scale)
}

#[cfg(test)]
mod tests {
    use super::*;

    const ALPHA: f32 = 2.0 / 3.0;

    fn fresh(radius: f32) -> PixelStatistics {
        PixelStatistics {
            radius,
            ..Default::default()
        }
    }

    #[test]
    fn a_pass_without_photons_keeps_the_radius_and_count() {
        let s = update(fresh(0.5), 0.5, [0.0; 3], 0.0, ALPHA);
        assert_eq!(s.radius, 0.5);
        assert_eq!(s.photons, 0.0);
    }

    #[test]
    fn the_estimate_of_one_pass_is_its_density_estimate() {
        // Φ within R over π R² whatever the shrink.
        let r = 0.2;
        let s = update(fresh(r), r, [3.0, 6.0, 9.0], 10.0, ALPHA);
        let e = photon_estimate(&s, 1);
        let want = 3.0 / (PI * r * r);
        assert!((e[0] - want).abs() < want * 1e-5, "{e:?} {want}");
        assert!(s.radius < r);
    }

    #[test]
    fn a_constant_density_stays_its_estimate_as_the_radius_shrinks() {
        // ρ power per unit area and photons per unit area each pass.
        let (power_density, photon_density) = (2.0f32, 400.0f32);
        let mut s = fresh(0.1);
        for pass in 1..=50 {
            let area = PI * s.radius * s.radius;
            let found = photon_density * area;
            let flux = [power_density * area; 3];
            s = update(s, s.radius, flux, found, ALPHA);
            let e = photon_estimate(&s, pass)[0];
            assert!(
                (e - power_density).abs() < 1e-3 * power_density,
                "pass {pass}: {e}"
            );
        }
        assert!(s.radius < 0.05, "{}", s.radius);
    }

    #[test]
    fn the_first_radius_grows_over_flat_light_and_stops_at_a_line() {
        let eps = 1.0;
        let smallest = eps * 0.5f32.powf((SPPM_RADIUS_STEPS - 1) as f32 / 2.0);
        // No photons: every ball agrees (density 0): eps.
        assert_eq!(first_radius(&[], eps), eps);
        // A uniform density: photons on a fine lattice over the unit disc.
        let mut flat = Vec::new();
        for i in -60..=60 {
            for j in -60..=60 {
                let d2 = (i * i + j * j) as f32 / 3600.0;
                if d2 < 1.0 {
                    flat.push(d2);
                }
            }
        }
        assert_eq!(first_radius(&flat, eps), eps);
        // The same with a bright spot inside the smallest ball: its ring
        // already differs, so the radius stays the smallest.
        let mut spot = flat.clone();
        spot.extend(std::iter::repeat_n(smallest * smallest * 0.25, 2000));
        assert!((first_radius(&spot, eps) - smallest).abs() < 1e-6);
        // A bright ring at half eps: the balls inside it grow, the one that
        // reaches it stops.
        let mut line = flat.clone();
        line.extend(std::iter::repeat_n(0.3, 2000));
        let r = first_radius(&line, eps);
        assert!(r * r < 0.3 && r * r >= 0.15, "{r}");
    }
}
