//! The physics tests' setup, independent of the renderer: a point light
//! above a diffuse floor, optionally flat water between them, seen from
//! above by an orthographic camera; and the analytic floor irradiance
//! through the water (Fresnel transmittance times the Jacobian of
//! refraction) in f64.
#![allow(dead_code)]

use caustics::scene::{pool, Camera, Ior, Light, Material, Scene, Surface, Water};
use glam::{Vec2, Vec3};

pub const LIGHT_HEIGHT: f64 = 1.5;
pub const INTENSITY: f32 = 2.0; // W/sr
pub const WATER_HEIGHT: f64 = 0.5;
/// The camera sees [-VIEW, VIEW]² of the floor.
pub const VIEW: f32 = 1.2;

/// A diffuse floor over [-floor, floor]² at z = 0, a point light above the
/// origin, and with `water` flat water of that index over [-3, 3]² at
/// z = 0.5; no walls.
pub fn scene(floor: f32, water: Option<Ior>) -> Scene {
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
            shape: pool::floor(Vec2::splat(-floor), Vec2::splat(floor), 0.0),
            material: 0,
        }],
        water: water.map(|ior| Water {
            min: Vec2::splat(-3.0),
            max: Vec2::splat(3.0),
            rest_height: WATER_HEIGHT as f32,
            ior,
            waves: Vec::new(),
            simulation: None,
        }),
        ambient_irradiance: 0.0,
        sky_radiance: Vec3::ZERO,
    }
}

/// Unpolarised Fresnel reflectance from air into index `n` at incidence θ_i.
pub fn fresnel(theta_i: f64, n: f64) -> f64 {
    let (ci, st) = (theta_i.cos(), theta_i.sin() / n);
    let ct = (1.0 - st * st).sqrt();
    let rs = (ci - n * ct) / (ci + n * ct);
    let rp = (n * ci - ct) / (n * ci + ct);
    0.5 * (rs * rs + rp * rp)
}

/// Horizontal distance on the floor of the ray leaving the light at θ_i,
/// refracted by the flat surface of index `n`, and dρ/dθ_i.
fn refracted_landing(theta_i: f64, n: f64) -> (f64, f64) {
    let h1 = LIGHT_HEIGHT - WATER_HEIGHT;
    let theta_t = (theta_i.sin() / n).asin();
    let rho = h1 * theta_i.tan() + WATER_HEIGHT * theta_t.tan();
    let dtheta_t = theta_i.cos() / (n * theta_t.cos());
    let drho = h1 / theta_i.cos().powi(2) + WATER_HEIGHT / theta_t.cos().powi(2) * dtheta_t;
    (rho, drho)
}

/// Floor irradiance at distance ρ from below the light, under flat water of
/// index `n`: the flux I·T(θ_i)·dΩ spread over the floor area it lands on,
/// E = I·T·sinθ_i·dθ_i / (ρ·dρ).
pub fn flat_water_irradiance(rho: f64, n: f64) -> f64 {
    // ρ(θ_i) is increasing: bisect for θ_i.
    let (mut lo, mut hi) = (0.0f64, std::f64::consts::FRAC_PI_2 - 1e-6);
    for _ in 0..80 {
        let mid = 0.5 * (lo + hi);
        if refracted_landing(mid, n).0 < rho {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let theta_i = 0.5 * (lo + hi);
    let (_, drho) = refracted_landing(theta_i, n);
    INTENSITY as f64 * (1.0 - fresnel(theta_i, n)) * theta_i.sin() / (rho * drho)
}

/// I·∫ T(θ) cosθ / r² dA over the water's square: the power every photon
/// that enters the water brings to the floor.
pub fn transmitted_power(n: f64, cells: usize) -> f64 {
    let (half, h1) = (3.0f64, LIGHT_HEIGHT - WATER_HEIGHT);
    let cell = 2.0 * half / cells as f64;
    let mut transmitted = 0.0;
    for i in 0..cells {
        for j in 0..cells {
            let x = -half + (i as f64 + 0.5) * cell;
            let y = -half + (j as f64 + 0.5) * cell;
            let r2 = x * x + y * y + h1 * h1;
            let cos_theta = h1 / r2.sqrt();
            transmitted += (1.0 - fresnel(cos_theta.acos(), n)) * cos_theta / r2 * cell * cell;
        }
    }
    INTENSITY as f64 * transmitted
}
