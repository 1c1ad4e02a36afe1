//! The renderer against physics: irradiance from a point light over a plane
//! (I·cosθ/r²), through a flat water surface (Fresnel transmittance times the
//! Jacobian of refraction), the power that reaches the floor, and the
//! density estimate's convergence (kernels, photon count and ε).
//!
//! Every case is seen by an orthographic camera looking straight down with
//! `--aov irradiance`, so a pixel is the irradiance E (W/m²) at the floor
//! point below its centre.

mod common;

use caustics::photon::Photon;
use caustics::reference::camera_ray;
use caustics::scene::Scene;
use caustics::{DirectLight, Kernel, Output, Renderer, Settings};
use common::flat_water::{self, INTENSITY, LIGHT_HEIGHT};
use common::validated;
use glam::Vec2;

const IOR: f64 = 1.33;
const SIDE: u32 = 48;

fn scene(floor: f32, water: bool) -> Scene {
    flat_water::scene(floor, water.then_some((IOR as f32).into()))
}

/// Settings for an irradiance map with ε given in metres.
fn settings(scene: &Scene, photon_side: u32, epsilon_m: f32, kernel: Kernel) -> Settings {
    Settings {
        photon_map_side: photon_side,
        size: caustics::render::ImageSize {
            width: SIDE,
            height: SIDE,
        },
        trace_depth: 1,
        gather_radius_fraction: epsilon_m / scene.size(),
        kernel,
        output: Output::Irradiance,
        ..Settings::paper()
    }
}

struct Measured {
    /// (floor point, gathered E averaged over channels) per pixel.
    pixels: Vec<(Vec2, f64)>,
    photons: Vec<Photon>,
}

fn measure(scene: &Scene, settings: &Settings) -> Measured {
    validated(|ctx| {
        let mut renderer = Renderer::new(ctx, scene, settings).unwrap();
        let frame = renderer.render().unwrap();
        let gpu = *renderer.gpu_scene();
        let pixels = (0..SIDE * SIDE)
            .map(|i| {
                let (origin, _) = camera_ray(&gpu, i % SIDE, i / SIDE, SIDE, SIDE);
                let e = frame.radiance[i as usize];
                (
                    Vec2::new(origin.x, origin.y),
                    (e[0] as f64 + e[1] as f64 + e[2] as f64) / 3.0,
                )
            })
            .collect();
        Measured {
            pixels,
            photons: renderer.photon_map().unwrap(),
        }
    })
}

/// Region means of measured and analytic E over a 3×3 grid of blocks of the
/// view: (block centre, measured, analytic).
fn region_means(m: &Measured, analytic: impl Fn(Vec2) -> f64) -> Vec<(Vec2, f64, f64)> {
    let block = SIDE / 3;
    let mut out = Vec::new();
    for by in 0..3 {
        for bx in 0..3 {
            let (mut sum, mut expected, mut centre) = (0.0, 0.0, Vec2::ZERO);
            for y in by * block..(by + 1) * block {
                for x in bx * block..(bx + 1) * block {
                    let (p, e) = m.pixels[(y * SIDE + x) as usize];
                    sum += e;
                    expected += analytic(p);
                    centre += p;
                }
            }
            let n = (block * block) as f64;
            out.push((centre / n as f32, sum / n, expected / n));
        }
    }
    out
}

fn assert_regions_within(regions: &[(Vec2, f64, f64)], tolerance: f64, what: &str) {
    for (centre, measured, expected) in regions {
        let error = (measured - expected).abs() / expected;
        println!("{what}: region at {centre}: measured {measured:.5}, analytic {expected:.5}, error {:.2} %", error * 100.0);
        assert!(
            error < tolerance,
            "{what}: region at {centre}: measured {measured}, analytic {expected} ({:.2} % off)",
            error * 100.0
        );
    }
}

/// E = I·cosθ/r² on the floor below a point light at height h: I·h/r³.
fn point_light_irradiance(p: Vec2) -> f64 {
    let (rho2, h) = ((p.length_squared()) as f64, LIGHT_HEIGHT);
    INTENSITY as f64 * h / (rho2 + h * h).powf(1.5)
}

fn flat_water_irradiance(p: Vec2) -> f64 {
    flat_water::flat_water_irradiance(p.length() as f64, IOR)
}

#[test]
fn point_light_over_a_plane_gives_i_cos_theta_over_r2() {
    // Photons stored at direct hits: the map alone must carry I·cosθ/r².
    let scene = scene(3.0, false);
    let s = Settings {
        direct: DirectLight::Photons,
        ..settings(&scene, 1024, 0.05, Kernel::Box)
    };
    let m = measure(&scene, &s);
    assert_regions_within(
        &region_means(&m, point_light_irradiance),
        0.02,
        "point light",
    );

    // The cone kernel converges to the same irradiance.
    let cone = measure(
        &scene,
        &Settings {
            kernel: Kernel::Cone,
            ..s.clone()
        },
    );
    let box_regions = region_means(&m, point_light_irradiance);
    let cone_regions = region_means(&cone, point_light_irradiance);
    assert_regions_within(&cone_regions, 0.02, "point light, cone kernel");
    for (b, c) in box_regions.iter().zip(&cone_regions) {
        let difference = (b.1 - c.1).abs() / b.1;
        assert!(
            difference < 0.02,
            "box {} vs cone {} at {}: {:.2} % apart",
            b.1,
            c.1,
            b.0,
            difference * 100.0
        );
    }
}

#[test]
fn shadow_rays_give_the_same_direct_irradiance() {
    // Without photons for direct light, the shadow-ray estimate is exact.
    let scene = scene(3.0, false);
    let m = measure(&scene, &settings(&scene, 16, 0.05, Kernel::Box));
    for (p, e) in &m.pixels {
        let expected = point_light_irradiance(*p);
        assert!(
            ((e - expected) / expected).abs() < 1e-4,
            "{p}: {e} vs {expected}"
        );
    }
}

#[test]
fn flat_water_floor_irradiance_and_power_match_fresnel_and_refraction() {
    let scene = scene(4.0, true);
    let s = settings(&scene, 1024, 0.05, Kernel::Box);
    let m = measure(&scene, &s);
    assert_regions_within(&region_means(&m, flat_water_irradiance), 0.02, "flat water");

    // Power: every photon that enters the water lands on the floor (the floor
    // reaches past the water's edge by more than depth·tanθ_t), so the stored
    // power is I·∫ T(θ) cosθ / r² dA over the water's square.
    let stored: f64 = m
        .photons
        .iter()
        .filter(|p| p.is_stored())
        .map(|p| p.power.iter().map(|&c| c as f64).sum::<f64>() / 3.0)
        .sum();
    let expected = flat_water::transmitted_power(IOR, 1200);
    let error = (stored - expected).abs() / expected;
    println!(
        "power on the floor: {stored:.5} W, expected {expected:.5} W, error {:.3} %",
        error * 100.0
    );
    assert!(error < 0.01, "stored {stored} W vs {expected} W");
}

#[test]
fn more_photons_and_a_smaller_radius_reduce_the_error() {
    let scene = scene(3.0, false);
    let rms_error = |side: u32, epsilon: f32| {
        let s = Settings {
            direct: DirectLight::Photons,
            ..settings(&scene, side, epsilon, Kernel::Box)
        };
        let m = measure(&scene, &s);
        let sum: f64 = m
            .pixels
            .iter()
            .map(|(p, e)| {
                let expected = point_light_irradiance(*p);
                ((e - expected) / expected).powi(2)
            })
            .sum();
        (sum / m.pixels.len() as f64).sqrt()
    };
    let coarse = rms_error(256, 0.1);
    let fine = rms_error(1024, 0.05);
    println!("rms error: 256² photons, ε 0.1 m: {coarse:.4}; 1024², ε 0.05 m: {fine:.4}");
    assert!(fine < 0.75 * coarse, "coarse {coarse}, fine {fine}");
    // Stratified emission (photon_trace.comp's emission_pair) took the
    // coarse error from 0.146 with independent directions to 0.047.
    assert!(
        coarse < 0.1,
        "coarse {coarse}: is the emission still stratified?"
    );
}
