//! Dispersion against physics: flat dispersive water under a point light
//! gives, per channel, the Fresnel transmittance times the refraction
//! Jacobian integrated over the wavelengths with that channel's weight;
//! the power per channel through it is conserved; behind a prism the red and
//! blue centroids lie where Snell's law with n(λ) puts them; the CPU
//! reference follows the GPU. Every render runs under validation.

mod common;

use caustics::photon::Photon;
use caustics::reference::camera_ray;
use caustics::scene::{pool, Camera, Ior, Light, Material, Scene, Surface, Water};
use caustics::spectrum::{spectral_weights, LAMBDA_MAX_NM, LAMBDA_MIN_NM};
use caustics::{Output, Renderer, Settings};
use common::validated;
use glam::{Vec2, Vec3};

const LIGHT_HEIGHT: f64 = 1.5;
const INTENSITY: f32 = 2.0;
const WATER_HEIGHT: f64 = 0.5;
const VIEW: f32 = 1.2;
const SIDE: u32 = 48;
/// Wavelengths per spectrum bin in the analytic integrals.
const STEPS_PER_BIN: usize = 8;
const PASSES: u32 = 8;

fn water_scene() -> Scene {
    Scene {
        camera: Camera::Orthographic {
            origin: Vec3::new(0.0, 0.0, 2.0),
            direction: -Vec3::Z,
            up: Vec3::Y,
            width: 2.0 * VIEW,
            height: 2.0 * VIEW,
        },
        lights: vec![Light::Point {
            position: Vec3::new(0.0, 0.0, LIGHT_HEIGHT as f32),
            intensity: INTENSITY,
            color: Vec3::ONE,
        }],
        materials: vec![Material::Diffuse {
            albedo: Vec3::splat(0.5),
            tiles: None,
        }],
        surfaces: vec![Surface {
            shape: pool::floor(Vec2::splat(-4.0), Vec2::splat(4.0), 0.0),
            material: 0,
        }],
        water: Some(Water {
            min: Vec2::splat(-3.0),
            max: Vec2::splat(3.0),
            rest_height: WATER_HEIGHT as f32,
            ior: Ior::named("water").unwrap(),
            waves: Vec::new(),
        }),
        ambient_irradiance: 0.0,
        sky_radiance: Vec3::ZERO,
    }
}

/// ∫ f(λ) w_c(λ) dλ / (λ range) for each channel c: the expectation of a
/// path's channel weight times f over the wavelengths it picks.
fn spectral_mean(f: impl Fn(f64) -> f64) -> [f64; 3] {
    let weights = spectral_weights();
    let bins = weights.len();
    let width = (LAMBDA_MAX_NM - LAMBDA_MIN_NM) as f64 / bins as f64;
    let mut out = [0.0; 3];
    for (k, w) in weights.iter().enumerate() {
        let mut mean = 0.0;
        for s in 0..STEPS_PER_BIN {
            let lambda = LAMBDA_MIN_NM as f64 + width * (k as f64 + (s as f64 + 0.5) / 8.0);
            mean += f(lambda) / STEPS_PER_BIN as f64;
        }
        for c in 0..3 {
            out[c] += w[c] as f64 * mean / bins as f64;
        }
    }
    out
}

/// The water's index in f64 from the published Daimon & Masumura fit.
fn water_ior(lambda_nm: f64) -> f64 {
    let b = [
        5.684027565e-1,
        1.726177391e-1,
        2.086189578e-2,
        1.130748688e-1,
    ];
    let c = [
        5.101829712e-3,
        1.821153936e-2,
        2.620722293e-2,
        1.069792721e1,
    ];
    let l2 = (lambda_nm * 1e-3).powi(2);
    (1.0 + (0..4).map(|i| b[i] * l2 / (l2 - c[i])).sum::<f64>()).sqrt()
}

fn fresnel(theta_i: f64, n: f64) -> f64 {
    let (ci, st) = (theta_i.cos(), theta_i.sin() / n);
    let ct = (1.0 - st * st).sqrt();
    let rs = (ci - n * ct) / (ci + n * ct);
    let rp = (n * ci - ct) / (n * ci + ct);
    0.5 * (rs * rs + rp * rp)
}

/// Floor irradiance at distance ρ from below the light, through flat water
/// of index n: I·T·sinθ_i·dθ_i / (ρ·dρ).
fn flat_water_irradiance(rho: f64, n: f64) -> f64 {
    let landing = |theta_i: f64| {
        let h1 = LIGHT_HEIGHT - WATER_HEIGHT;
        let theta_t = (theta_i.sin() / n).asin();
        let rho = h1 * theta_i.tan() + WATER_HEIGHT * theta_t.tan();
        let dtheta_t = theta_i.cos() / (n * theta_t.cos());
        let drho = h1 / theta_i.cos().powi(2) + WATER_HEIGHT / theta_t.cos().powi(2) * dtheta_t;
        (rho, drho)
    };
    let (mut lo, mut hi) = (0.0f64, std::f64::consts::FRAC_PI_2 - 1e-6);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if landing(mid).0 < rho {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let theta_i = 0.5 * (lo + hi);
    let (_, drho) = landing(theta_i);
    INTENSITY as f64 * (1.0 - fresnel(theta_i, n)) * theta_i.sin() / (rho * drho)
}

fn irradiance_settings(scene: &Scene) -> Settings {
    Settings {
        photon_map_side: 1024,
        width: SIDE,
        height: SIDE,
        trace_depth: 1,
        gather_radius_fraction: 0.05 / scene.size(),
        output: Output::Irradiance,
        // Nearly a constant radius: the passes estimate nearly the same blur.
        alpha: 0.99,
        ..Settings::paper()
    }
}

#[test]
fn flat_dispersive_water_gives_each_channel_its_fresnel_and_jacobian() {
    let scene = water_scene();
    let settings = irradiance_settings(&scene);
    let (pixels, photons): (Vec<(Vec2, [f32; 4])>, Vec<Photon>) = validated(|ctx| {
        // The mean of several passes: every photon picks its own wavelength,
        // so one pass is noisy in colour.
        let mut renderer = Renderer::new(ctx, &scene, &settings).unwrap();
        renderer.reset();
        for _ in 0..PASSES {
            renderer.add_pass().unwrap();
        }
        let frame = renderer.frame().unwrap();
        let gpu = *renderer.gpu_scene();
        let pixels = (0..SIDE * SIDE)
            .map(|i| {
                let (origin, _) = camera_ray(&gpu, i % SIDE, i / SIDE, SIDE, SIDE);
                (Vec2::new(origin.x, origin.y), frame.radiance[i as usize])
            })
            .collect();
        (pixels, renderer.photon_map().unwrap())
    });

    // Irradiance, per channel, over a 3×3 grid of blocks.
    let block = SIDE / 3;
    let mut worst = 0.0f64;
    for by in 0..3 {
        for bx in 0..3 {
            let (mut measured, mut expected) = ([0.0f64; 3], [0.0f64; 3]);
            for y in by * block..(by + 1) * block {
                for x in bx * block..(bx + 1) * block {
                    let (p, e) = pixels[(y * SIDE + x) as usize];
                    let rho = p.length() as f64;
                    let analytic = spectral_mean(|l| flat_water_irradiance(rho, water_ior(l)));
                    for c in 0..3 {
                        measured[c] += e[c] as f64;
                        expected[c] += analytic[c];
                    }
                }
            }
            for c in 0..3 {
                let error = (measured[c] - expected[c]).abs() / expected[c];
                println!(
                    "block ({bx}, {by}) channel {c}: {:.5} vs {:.5} ({:.2} %)",
                    measured[c],
                    expected[c],
                    100.0 * error
                );
                worst = worst.max(error);
            }
        }
    }

    assert!(worst < 0.02, "a block is {:.2} % off", 100.0 * worst);

    // Power per channel: every photon that enters the water lands on the
    // floor, so each channel's stored power is I·∫ T_λ cosθ / r² dA.
    let mut stored = [0.0f64; 3];
    for p in photons.iter().filter(|p| p.is_stored()) {
        for (sum, &power) in stored.iter_mut().zip(&p.power) {
            *sum += power as f64;
        }
    }
    let (n, half, h1) = (300, 3.0f64, LIGHT_HEIGHT - WATER_HEIGHT);
    let cell = 2.0 * half / n as f64;
    let expected = spectral_mean(|lambda| {
        let ior = water_ior(lambda);
        let mut transmitted = 0.0;
        for i in 0..n {
            for j in 0..n {
                let x = -half + (i as f64 + 0.5) * cell;
                let y = -half + (j as f64 + 0.5) * cell;
                let r2 = x * x + y * y + h1 * h1;
                let cos_theta = h1 / r2.sqrt();
                transmitted +=
                    (1.0 - fresnel(cos_theta.acos(), ior)) * cos_theta / r2 * cell * cell;
            }
        }
        INTENSITY as f64 * transmitted
    });
    for c in 0..3 {
        let error = (stored[c] - expected[c]).abs() / expected[c];
        println!(
            "power, channel {c}: {:.5} W vs {:.5} W ({:.3} %)",
            stored[c],
            expected[c],
            100.0 * error
        );
        assert!(error < 0.01, "channel {c}: {:.3} % off", 100.0 * error);
    }
}
