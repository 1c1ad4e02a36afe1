//! A CPU reference of pass 1, line for line the GLSL of `glsl/scene.glsl`
//! and `glsl/photon_trace.comp`, on the same `GpuScene` data and the same
//! random numbers. Slow and simple; tests hold the GPU to it.

use crate::photon::{Photon, PhotonFate, SENTINEL_COORD};
use crate::render::params::{GatherParams, PhotonPassParams};
use crate::scene::layout::LIGHT_RECT;
use crate::scene::GpuScene;
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

const SURFACE_EPSILON: f32 = 1.0e-4;
const MARCH_STEPS: usize = 160;
const BISECTION_STEPS: usize = 24;
const MARCH_MIN_STEP: f32 = 1.0e-3;

/// The PCG stream of `glsl/common.glsl`.
pub struct Rng(u32);

fn pcg_hash(v: u32) -> u32 {
    let state = v.wrapping_mul(747_796_405).wrapping_add(2_891_336_453);
    let word = ((state >> ((state >> 28) + 4)) ^ state).wrapping_mul(277_803_737);
    (word >> 22) ^ word
}

impl Rng {
    pub fn new(seed: u32, index: u32) -> Self {
        Rng(pcg_hash(index ^ pcg_hash(seed)))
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

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Material {
    Floor,
    Wall,
    Water,
}

#[derive(Clone, Copy, Debug)]
pub struct Hit {
    pub t: f32,
    pub position: Vec3,
    pub normal: Vec3,
    pub material: Material,
}

/// Ray queries against the scene, as the shaders do them.
pub struct SceneTracer<'a> {
    scene: &'a GpuScene,
}

impl<'a> SceneTracer<'a> {
    pub fn new(scene: &'a GpuScene) -> Self {
        Self { scene }
    }

    fn waves(&self) -> &[crate::scene::GpuWave] {
        &self.scene.waves[..self.scene.wave_count as usize]
    }

    pub fn water_height(&self, p: Vec2) -> f32 {
        let mut h = self.scene.water_rest_height;
        for w in self.waves() {
            h += w.amplitude * (w.kx * p.x + w.ky * p.y + w.phase).sin();
        }
        h
    }

    pub fn water_normal(&self, p: Vec2) -> Vec3 {
        let mut g = Vec2::ZERO;
        for w in self.waves() {
            g += w.amplitude * (w.kx * p.x + w.ky * p.y + w.phase).cos() * Vec2::new(w.kx, w.ky);
        }
        Vec3::new(-g.x, -g.y, 1.0).normalize()
    }

    fn phi(&self, p: Vec3) -> f32 {
        p.z - self.water_height(Vec2::new(p.x, p.y))
    }

    fn intersect_water(&self, o: Vec3, d: Vec3, t_max: f32) -> Option<f32> {
        let s = self.scene;
        let reach = s.water_amplitude_sum + 1.0e-4;
        let lo = Vec3::new(
            -s.pool_half_size,
            -s.pool_half_size,
            s.water_rest_height - reach,
        );
        let hi = Vec3::new(
            s.pool_half_size,
            s.pool_half_size,
            s.water_rest_height + reach,
        );
        let inv = d.recip();
        let (t0v, t1v) = ((lo - o) * inv, (hi - o) * inv);
        let (tmin, tmax) = (t0v.min(t1v), t0v.max(t1v));
        let mut t0 = tmin.max_element().max(0.0);
        let t_end = tmax.min_element().min(t_max);
        if t0 >= t_end {
            return None;
        }
        let lipschitz = d.z.abs() + s.water_slope_bound * Vec2::new(d.x, d.y).length();
        let mut f0 = self.phi(o + t0 * d);
        for _ in 0..MARCH_STEPS {
            let mut t1 = (t0 + (f0.abs() / lipschitz).max(MARCH_MIN_STEP)).min(t_end);
            let f1 = self.phi(o + t1 * d);
            if (f0 > 0.0) != (f1 > 0.0) {
                for _ in 0..BISECTION_STEPS {
                    let tm = 0.5 * (t0 + t1);
                    let fm = self.phi(o + tm * d);
                    if (fm > 0.0) == (f0 > 0.0) {
                        t0 = tm;
                        f0 = fm;
                    } else {
                        t1 = tm;
                    }
                }
                let t = 0.5 * (t0 + t1);
                return (t > 0.0).then_some(t);
            }
            if t1 >= t_end {
                return None;
            }
            t0 = t1;
            f0 = f1;
        }
        None
    }

    #[allow(clippy::too_many_arguments)]
    fn intersect_plane(
        o: Vec3,
        d: Vec3,
        axis: usize,
        value: f32,
        lo: Vec2,
        hi: Vec2,
        material: Material,
        hit: &mut Option<Hit>,
        t_best: &mut f32,
    ) {
        if d[axis].abs() < 1.0e-12 {
            return;
        }
        let t = (value - o[axis]) / d[axis];
        if t <= 0.0 || t >= *t_best {
            return;
        }
        let p = o + t * d;
        let q = Vec2::new(p[(axis + 1) % 3], p[(axis + 2) % 3]);
        if q.x < lo.x || q.y < lo.y || q.x > hi.x || q.y > hi.y {
            return;
        }
        let mut n = Vec3::ZERO;
        n[axis] = if d[axis] > 0.0 { -1.0 } else { 1.0 };
        *t_best = t;
        *hit = Some(Hit {
            t,
            position: p,
            normal: n,
            material,
        });
    }

    pub fn intersect(&self, o: Vec3, d: Vec3, t_max: f32) -> Option<Hit> {
        let s = self.scene.pool_half_size;
        let top = self.scene.wall_height;
        let mut hit = None;
        let mut t = t_max;
        let planes = [
            (2, 0.0, Vec2::new(-s, -s), Vec2::new(s, s), Material::Floor),
            (0, -s, Vec2::new(-s, 0.0), Vec2::new(s, top), Material::Wall),
            (0, s, Vec2::new(-s, 0.0), Vec2::new(s, top), Material::Wall),
            (1, -s, Vec2::new(0.0, -s), Vec2::new(top, s), Material::Wall),
            (1, s, Vec2::new(0.0, -s), Vec2::new(top, s), Material::Wall),
        ];
        for (axis, value, lo, hi, material) in planes {
            Self::intersect_plane(o, d, axis, value, lo, hi, material, &mut hit, &mut t);
        }
        if let Some(tw) = self.intersect_water(o, d, t) {
            let p = o + tw * d;
            hit = Some(Hit {
                t: tw,
                position: p,
                normal: self.water_normal(Vec2::new(p.x, p.y)),
                material: Material::Water,
            });
        }
        hit
    }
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

/// The water interface as a ray along `d` meets it (`water_interface` in
/// glsl/scene.glsl); `up_normal` points into the air.
struct Interface {
    /// Facing the incoming ray.
    normal: Vec3,
    /// n_incident / n_transmitted.
    eta: f32,
    reflectance: f32,
}

fn water_interface(d: Vec3, up_normal: Vec3, ior: f32) -> Interface {
    let from_air = d.dot(up_normal) < 0.0;
    let normal = if from_air { up_normal } else { -up_normal };
    let eta = if from_air { 1.0 / ior } else { ior };
    let cos_i = (-d.dot(normal)).clamp(0.0, 1.0);
    Interface {
        normal,
        eta,
        reflectance: fresnel_dielectric(cos_i, eta),
    }
}

fn reflect(d: Vec3, n: Vec3) -> Vec3 {
    d - 2.0 * n.dot(d) * n
}

/// GLSL's refract(I, N, eta).
fn refract(d: Vec3, n: Vec3, eta: f32) -> Vec3 {
    let c = n.dot(d);
    let k = 1.0 - eta * eta * (1.0 - c * c);
    if k < 0.0 {
        Vec3::ZERO
    } else {
        eta * d - (eta * c + k.sqrt()) * n
    }
}

fn cosine_hemisphere(n: Vec3, u: f32, v: f32) -> Vec3 {
    let r = u.sqrt();
    let a = 2.0 * PI * v;
    let t = if n.x.abs() < 0.9 {
        n.cross(Vec3::X)
    } else {
        n.cross(Vec3::Y)
    }
    .normalize();
    let b = n.cross(t);
    (r * a.cos() * t + r * a.sin() * b + (1.0 - u).max(0.0).sqrt() * n).normalize()
}

fn uniform_sphere(u: f32, v: f32) -> Vec3 {
    let z = 1.0 - 2.0 * u;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let a = 2.0 * PI * v;
    Vec3::new(r * a.cos(), r * a.sin(), z)
}

/// Photon `index` of pass 1, as the GPU traces it.
pub fn trace_photon(scene: &GpuScene, params: &PhotonPassParams, index: u32) -> Photon {
    let tracer = SceneTracer::new(scene);
    let mut rng = Rng::new(params.seed, index);
    let light = &scene.light;
    let (u0, u1) = (rng.next_f32(), rng.next_f32());
    let (mut origin, mut dir) = if light.kind == LIGHT_RECT {
        let (u2, u3) = (rng.next_f32(), rng.next_f32());
        let origin = Vec3::from(light.position)
            + (u0 - 0.5) * Vec3::from(light.edge_u)
            + (u1 - 0.5) * Vec3::from(light.edge_v);
        (origin, cosine_hemisphere(Vec3::from(light.normal), u2, u3))
    } else {
        (Vec3::from(light.position), uniform_sphere(u0, u1))
    };
    let finish = |fate: PhotonFate, position: Vec3, direction: Vec3| {
        let stored = fate == PhotonFate::Stored;
        Photon {
            position: if stored {
                position.into()
            } else {
                [SENTINEL_COORD; 3]
            },
            flags: fate as u32,
            direction: direction.into(),
            power: if stored { params.photon_power } else { 0.0 },
        }
    };
    let mut specular = false;
    for _ in 0..params.max_bounces {
        let Some(hit) = tracer.intersect(origin, dir, 1.0e30) else {
            return finish(PhotonFate::Escaped, origin, dir);
        };
        if hit.material == Material::Water {
            let Interface {
                normal,
                eta,
                reflectance,
            } = water_interface(dir, hit.normal, scene.water_ior);
            if rng.next_f32() < reflectance {
                dir = reflect(dir, normal);
                origin = hit.position + SURFACE_EPSILON * normal;
            } else {
                dir = refract(dir, normal, eta).normalize();
                origin = hit.position - SURFACE_EPSILON * normal;
            }
            specular = true;
            continue;
        }
        let fate = if specular {
            PhotonFate::Stored
        } else {
            PhotonFate::Direct
        };
        return finish(fate, hit.position, dir);
    }
    finish(PhotonFate::Exhausted, origin, dir)
}

/// The whole map, slot `i` = photon `i`.
pub fn trace_photon_map(scene: &GpuScene, params: &PhotonPassParams) -> Vec<Photon> {
    let count = params.map_side * params.map_side;
    (0..count).map(|i| trace_photon(scene, params, i)).collect()
}

fn diffuse_albedo(scene: &GpuScene, hit: &Hit) -> Vec3 {
    if hit.material == Material::Wall {
        return scene.wall_albedo.into();
    }
    let cell = Vec2::new(hit.position.x, hit.position.y) / scene.tile_size;
    let f = cell - cell.floor();
    let edge = scene.grout_width / scene.tile_size;
    if f.x < edge * 0.5 || f.y < edge * 0.5 || f.x > 1.0 - edge * 0.5 || f.y > 1.0 - edge * 0.5 {
        return scene.grout_albedo.into();
    }
    let c = cell.floor();
    if ((c.x as i32 + c.y as i32) & 1) == 0 {
        scene.tile_albedo_a.into()
    } else {
        scene.tile_albedo_b.into()
    }
}

/// Pass 2 on the CPU: the image `glsl/gather_trace.comp` computes from the
/// photon slots `photons[..params.photon_count]`, scanned in full (the
/// naive gather; the sorted one must give the same).
pub fn render_image(scene: &GpuScene, params: &GatherParams, photons: &[Photon]) -> Vec<[f32; 4]> {
    let tracer = SceneTracer::new(scene);
    let photons = &photons[..params.photon_count as usize];
    let radius = params.gather_radius;
    let gather = |p: Vec3, n: Vec3| -> f32 {
        let found = photons
            .iter()
            .filter(|ph| {
                let d = Vec3::from(ph.position) - p;
                ph.is_stored()
                    && d.dot(d) < radius * radius
                    && Vec3::from(ph.direction).dot(n) < 0.0
            })
            .count();
        params.photon_power * found as f32 / (PI * radius * radius)
    };
    let visible = |from: Vec3, to: Vec3| {
        let d = to - from;
        let dist = d.length();
        tracer
            .intersect(from, d / dist, dist * (1.0 - 1.0e-4))
            .is_none()
    };
    let light = &scene.light;
    let direct = |p: Vec3, n: Vec3| -> f32 {
        let from = p + SURFACE_EPSILON * n;
        let light_pos = Vec3::from(light.position);
        if light.kind != LIGHT_RECT {
            let to_light = light_pos - p;
            let r2 = to_light.dot(to_light);
            let cos_theta = n.dot(to_light) / r2.sqrt();
            if cos_theta <= 0.0 || !visible(from, light_pos) {
                return 0.0;
            }
            return light.power / (4.0 * PI) * cos_theta / r2;
        }
        let (eu, ev) = (Vec3::from(light.edge_u), Vec3::from(light.edge_v));
        let area = eu.cross(ev).length();
        let radiance = light.power / (PI * area);
        let samples = RECT_LIGHT_SAMPLES;
        let mut e = 0.0;
        for i in 0..samples {
            for j in 0..samples {
                let s = (Vec2::new(i as f32, j as f32) + 0.5) / samples as f32 - 0.5;
                let q = light_pos + s.x * eu + s.y * ev;
                let w = q - p;
                let r2 = w.dot(w);
                let w = w / r2.sqrt();
                let (cos_p, cos_l) = (n.dot(w), -Vec3::from(light.normal).dot(w));
                if cos_p > 0.0 && cos_l > 0.0 && visible(from, q) {
                    e += radiance * cos_p * cos_l / r2;
                }
            }
        }
        e * area / (samples * samples) as f32
    };
    let trace = |origin: Vec3, dir: Vec3| -> Vec3 {
        let mut stack = vec![(origin, dir, Vec3::ONE, 0u32)];
        let mut radiance = Vec3::ZERO;
        while let Some((o, d, weight, level)) = stack.pop() {
            let Some(hit) = tracer.intersect(o, d, 1.0e30) else {
                radiance += weight * Vec3::from(scene.sky_radiance);
                continue;
            };
            if hit.material == Material::Water {
                if level >= params.trace_depth {
                    continue;
                }
                let Interface {
                    normal,
                    eta,
                    reflectance: reflected,
                } = water_interface(d, hit.normal, scene.water_ior);
                let rw = weight * reflected;
                // Same stack discipline as the shader: reflection pushed first.
                if rw.max_element() > MIN_PATH_WEIGHT && stack.len() < STACK_SIZE {
                    stack.push((
                        hit.position + SURFACE_EPSILON * normal,
                        reflect(d, normal),
                        rw,
                        level + 1,
                    ));
                }
                if reflected < 1.0 {
                    let tw = weight * (1.0 - reflected) * eta * eta;
                    if tw.max_element() > MIN_PATH_WEIGHT && stack.len() < STACK_SIZE {
                        let t = refract(d, normal, eta).normalize();
                        stack.push((hit.position - SURFACE_EPSILON * normal, t, tw, level + 1));
                    }
                }
                continue;
            }
            let albedo = diffuse_albedo(scene, &hit);
            let irradiance = direct(hit.position, hit.normal) + gather(hit.position, hit.normal);
            radiance += weight * albedo / PI
                * (irradiance * Vec3::from(light.color) + scene.ambient_irradiance);
        }
        radiance
    };
    let cam = &scene.camera;
    let (width, height) = (params.width, params.height);
    let mut image = Vec::with_capacity((width * height) as usize);
    for y in 0..height {
        for x in 0..width {
            let ndc = (Vec2::new(x as f32, y as f32) + 0.5)
                / Vec2::new(width as f32, height as f32)
                * 2.0
                - 1.0;
            let dir = (Vec3::from(cam.forward)
                + ndc.x * cam.tan_half_fov_y * cam.aspect * Vec3::from(cam.right)
                - ndc.y * cam.tan_half_fov_y * Vec3::from(cam.up))
            .normalize();
            let l = trace(cam.origin.into(), dir);
            image.push([l.x, l.y, l.z, 1.0]);
        }
    }
    image
}

const RECT_LIGHT_SAMPLES: u32 = 4;
const STACK_SIZE: usize = 8;
const MIN_PATH_WEIGHT: f32 = 1.0e-4;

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
