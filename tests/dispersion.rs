//! Dispersion against physics: flat dispersive water under a point light
//! gives, per channel, the Fresnel transmittance times the refraction
//! Jacobian integrated over the wavelengths with that channel's weight;
//! the power per channel through it is conserved; behind a prism the red and
//! blue centroids lie where Snell's law with n(λ) puts them; the CPU
//! reference follows the GPU. Every render runs under validation.

mod common;

use caustics::photon::Photon;
use caustics::reference::camera_ray;
use caustics::scene::{Ior, Scene};
use caustics::spectrum::{spectral_weights, LAMBDA_MAX_NM, LAMBDA_MIN_NM};
use caustics::{Output, Renderer, Settings};
use common::flat_water;
use common::validated;
use glam::Vec2;

const SIDE: u32 = 48;
/// Wavelengths per spectrum bin in the analytic integrals.
const STEPS_PER_BIN: usize = 8;
const PASSES: u32 = 8;

fn water_scene() -> Scene {
    flat_water::scene(4.0, Some(Ior::named("water").unwrap()))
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

fn irradiance_settings(scene: &Scene) -> Settings {
    Settings {
        photon_map_side: 1024,
        size: caustics::render::ImageSize {
            width: SIDE,
            height: SIDE,
        },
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
                    let analytic =
                        spectral_mean(|l| flat_water::flat_water_irradiance(rho, water_ior(l)));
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
    let expected = spectral_mean(|lambda| flat_water::transmitted_power(water_ior(lambda), 300));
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

/// scenes/prism.toml's geometry, restated: the light, the slit and the
/// prism's five planes (outward normal, offset), and N-SF11's index.
const PRISM_LIGHT: [f64; 3] = [-1.0, 0.0, 0.13];
const SLIT_X: f64 = -0.4;
const SLIT_Z: (f64, f64) = (0.515, 0.525);
/// The slit's half length: its light never reaches the prism's end faces.
const SLIT_Y: f64 = 0.15;

fn prism_planes() -> Vec<([f64; 3], f64)> {
    let (s, c) = (3f64.sqrt() / 2.0, 0.5);
    // Faces through (∓0.15, 0.6) with normals (∓√3/2, 0, 1/2).
    vec![
        ([0.0, 0.0, -1.0], -0.6),
        ([-s, 0.0, c], -s * -0.15 + c * 0.6),
        ([s, 0.0, c], s * 0.15 + c * 0.6),
        ([0.0, -1.0, 0.0], 0.3),
        ([0.0, 1.0, 0.0], 0.3),
    ]
}

fn sf11_ior(lambda_nm: f64) -> f64 {
    let b = [1.73759695, 0.313747346, 1.89878101];
    let c = [0.013188707, 0.0623068142, 155.23629];
    let l2 = (lambda_nm * 1e-3).powi(2);
    (1.0 + (0..3).map(|i| b[i] * l2 / (l2 - c[i])).sum::<f64>()).sqrt()
}

type V = glam::DVec3;

/// Refraction of unit `d` at a surface with unit normal `n` facing the
/// incoming ray, index ratio `eta` = n_i / n_t: (direction, transmittance),
/// or None at total internal reflection.
fn refract(d: V, n: V, eta: f64) -> Option<(V, f64)> {
    let cos_i = -d.dot(n);
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i);
    if sin2_t >= 1.0 {
        return None;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let rs = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let rp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    let t = 1.0 - 0.5 * (rs * rs + rp * rp);
    Some((eta * d + (eta * cos_i - cos_t) * n, t))
}

/// Where a ray from the light through `slit` (a point in the slit) lands on
/// the floor after refracting into and out of the prism at index n, with
/// the product of the two transmittances; None if it misses or reflects.
fn through_prism(slit: V, n: f64) -> Option<(V, f64)> {
    let planes: Vec<(V, f64)> = prism_planes()
        .into_iter()
        .map(|(p, o)| (V::from(p), o))
        .collect();
    let origin = V::from(PRISM_LIGHT);
    let d = (slit - origin).normalize();
    // Entry: the latest entering plane, before the earliest leaving one.
    let (mut t_in, mut t_out, mut n_in) = (f64::NEG_INFINITY, f64::INFINITY, V::ZERO);
    for &(normal, offset) in &planes {
        let denom = normal.dot(d);
        let t = (offset - normal.dot(origin)) / denom;
        if denom < 0.0 && t > t_in {
            (t_in, n_in) = (t, normal);
        } else if denom > 0.0 && t < t_out {
            t_out = t;
        }
    }
    if t_in > t_out || t_in <= 0.0 {
        return None;
    }
    let p = origin + t_in * d;
    let (d, t1) = refract(d, n_in, 1.0 / n)?;
    // Exit: the first plane the inside ray leaves by.
    let (mut t_exit, mut n_exit) = (f64::INFINITY, V::ZERO);
    for &(normal, offset) in &planes {
        let denom = normal.dot(d);
        if denom > 0.0 {
            let t = (offset - normal.dot(p)) / denom;
            if t < t_exit {
                (t_exit, n_exit) = (t, normal);
            }
        }
    }
    let q = p + t_exit * d;
    let (d, t2) = refract(d, -n_exit, n)?;
    if d.z >= 0.0 {
        return None;
    }
    Some((q - (q.z / d.z) * d, t1 * t2))
}

/// The floor's window the spectrum's centre lands in: x within, |y| below.
const WINDOW_X: (f64, f64) = (0.5, 2.5);
const WINDOW_Y: f64 = 0.1;

#[test]
fn a_prism_puts_red_and_blue_where_snell_puts_them() {
    // Predicted: rays uniform in solid angle through the slit (a point's
    // share is cosθ/r² of its area), every wavelength of each channel's
    // weight, the two refractions' transmittance.
    let (ny, nz) = (400, 8);
    let (y_half, slit_height) = (SLIT_Y, SLIT_Z.1 - SLIT_Z.0);
    let light = V::from(PRISM_LIGHT);
    let mut sums = [(0.0f64, 0.0f64); 3];
    for iy in 0..ny {
        for iz in 0..nz {
            let slit = V::new(
                SLIT_X,
                -y_half + 2.0 * y_half * (iy as f64 + 0.5) / ny as f64,
                SLIT_Z.0 + slit_height * (iz as f64 + 0.5) / nz as f64,
            );
            let to = slit - light;
            let solid_angle = (to.x / to.length()) / to.length_squared();
            let weighted = |moment: bool| {
                spectral_mean(|lambda| match through_prism(slit, sf11_ior(lambda)) {
                    Some((p, t))
                        if (WINDOW_X.0..WINDOW_X.1).contains(&p.x) && p.y.abs() < WINDOW_Y =>
                    {
                        solid_angle * t * if moment { p.x } else { 1.0 }
                    }
                    _ => 0.0,
                })
            };
            let (mass, moment) = (weighted(false), weighted(true));
            for c in 0..3 {
                sums[c].0 += mass[c];
                sums[c].1 += moment[c];
            }
        }
    }
    let predicted: Vec<f64> = sums.iter().map(|(m, x)| x / m).collect();

    // Measured: the stored photons in the window, over a few seeds.
    let scene = common::scene_file("prism.toml");
    let mut measured = [(0.0f64, 0.0f64); 3];
    for seed in 1..=4 {
        let settings = Settings {
            photon_map_side: 1024,
            size: caustics::render::ImageSize {
                width: 32,
                height: 32,
            },
            seed,
            ..Settings::default()
        };
        let photons = validated(|ctx| {
            let mut renderer = Renderer::new(ctx, &scene, &settings).unwrap();
            renderer.render().unwrap();
            renderer.photon_map().unwrap()
        });
        for p in photons.iter().filter(|p| p.is_stored()) {
            let (x, y, z) = (
                p.position[0] as f64,
                p.position[1] as f64,
                p.position[2] as f64,
            );
            if z < 1e-3 && (WINDOW_X.0..WINDOW_X.1).contains(&x) && y.abs() < WINDOW_Y {
                for (sum, &power) in measured.iter_mut().zip(&p.power) {
                    sum.0 += power as f64;
                    sum.1 += power as f64 * x;
                }
            }
        }
    }
    let measured: Vec<f64> = measured.iter().map(|(m, x)| x / m).collect();
    let separation = (predicted[0] - predicted[2]).abs();
    for c in 0..3 {
        println!(
            "channel {c}: centroid x {:.5} m, Snell {:.5} m ({:.2} % of the red-blue separation {separation:.4} m)",
            measured[c],
            predicted[c],
            100.0 * (measured[c] - predicted[c]).abs() / separation
        );
    }
    assert!(separation > 0.02, "red and blue only {separation} m apart");
    for c in [0, 2] {
        assert!(
            (measured[c] - predicted[c]).abs() < 0.02 * separation,
            "channel {c}: {} vs {}",
            measured[c],
            predicted[c]
        );
    }
}
