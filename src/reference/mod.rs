//! A CPU reference of both passes, line for line the GLSL of
//! `glsl/scene.glsl`, `glsl/photon_trace.comp` and pass 2 (`glsl/gather_*.comp`),
//! on the same `GpuScene` data and the same random numbers. Slow and simple;
//! tests hold the GPU to it.

use crate::photon::{encode_direction, Photon, PhotonFate, SENTINEL_COORD};
use crate::render::params::{
    GatherConstants, GatherParams, PhotonPassParams, KERNEL_CONE, OUTPUT_IRRADIANCE,
};
use crate::scene::layout::*;
use glam::{Vec2, Vec3};
use std::f32::consts::PI;

use crate::abi::{MARCH_MIN_STEP, ROOT_TOLERANCE, SURFACE_EPSILON};
const MARCH_STEPS: usize = crate::abi::MARCH_STEPS as usize;
const REFINE_STEPS: usize = crate::abi::REFINE_STEPS as usize;

pub use crate::sampling::Rng;
use crate::sampling::{rng_init, sobol_2d};

/// What a ray hit: a material of the scene, or the water.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum HitMaterial {
    Index(u32),
    Water,
}

#[derive(Clone, Copy, Debug)]
pub struct Hit {
    pub t: f32,
    pub position: Vec3,
    /// Geometric: outward for boxes and spheres, up for water.
    pub normal: Vec3,
    pub material: HitMaterial,
}

/// Ray queries against the scene, as the shaders do them.
pub struct SceneTracer<'a> {
    scene: &'a GpuScene,
}

fn v3(a: [f32; 3]) -> Vec3 {
    Vec3::from(a)
}

/// Slab test against the box [lo, hi]: the ray's (t_enter, t_exit).
fn box_interval(o: Vec3, d: Vec3, lo: Vec3, hi: Vec3) -> (f32, f32) {
    let inv = d.recip();
    let (t0, t1) = ((lo - o) * inv, (hi - o) * inv);
    (t0.min(t1).max_element(), t0.max(t1).min_element())
}

impl<'a> SceneTracer<'a> {
    pub fn new(scene: &'a GpuScene) -> Self {
        Self { scene }
    }

    pub fn water_height(&self, p: Vec2) -> f32 {
        let mut h = self.scene.water_rest_height;
        for w in self.scene.waves() {
            h += w.amplitude * (w.kx * p.x + w.ky * p.y + w.phase).sin();
        }
        h
    }

    pub fn water_normal(&self, p: Vec2) -> Vec3 {
        let mut g = Vec2::ZERO;
        for w in self.scene.waves() {
            g += w.amplitude * (w.kx * p.x + w.ky * p.y + w.phase).cos() * Vec2::new(w.kx, w.ky);
        }
        Vec3::new(-g.x, -g.y, 1.0).normalize()
    }

    fn phi(&self, p: Vec3) -> f32 {
        p.z - self.water_height(Vec2::new(p.x, p.y))
    }

    /// `water_span` in glsl/scene.glsl.
    fn water_span(&self, o: Vec3, d: Vec3, t_max: f32) -> (f32, f32) {
        let s = self.scene;
        let reach = s.water_amplitude_sum + 1.0e-4;
        let lo = Vec2::from(s.water_min).extend(s.water_rest_height - reach);
        let hi = Vec2::from(s.water_max).extend(s.water_rest_height + reach);
        let (enter, exit) = box_interval(o, d, lo, hi);
        (enter.max(0.0), exit.min(t_max))
    }

    /// The refinement of `water_root` in glsl/scene.glsl: Illinois regula
    /// falsi. (The shader runs the march and the refinement in one loop; the
    /// phi it evaluates, and in what order, are the same as here.)
    fn refine_root(
        &self,
        o: Vec3,
        d: Vec3,
        mut t0: f32,
        mut f0: f32,
        mut t1: f32,
        mut f1: f32,
    ) -> f32 {
        let mut side = 0;
        let mut t = t0;
        for _ in 0..REFINE_STEPS {
            t = (t0 * f1 - t1 * f0) / (f1 - f0);
            let f = self.phi(o + t * d);
            if f.abs() < ROOT_TOLERANCE {
                break;
            }
            if (f > 0.0) == (f1 > 0.0) {
                t1 = t;
                f1 = f;
                if side == -1 {
                    f0 *= 0.5;
                }
                side = -1;
            } else {
                t0 = t;
                f0 = f;
                if side == 1 {
                    f1 *= 0.5;
                }
                side = 1;
            }
        }
        t
    }

    /// The march of `water_root` in glsl/scene.glsl: the first stretch of
    /// `span` where phi changes sign, as (t0, f0, t1, f1).
    fn water_bracket(
        &self,
        o: Vec3,
        d: Vec3,
        (mut t0, t_end): (f32, f32),
        any_crossing: bool,
    ) -> Option<(f32, f32, f32, f32)> {
        let slope = self.scene.water_slope_bound * Vec2::new(d.x, d.y).length();
        let monotonic = d.z.abs() > slope;
        let lipschitz = d.z.abs() + slope;
        let mut f0 = self.phi(o + t0 * d);
        if monotonic && (f0 > 0.0) == (d.z > 0.0) {
            return None; // phi only moves away from zero (a ray leaving the surface)
        }
        let mut to_end = monotonic || any_crossing;
        for _ in 0..MARCH_STEPS {
            let t1 = if to_end {
                t_end
            } else {
                (t0 + (f0.abs() / lipschitz).max(MARCH_MIN_STEP)).min(t_end)
            };
            let f1 = self.phi(o + t1 * d);
            if (f0 > 0.0) != (f1 > 0.0) {
                return Some((t0, f0, t1, f1));
            }
            if monotonic || (t1 >= t_end && !to_end) {
                return None;
            }
            if !to_end {
                t0 = t1;
                f0 = f1;
            }
            to_end = false;
        }
        None
    }

    /// `intersect_water` in glsl/scene.glsl.
    fn intersect_water(&self, o: Vec3, d: Vec3, t_max: f32) -> Option<f32> {
        if self.scene.has_water == 0 {
            return None;
        }
        let span = self.water_span(o, d, t_max);
        if span.0 >= span.1 {
            return None;
        }
        let (t0, f0, t1, f1) = self.water_bracket(o, d, span, false)?;
        let t = self.refine_root(o, d, t0, f0, t1, f1);
        (t > 0.0).then_some(t)
    }

    /// `water_occludes` in glsl/scene.glsl.
    fn water_occludes(&self, o: Vec3, d: Vec3, t_max: f32) -> bool {
        let s = self.scene;
        if s.has_water == 0 {
            return false;
        }
        let (t0, t1) = self.water_span(o, d, t_max);
        if t0 >= t1 {
            return false;
        }
        let reach = s.water_amplitude_sum + 0.5e-4;
        let (z0, z1) = (o.z + t0 * d.z, o.z + t1 * d.z);
        let bottom = s.water_rest_height - reach;
        let top = s.water_rest_height + reach;
        if z0.min(z1) <= bottom && z0.max(z1) >= top {
            return true;
        }
        self.water_bracket(o, d, (t0, t1), true).is_some()
    }

    /// `occluded` in glsl/scene.glsl: anything on the segment (shadow rays).
    pub fn occluded(&self, from: Vec3, to: Vec3) -> bool {
        let d = to - from;
        let dist = d.length();
        let d = d / dist;
        let t_max = dist * (1.0 - 1.0e-4);
        self.water_occludes(from, d, t_max)
            || self
                .scene
                .primitives()
                .iter()
                .any(|p| Self::intersect_primitive(p, from, d, t_max).is_some())
    }

    /// `intersect_primitive` in glsl/scene.glsl: (t, geometric normal).
    fn intersect_primitive(
        prim: &GpuPrimitive,
        o: Vec3,
        d: Vec3,
        t_best: f32,
    ) -> Option<(f32, Vec3)> {
        let (a, b, c, normal) = (v3(prim.a), v3(prim.b), v3(prim.c), v3(prim.n));
        match prim.shape {
            SHAPE_RECT | SHAPE_PLANE => {
                let denom = d.dot(normal);
                if denom.abs() < 1.0e-12 {
                    return None;
                }
                let th = (a - o).dot(normal) / denom;
                if th <= 0.0 || th >= t_best {
                    return None;
                }
                if prim.shape == SHAPE_RECT {
                    let q = o + th * d - a;
                    let (u, v) = (q.dot(b), q.dot(c));
                    if u.abs() > 0.5 || v.abs() > 0.5 {
                        return None;
                    }
                }
                Some((th, normal))
            }
            SHAPE_BOX => {
                let (enter, exit) = box_interval(o, d, a, b);
                if enter > exit {
                    return None;
                }
                let th = if enter > 0.0 { enter } else { exit };
                if th <= 0.0 || th >= t_best {
                    return None;
                }
                let p = o + th * d;
                let rel = (p - 0.5 * (a + b)) / (0.5 * (b - a));
                let r = rel.abs();
                let axis = if r.x >= r.y && r.x >= r.z {
                    0
                } else if r.y >= r.z {
                    1
                } else {
                    2
                };
                let mut n = Vec3::ZERO;
                n[axis] = if rel[axis] >= 0.0 { 1.0 } else { -1.0 };
                Some((th, n))
            }
            _ => {
                let oc = o - a;
                let bb = oc.dot(d);
                let cc = oc.dot(oc) - prim.radius * prim.radius;
                let disc = bb * bb - cc;
                if disc < 0.0 {
                    return None;
                }
                let s = disc.sqrt();
                let th = if -bb - s > 0.0 { -bb - s } else { -bb + s };
                if th <= 0.0 || th >= t_best {
                    return None;
                }
                Some((th, (o + th * d - a) / prim.radius))
            }
        }
    }

    pub fn intersect(&self, o: Vec3, d: Vec3, t_max: f32) -> Option<Hit> {
        let mut t = t_max;
        let mut found: Option<(Vec3, HitMaterial)> = None;
        for prim in self.scene.primitives() {
            if let Some((th, n)) = Self::intersect_primitive(prim, o, d, t) {
                t = th;
                found = Some((n, HitMaterial::Index(prim.material)));
            }
        }
        if let Some(tw) = self.intersect_water(o, d, t) {
            t = tw;
            found = Some((Vec3::Z, HitMaterial::Water));
        }
        let (mut normal, material) = found?;
        let position = o + t * d;
        if material == HitMaterial::Water {
            normal = self.water_normal(Vec2::new(position.x, position.y));
        }
        Some(Hit {
            t,
            position,
            normal,
            material,
        })
    }

    fn material(&self, hit: &Hit) -> Option<&GpuMaterial> {
        match hit.material {
            HitMaterial::Index(i) => Some(&self.scene.materials[i as usize]),
            HitMaterial::Water => None,
        }
    }

    fn material_kind(&self, hit: &Hit) -> u32 {
        self.material(hit).map_or(MATERIAL_DIELECTRIC, |m| m.kind)
    }

    /// `dielectric_interface` in glsl/scene.glsl.
    fn dielectric_interface(&self, d: Vec3, hit: &Hit) -> Interface {
        let ior = self.material(hit).map_or(self.scene.water_ior, |m| m.ior);
        let entering = d.dot(hit.normal) < 0.0;
        let normal = if entering { hit.normal } else { -hit.normal };
        let eta = if entering { 1.0 / ior } else { ior };
        let cos_i = (-d.dot(normal)).clamp(0.0, 1.0);
        Interface {
            normal,
            eta,
            reflectance: fresnel_dielectric(cos_i, eta),
        }
    }

    fn diffuse_albedo(&self, hit: &Hit) -> Vec3 {
        let m = self.material(hit).expect("a diffuse hit has a material");
        if m.tile_size <= 0.0 {
            return v3(m.color);
        }
        let (p, a) = (hit.position, hit.normal.abs());
        let q = if a.z >= a.x && a.z >= a.y {
            Vec2::new(p.x, p.y)
        } else if a.x >= a.y {
            Vec2::new(p.y, p.z)
        } else {
            Vec2::new(p.x, p.z)
        };
        let cell = q / m.tile_size;
        let f = cell - cell.floor();
        let edge = m.grout_width / m.tile_size;
        if f.x < edge * 0.5 || f.y < edge * 0.5 || f.x > 1.0 - edge * 0.5 || f.y > 1.0 - edge * 0.5
        {
            return v3(m.grout_color);
        }
        let c = cell.floor();
        if ((c.x as i32 + c.y as i32) & 1) == 0 {
            v3(m.color)
        } else {
            v3(m.tile_color)
        }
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

/// A dielectric interface as a ray meets it.
struct Interface {
    /// Facing the incoming ray.
    normal: Vec3,
    /// n_incident / n_transmitted.
    eta: f32,
    reflectance: f32,
}

fn facing_normal(d: Vec3, n: Vec3) -> Vec3 {
    if d.dot(n) < 0.0 {
        n
    } else {
        -n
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

/// `aimed_direction` in glsl/photon_trace.comp.
fn aimed_direction(light: &GpuLight, emit_cells: &[u32], u: Vec2, rng: &mut Rng) -> Vec3 {
    use crate::scene::emission::{PHI_CELLS, Z_CELLS};
    let count = light.emit_cell_count;
    let k = ((u.x * count as f32) as u32).min(count - 1);
    let cell = emit_cells[(light.emit_cell_offset + k) as usize];
    let (iz, iphi) = (cell / PHI_CELLS, cell % PHI_CELLS);
    let z = 1.0 - 2.0 * (iz as f32 + rng.next_f32()) / Z_CELLS as f32;
    let phi = 2.0 * PI * (iphi as f32 + u.y) / PHI_CELLS as f32;
    let r = (1.0 - z * z).max(0.0).sqrt();
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

use crate::abi::EMISSION_SALT;

/// `emission_pair` in glsl/photon_trace.comp: the two numbers that pick
/// photon `index`'s direction from light `j` (stream 0) or a rect light's
/// point of emission (stream 1), from the light's Owen-scrambled Sobol
/// sequence.
fn emission_pair(light: &GpuLight, j: u32, index: u32, seed: u32, stream: u32) -> Vec2 {
    let seed = rng_init(seed ^ EMISSION_SALT, 2 * j + stream);
    Vec2::from(sobol_2d(index - light.photon_begin, seed))
}

/// Photon `index` of pass 1, as the GPU traces it; `emit_cells` is the
/// aimed-emission table (empty for uniform emission).
pub fn trace_photon(
    scene: &GpuScene,
    params: &PhotonPassParams,
    emit_cells: &[u32],
    index: u32,
) -> Photon {
    let tracer = SceneTracer::new(scene);
    let mut rng = Rng::new(params.seed, index);
    let lights = scene.lights();
    let j = lights
        .iter()
        .position(|l| index < l.photon_end)
        .unwrap_or(lights.len() - 1);
    let light = &lights[j];
    let mut power = v3(light.photon_power);
    let aimed = light.emit_cell_count > 0;
    let (mut origin, mut dir) = if light.kind == LIGHT_RECT {
        let at = emission_pair(light, j as u32, index, params.seed, 1);
        let origin =
            v3(light.position) + (at.x - 0.5) * v3(light.edge_u) + (at.y - 0.5) * v3(light.edge_v);
        let u = emission_pair(light, j as u32, index, params.seed, 0);
        if aimed {
            let dir = aimed_direction(light, emit_cells, u, &mut rng);
            let cos_theta = dir.dot(v3(light.normal));
            if cos_theta <= 0.0 {
                return Photon {
                    position: [SENTINEL_COORD; 3],
                    flags: PhotonFate::Escaped as u32,
                    power: [0.0; 3],
                    direction: encode_direction(dir),
                };
            }
            power *= cos_theta;
            (origin, dir)
        } else {
            (origin, cosine_hemisphere(v3(light.normal), u.x, u.y))
        }
    } else {
        let u = emission_pair(light, j as u32, index, params.seed, 0);
        let dir = if aimed {
            aimed_direction(light, emit_cells, u, &mut rng)
        } else {
            uniform_sphere(u.x, u.y)
        };
        (v3(light.position), dir)
    };
    let finish = |fate: PhotonFate, position: Vec3, direction: Vec3, power: Vec3| {
        let stored = fate == PhotonFate::Stored;
        Photon {
            position: if stored {
                position.into()
            } else {
                [SENTINEL_COORD; 3]
            },
            flags: fate as u32,
            power: if stored { power.into() } else { [0.0; 3] },
            direction: encode_direction(direction),
        }
    };
    let mut specular = false;
    for _ in 0..params.max_bounces {
        let Some(hit) = tracer.intersect(origin, dir, 1.0e30) else {
            return finish(PhotonFate::Escaped, origin, dir, power);
        };
        match tracer.material_kind(&hit) {
            MATERIAL_DIELECTRIC => {
                let f = tracer.dielectric_interface(dir, &hit);
                if rng.next_f32() < f.reflectance {
                    dir = reflect(dir, f.normal);
                    origin = hit.position + SURFACE_EPSILON * f.normal;
                } else {
                    dir = refract(dir, f.normal, f.eta).normalize();
                    origin = hit.position - SURFACE_EPSILON * f.normal;
                }
                specular = true;
            }
            MATERIAL_MIRROR => {
                let n = facing_normal(dir, hit.normal);
                power *= v3(tracer.material(&hit).unwrap().color);
                dir = reflect(dir, n);
                origin = hit.position + SURFACE_EPSILON * n;
                specular = true;
            }
            _ => {
                let fate = if specular || params.store_direct != 0 {
                    PhotonFate::Stored
                } else {
                    PhotonFate::Direct
                };
                return finish(fate, hit.position, dir, power);
            }
        }
    }
    finish(PhotonFate::Exhausted, origin, dir, power)
}

/// The whole map, slot `i` = photon `i`.
pub fn trace_photon_map(
    scene: &GpuScene,
    params: &PhotonPassParams,
    emit_cells: &[u32],
) -> Vec<Photon> {
    let count = params.map_side * params.map_side;
    (0..count)
        .map(|i| trace_photon(scene, params, emit_cells, i))
        .collect()
}

/// The density estimate of `gather_photons` in glsl/photon_gather.glsl over
/// `photons` (a full scan), W/m² per channel.
pub fn gather(photons: &[Photon], p: Vec3, n: Vec3, radius: f32, kernel: u32) -> Vec3 {
    let r2 = radius * radius;
    let mut sum = Vec3::ZERO;
    for ph in photons {
        let d = v3(ph.position) - p;
        let d2 = d.dot(d);
        if ph.is_stored() && d2 < r2 && ph.arrives_against(n) {
            let w = if kernel == KERNEL_CONE {
                1.0 - d2.sqrt() / radius
            } else {
                1.0
            };
            sum += v3(ph.power) * w;
        }
    }
    let norm = if kernel == KERNEL_CONE { 3.0 } else { 1.0 };
    sum * (norm / (PI * r2))
}

/// Pass 2 on the CPU: the image pass 2 (`glsl/gather_*.comp`) computes from the
/// photon slots `photons[..params.photon_count]`, scanned in full (the
/// naive gather; the sorted one must give the same).
pub fn render_image(
    scene: &GpuScene,
    params: &GatherParams,
    modes: &GatherConstants,
    photons: &[Photon],
) -> Vec<[f32; 4]> {
    let tracer = SceneTracer::new(scene);
    let photons = &photons[..params.photon_count as usize];
    let gathered = |p: Vec3, n: Vec3| gather(photons, p, n, params.gather_radius, modes.kernel);
    let visible = |from: Vec3, to: Vec3| !tracer.occluded(from, to);
    let direct = |p: Vec3, n: Vec3| -> Vec3 {
        let mut e = Vec3::ZERO;
        if modes.direct_from_photons != 0 {
            return e;
        }
        let from = p + SURFACE_EPSILON * n;
        for light in scene.lights() {
            let light_pos = v3(light.position);
            if light.kind != LIGHT_RECT {
                let to_light = light_pos - p;
                let r2 = to_light.dot(to_light);
                let cos_theta = n.dot(to_light) / r2.sqrt();
                if cos_theta > 0.0 && visible(from, light_pos) {
                    e += v3(light.emission) * (cos_theta / r2);
                }
                continue;
            }
            let (eu, ev) = (v3(light.edge_u), v3(light.edge_v));
            let samples = RECT_LIGHT_SAMPLES;
            let mut sum = 0.0;
            for i in 0..samples {
                for j in 0..samples {
                    let s = (Vec2::new(i as f32, j as f32) + 0.5) / samples as f32 - 0.5;
                    let q = light_pos + s.x * eu + s.y * ev;
                    let w = q - p;
                    let r2 = w.dot(w);
                    let w = w / r2.sqrt();
                    let (cos_p, cos_l) = (n.dot(w), -v3(light.normal).dot(w));
                    if cos_p > 0.0 && cos_l > 0.0 && visible(from, q) {
                        sum += cos_p * cos_l / r2;
                    }
                }
            }
            e += v3(light.emission) * (sum * light.area / (samples * samples) as f32);
        }
        e
    };
    // The stack never holds more than depth + 1 nodes. The shader follows the
    // refracted child at once and keeps only the reflected one waiting; the
    // order of the hits is the same as popping both from here.
    let stack_size = modes.trace_depth as usize + 1;
    let trace_radiance = |origin: Vec3, dir: Vec3| -> Vec3 {
        let mut stack = vec![(origin, dir, Vec3::ONE, 0u32)];
        let mut radiance = Vec3::ZERO;
        // (position, facing normal, weight * albedo / pi), shaded after the walk.
        let mut diffuse = Vec::new();
        while let Some((o, d, weight, level)) = stack.pop() {
            let Some(hit) = tracer.intersect(o, d, 1.0e30) else {
                radiance += weight * v3(scene.sky_radiance);
                continue;
            };
            let kind = tracer.material_kind(&hit);
            if kind != MATERIAL_DIFFUSE && level >= modes.trace_depth {
                continue;
            }
            if kind == MATERIAL_MIRROR {
                let n = facing_normal(d, hit.normal);
                let rw = weight * v3(tracer.material(&hit).unwrap().color);
                if rw.max_element() > MIN_PATH_WEIGHT && stack.len() < stack_size {
                    stack.push((
                        hit.position + SURFACE_EPSILON * n,
                        reflect(d, n),
                        rw,
                        level + 1,
                    ));
                }
                continue;
            }
            if kind == MATERIAL_DIELECTRIC {
                let f = tracer.dielectric_interface(d, &hit);
                let reflected = f.reflectance;
                let rw = weight * reflected;
                // Reflection pushed first, so the refracted branch is walked
                // first, as in the shader.
                if rw.max_element() > MIN_PATH_WEIGHT && stack.len() < stack_size {
                    stack.push((
                        hit.position + SURFACE_EPSILON * f.normal,
                        reflect(d, f.normal),
                        rw,
                        level + 1,
                    ));
                }
                if reflected < 1.0 {
                    let tw = weight * (1.0 - reflected) * f.eta * f.eta;
                    if tw.max_element() > MIN_PATH_WEIGHT && stack.len() < stack_size {
                        let t = refract(d, f.normal, f.eta).normalize();
                        stack.push((hit.position - SURFACE_EPSILON * f.normal, t, tw, level + 1));
                    }
                }
                continue;
            }
            let n = facing_normal(d, hit.normal);
            diffuse.push((hit.position, n, weight * tracer.diffuse_albedo(&hit) / PI));
        }
        for (p, n, weight) in diffuse {
            let irradiance = direct(p, n) + gathered(p, n);
            radiance += weight * (irradiance + scene.ambient_irradiance);
        }
        radiance
    };
    let trace_irradiance = |mut origin: Vec3, mut dir: Vec3| -> Vec3 {
        for _ in 0..=modes.trace_depth {
            let Some(hit) = tracer.intersect(origin, dir, 1.0e30) else {
                return Vec3::ZERO;
            };
            match tracer.material_kind(&hit) {
                MATERIAL_DIFFUSE => {
                    let n = facing_normal(dir, hit.normal);
                    return direct(hit.position, n) + gathered(hit.position, n);
                }
                MATERIAL_MIRROR => {
                    let n = facing_normal(dir, hit.normal);
                    dir = reflect(dir, n);
                    origin = hit.position + SURFACE_EPSILON * n;
                }
                _ => {
                    let f = tracer.dielectric_interface(dir, &hit);
                    if f.reflectance >= 1.0 {
                        dir = reflect(dir, f.normal);
                        origin = hit.position + SURFACE_EPSILON * f.normal;
                    } else {
                        dir = refract(dir, f.normal, f.eta).normalize();
                        origin = hit.position - SURFACE_EPSILON * f.normal;
                    }
                }
            }
        }
        Vec3::ZERO
    };
    let (width, height) = (params.width, params.height);
    let mut image = Vec::with_capacity((width * height) as usize);
    for y in 0..height {
        for x in 0..width {
            let (origin, dir) = camera_ray(scene, x, y, width, height);
            let value = if modes.output_kind == OUTPUT_IRRADIANCE {
                trace_irradiance(origin, dir)
            } else {
                trace_radiance(origin, dir)
            };
            image.push([value.x, value.y, value.z, 1.0]);
        }
    }
    image
}

/// The ray through the centre of pixel (x, y), as `walk_camera_path` in
/// glsl/camera_walk.glsl makes it.
pub fn camera_ray(scene: &GpuScene, x: u32, y: u32, width: u32, height: u32) -> (Vec3, Vec3) {
    let cam = &scene.camera;
    let ndc =
        (Vec2::new(x as f32, y as f32) + 0.5) / Vec2::new(width as f32, height as f32) * 2.0 - 1.0;
    let offset = ndc.x * cam.half_width * v3(cam.right) - ndc.y * cam.half_height * v3(cam.up);
    if cam.kind == CAMERA_ORTHOGRAPHIC {
        (v3(cam.origin) + offset, v3(cam.forward))
    } else {
        (v3(cam.origin), (v3(cam.forward) + offset).normalize())
    }
}

const RECT_LIGHT_SAMPLES: u32 = crate::abi::RECT_LIGHT_SAMPLES as u32;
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
