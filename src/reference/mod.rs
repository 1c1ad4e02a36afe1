//! A CPU reference of both passes, line for line the GLSL of
//! `glsl/scene.glsl`, `glsl/photon_trace.comp` and pass 2 (`glsl/gather_*.comp`),
//! on the same `GpuScene` data and the same random numbers. Slow and simple;
//! tests hold the GPU to it.

use crate::abi::{GatherConstants, GatherParams, PhotonPassParams, KERNEL_CONE, OUTPUT_IRRADIANCE};
use crate::photon::{encode_direction, Photon, PhotonFate, SENTINEL_COORD};
use crate::scene::layout::*;
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

use crate::abi::{MARCH_MIN_STEP, ROOT_TOLERANCE, SKY_MAP_NONE, SURFACE_EPSILON, WAVELENGTH_SALT};
use crate::scene::sky_map;
const MARCH_STEPS: usize = crate::abi::MARCH_STEPS as usize;
const REFINE_STEPS: usize = crate::abi::REFINE_STEPS as usize;

pub use crate::sampling::Rng;
use crate::sampling::{ordered_sobol_2d, rng_init, sobol_2d};

mod gather;
mod mesh;
mod photon;
mod tracer;

pub use gather::*;
pub use photon::*;
pub use tracer::*;

use crate::scene::simulation::bspline_weights;
use crate::spectrum::{sample_wavelength, spectrum_bin};
const HEADER: usize = crate::abi::WATER_GRID_HEADER as usize;

/// `spectral_weight` in glsl/spectrum.glsl.
fn spectral_weight(scene: &GpuScene, lambda: f32) -> Vec3 {
    v3(scene.spectrum[spectrum_bin(lambda)].weight)
}

fn v3(a: [f32; 3]) -> Vec3 {
    Vec3::from(a)
}

/// Unpolarised Fresnel reflectance; `eta` = n_incident / n_transmitted.
pub fn fresnel_dielectric(cos_i: f32, eta: f32) -> f32 {
    let sin2_t = eta * eta * (1.0 - cos_i * cos_i).max(0.0);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).sqrt();
    let rs = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let rp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    0.5 * (rs * rs + rp * rp)
}

/// A dielectric interface as a ray meets it.
pub(super) struct Interface {
    /// Facing the incoming ray: the shading normal where it holds.
    pub(super) normal: Vec3,
    /// The geometric normal facing the incoming ray.
    pub(super) geometric: Vec3,
    /// n_incident / n_transmitted.
    pub(super) eta: f32,
    pub(super) reflectance: f32,
}

pub(super) fn facing_normal(d: Vec3, n: Vec3) -> Vec3 {
    if d.dot(n) < 0.0 {
        n
    } else {
        -n
    }
}

/// `shading_holds` in glsl/materials.glsl.
pub(super) fn shading_holds(d: Vec3, ng: Vec3, ns: Vec3, eta: f32) -> bool {
    if d.dot(ns) >= 0.0 || reflect(d, ns).dot(ng) <= 0.0 {
        return false;
    }
    if eta <= 0.0 {
        return true;
    }
    let t = refract(d, ns, eta);
    t == Vec3::ZERO || t.dot(ng) < 0.0
}

/// `mirror_normal` in glsl/materials.glsl.
pub(super) fn mirror_normal(d: Vec3, hit: &Hit) -> Vec3 {
    let (ng, ns) = if d.dot(hit.normal) < 0.0 {
        (hit.normal, hit.shading)
    } else {
        (-hit.normal, -hit.shading)
    };
    if shading_holds(d, ng, ns, 0.0) {
        ns
    } else {
        ng
    }
}

/// `diffuse_normal` in glsl/materials.glsl.
pub(super) fn diffuse_normal(d: Vec3, hit: &Hit) -> Vec3 {
    if d.dot(hit.normal) < 0.0 {
        hit.shading
    } else {
        -hit.shading
    }
}

/// `sun_ray_direction` in glsl/scene.glsl.
pub(super) fn sun_ray_direction(light: &GpuLight, u: Vec2) -> Vec3 {
    let cos_t = 1.0 - u.x * (1.0 - light.cone_cos);
    let sin_t = (1.0 - cos_t * cos_t).max(0.0).sqrt();
    let phi = 2.0 * PI * u.y;
    let (a, b) = (v3(light.edge_u).normalize(), v3(light.edge_v).normalize());
    (cos_t * v3(light.normal) + sin_t * (phi.cos() * a + phi.sin() * b)).normalize()
}

/// `escaped_radiance` in glsl/scene.glsl.
pub(super) fn escaped_radiance(tracer: &SceneTracer<'_>, d: Vec3) -> Vec3 {
    let scene = tracer.scene;
    let mut l = v3(scene.sky_radiance);
    for light in scene.lights() {
        if light.kind == LIGHT_SUN
            && light.cone_solid_angle > 0.0
            && -d.dot(v3(light.normal)) >= light.cone_cos
        {
            l += v3(light.emission) / light.cone_solid_angle;
        }
        if light.kind == LIGHT_SKY && light.map_texel != SKY_MAP_NONE {
            l += v3(light.emission) * sky_map::lookup(tracer.assets, light.map_texel, d).0;
        } else if light.kind == LIGHT_SKY && d.z > 0.0 {
            l += v3(light.emission);
        }
    }
    l
}

pub(super) fn reflect(d: Vec3, n: Vec3) -> Vec3 {
    d - 2.0 * n.dot(d) * n
}

/// GLSL's refract(I, N, eta).
pub(super) fn refract(d: Vec3, n: Vec3, eta: f32) -> Vec3 {
    let c = n.dot(d);
    let k = 1.0 - eta * eta * (1.0 - c * c);
    if k < 0.0 {
        Vec3::ZERO
    } else {
        eta * d - (eta * c + k.sqrt()) * n
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fresnel_limits() {
        // Normal incidence air → water: ((n − 1)/(n + 1))².
        let r0 = ((1.33f32 - 1.0) / (1.33 + 1.0)).powi(2);
        assert!((fresnel_dielectric(1.0, 1.0 / 1.33) - r0).abs() < 1e-6);
        // Grazing: total reflection; beyond the critical angle from inside: TIR.
        assert!((fresnel_dielectric(0.0, 1.0 / 1.33) - 1.0).abs() < 1e-6);
        assert_eq!(fresnel_dielectric(0.3, 1.33), 1.0);
    }

    #[test]
    fn rng_is_uniform_enough() {
        let mut rng = Rng::new(7, 3);
        let mean = (0..100_000).map(|_| rng.next_f32() as f64).sum::<f64>() / 100_000.0;
        assert!((mean - 0.5).abs() < 0.005, "{mean}");
    }
}
