//! Pass 2 as the reference renders it: the camera walk, shadow rays and the
//! ε-gather of `glsl/gather_*.comp`, for pass 0 (pixel centres).

use super::*;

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
    render_image_through(SceneTracer::new(scene), params, modes, photons)
}

/// `render_image` through `tracer`'s scene (its meshes and sky maps too).
pub fn render_image_through(
    tracer: SceneTracer<'_>,
    params: &GatherParams,
    modes: &GatherConstants,
    photons: &[Photon],
) -> Vec<[f32; 4]> {
    let scene = tracer.scene;
    let pass = CameraPass {
        tracer,
        scene,
        params,
        modes,
        photons: &photons[..params.photon_count as usize],
    };
    let (width, height) = (params.width, params.height);
    let mut image = Vec::with_capacity((width * height) as usize);
    for y in 0..height {
        for x in 0..width {
            let (origin, dir) = camera_ray(scene, x, y, width, height);
            let lambda = path_wavelength(params, x, y);
            let value = if modes.output_kind == OUTPUT_IRRADIANCE {
                pass.trace_irradiance(origin, dir, lambda)
            } else {
                pass.trace_radiance(origin, dir, lambda)
            };
            image.push([value.x, value.y, value.z, 1.0]);
        }
    }
    image
}

/// What a camera path needs to shade: the scene, the pass's settings and the
/// photons it gathers.
struct CameraPass<'a> {
    tracer: SceneTracer<'a>,
    scene: &'a GpuScene,
    params: &'a GatherParams,
    modes: &'a GatherConstants,
    photons: &'a [Photon],
}

impl CameraPass<'_> {
    fn gathered(&self, p: Vec3, n: Vec3) -> Vec3 {
        gather(
            self.photons,
            p,
            n,
            self.params.gather_radius,
            self.modes.kernel,
        )
    }

    fn visible(&self, from: Vec3, to: Vec3) -> bool {
        !self.tracer.occluded(from, to)
    }

    /// `sky_map_irradiance` in glsl/shading.glsl, pass 0: the cells'
    /// centres, map and cosine-weighted directions in alternate columns,
    /// each weighted by the balance heuristic.
    fn sky_map_irradiance(&self, map: u32, from: Vec3, n: Vec3, reach: f32) -> Vec3 {
        let samples = RECT_LIGHT_SAMPLES;
        let columns = samples / 2;
        let each = (samples * columns) as f32;
        let mut e = Vec3::ZERO;
        for i in 0..samples {
            for j in 0..samples {
                let s = (Vec2::new((j / 2) as f32, i as f32) + 0.5)
                    / Vec2::new(columns as f32, samples as f32);
                let (direction, radiance, pdf) = if j % 2 == 0 {
                    let sky = sky_map::sample(self.tracer.assets, map, s);
                    (sky.direction, sky.radiance, sky.pdf)
                } else {
                    let d = super::photon::cosine_hemisphere(n, s.x, s.y);
                    let (radiance, pdf) = sky_map::lookup(self.tracer.assets, map, d);
                    (d, radiance, pdf)
                };
                let cos_theta = n.dot(direction);
                let weight = each * (pdf + cos_theta.max(0.0) / PI);
                if cos_theta > 0.0 && weight > 0.0 && self.visible(from, from + reach * direction) {
                    e += radiance * (cos_theta / weight);
                }
            }
        }
        e
    }

    /// Direct irradiance by shadow rays (none when the photons carry it).
    fn direct(&self, p: Vec3, n: Vec3) -> Vec3 {
        let mut e = Vec3::ZERO;
        if self.modes.direct_from_photons != 0 {
            return e;
        }
        let from = p + SURFACE_EPSILON * n;
        for light in self.scene.lights() {
            let light_pos = v3(light.position);
            if light.kind == LIGHT_SUN {
                // Pass 0: the cone's axis (glsl/shading.glsl).
                let w = -v3(light.normal);
                let cos_theta = n.dot(w);
                let reach = 2.0 * (light_pos - p).length();
                if cos_theta > 0.0 && self.visible(from, from + reach * w) {
                    e += v3(light.emission) * cos_theta;
                }
                continue;
            }
            if light.kind == LIGHT_SKY && light.map_texel != SKY_MAP_NONE {
                let reach = 2.0 * (light.ball_radius + (light_pos - p).length());
                e += v3(light.emission) * self.sky_map_irradiance(light.map_texel, from, n, reach);
                continue;
            }
            if light.kind == LIGHT_SKY {
                // Pass 0: cosine-weighted directions at the cells' centres.
                let reach = 2.0 * (light.ball_radius + (light_pos - p).length());
                let samples = RECT_LIGHT_SAMPLES;
                let mut seen = 0.0;
                for i in 0..samples {
                    for j in 0..samples {
                        let s = (Vec2::new(i as f32, j as f32) + 0.5) / samples as f32;
                        let w = super::photon::cosine_hemisphere(n, s.x, s.y);
                        if w.z > 0.0 && self.visible(from, from + reach * w) {
                            seen += 1.0;
                        }
                    }
                }
                e += v3(light.emission) * (PI * seen / (samples * samples) as f32);
                continue;
            }
            if light.kind != LIGHT_RECT {
                let to_light = light_pos - p;
                let r2 = to_light.dot(to_light);
                let cos_theta = n.dot(to_light) / r2.sqrt();
                if cos_theta > 0.0 && self.visible(from, light_pos) {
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
                    if cos_p > 0.0 && cos_l > 0.0 && self.visible(from, q) {
                        sum += cos_p * cos_l / r2;
                    }
                }
            }
            e += v3(light.emission) * (sum * light.area / (samples * samples) as f32);
        }
        e
    }

    /// The stack never holds more than depth + 1 nodes. The shader follows
    /// the refracted child at once and keeps only the reflected one waiting;
    /// the order of the hits is the same as popping both from here.
    fn stack_size(&self) -> usize {
        self.modes.trace_depth as usize + 1
    }

    /// The weight on from a dispersive interface (`spectral_node_weight`).
    fn spectral_node_weight(
        &self,
        weight: Vec3,
        spectral: bool,
        hit: &Hit,
        lambda: f32,
    ) -> (Vec3, bool) {
        if !spectral && self.tracer.dispersion_of(hit) != 0 {
            return (weight * spectral_weight(self.scene, lambda), true);
        }
        (weight, spectral)
    }

    /// `walk_radiance` and the shading of its diffuse hits; `lambda` is the
    /// path's wavelength, taken by branches through dispersive interfaces.
    fn trace_radiance(&self, origin: Vec3, dir: Vec3, lambda: f32) -> Vec3 {
        let mut stack = vec![(origin, dir, Vec3::ONE, 0u32, false)];
        let mut radiance = Vec3::ZERO;
        // (position, facing normal, weight * albedo / pi), shaded after the walk.
        let mut diffuse = Vec::new();
        while let Some((o, d, weight, level, spectral)) = stack.pop() {
            let Some(hit) = self.tracer.intersect(o, d, 1.0e30) else {
                radiance += weight * escaped_radiance(&self.tracer, d);
                continue;
            };
            let kind = self.tracer.material_kind(&hit);
            if kind != MATERIAL_DIFFUSE && level >= self.modes.trace_depth {
                continue;
            }
            if kind == MATERIAL_MIRROR {
                let rw = weight * v3(self.tracer.material(&hit).unwrap().color);
                if rw.max_element() > MIN_PATH_WEIGHT && stack.len() < self.stack_size() {
                    stack.push((
                        hit.position + SURFACE_EPSILON * facing_normal(d, hit.normal),
                        reflect(d, mirror_normal(d, &hit)),
                        rw,
                        level + 1,
                        spectral,
                    ));
                }
                continue;
            }
            if kind == MATERIAL_DIELECTRIC {
                let (weight, spectral) = self.spectral_node_weight(weight, spectral, &hit, lambda);
                let at = if spectral { lambda } else { 0.0 };
                let f = self.tracer.dielectric_interface(d, &hit, at);
                let reflected = f.reflectance;
                let rw = weight * reflected;
                // Reflection pushed first, so the refracted branch is walked
                // first, as in the shader.
                if rw.max_element() > MIN_PATH_WEIGHT && stack.len() < self.stack_size() {
                    stack.push((
                        hit.position + SURFACE_EPSILON * f.geometric,
                        reflect(d, f.normal),
                        rw,
                        level + 1,
                        spectral,
                    ));
                }
                if reflected < 1.0 {
                    let tw = weight * (1.0 - reflected) * f.eta * f.eta;
                    if tw.max_element() > MIN_PATH_WEIGHT && stack.len() < self.stack_size() {
                        let t = refract(d, f.normal, f.eta).normalize();
                        let o = hit.position - SURFACE_EPSILON * f.geometric;
                        stack.push((o, t, tw, level + 1, spectral));
                    }
                }
                continue;
            }
            let n = diffuse_normal(d, &hit);
            diffuse.push((
                hit.position,
                n,
                weight * self.tracer.diffuse_albedo(&hit) / PI,
            ));
        }
        for (p, n, weight) in diffuse {
            let irradiance = self.direct(p, n) + self.gathered(p, n);
            radiance += weight * (irradiance + self.scene.ambient_irradiance);
        }
        radiance
    }

    /// Irradiance at the first diffuse surface the ray reaches.
    fn trace_irradiance(&self, mut origin: Vec3, mut dir: Vec3, path_lambda: f32) -> Vec3 {
        let (mut weight, mut lambda) = (Vec3::ONE, 0.0);
        for _ in 0..=self.modes.trace_depth {
            let Some(hit) = self.tracer.intersect(origin, dir, 1.0e30) else {
                return Vec3::ZERO;
            };
            match self.tracer.material_kind(&hit) {
                MATERIAL_DIFFUSE => {
                    let n = diffuse_normal(dir, &hit);
                    return weight
                        * (self.direct(hit.position, n) + self.gathered(hit.position, n));
                }
                MATERIAL_MIRROR => {
                    origin = hit.position + SURFACE_EPSILON * facing_normal(dir, hit.normal);
                    dir = reflect(dir, mirror_normal(dir, &hit));
                }
                _ => {
                    if self.tracer.picks_wavelength(&hit, lambda) {
                        lambda = path_lambda;
                        weight *= spectral_weight(self.scene, lambda);
                    }
                    let f = self.tracer.dielectric_interface(dir, &hit, lambda);
                    if f.reflectance >= 1.0 {
                        dir = reflect(dir, f.normal);
                        origin = hit.position + SURFACE_EPSILON * f.geometric;
                    } else {
                        dir = refract(dir, f.normal, f.eta).normalize();
                        origin = hit.position - SURFACE_EPSILON * f.geometric;
                    }
                }
            }
        }
        Vec3::ZERO
    }
}

/// `path_wavelength_sample` in glsl/camera_walk.glsl, as a wavelength.
fn path_wavelength(params: &GatherParams, x: u32, y: u32) -> f32 {
    let seed = rng_init(params.seed ^ WAVELENGTH_SALT, y * params.width + x);
    sample_wavelength(sobol_2d(params.pass_index, seed)[0])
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

pub(super) const RECT_LIGHT_SAMPLES: u32 = crate::abi::RECT_LIGHT_SAMPLES as u32;
pub(super) const MIN_PATH_WEIGHT: f32 = 1.0e-4;
