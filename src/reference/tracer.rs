//! The scene as the reference intersects it: `glsl/scene.glsl` and its
//! parts (the water's root finder, primitives, occlusion), line for line.

use super::*;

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
    /// Geometric: outward for boxes, spheres and meshes, up for water.
    pub normal: Vec3,
    /// A smooth mesh's interpolated normal on the normal's side; else the
    /// normal.
    pub shading: Vec3,
    pub material: HitMaterial,
}

/// Ray queries against the scene, as the shaders do them.
pub struct SceneTracer<'a> {
    pub(super) scene: &'a GpuScene,
    /// The simulated water's grid buffer (header, then control points).
    grid: Option<&'a [f32]>,
    /// The asset texels (`scene::assets::pack`) as the device holds them.
    pub(super) assets: &'a [[u32; 4]],
}

/// Slab test against the box [lo, hi]: the ray's (t_enter, t_exit).
pub(super) fn box_interval(o: Vec3, d: Vec3, lo: Vec3, hi: Vec3) -> (f32, f32) {
    let inv = d.recip();
    let (t0, t1) = ((lo - o) * inv, (hi - o) * inv);
    (t0.min(t1).max_element(), t0.max(t1).min_element())
}

impl<'a> SceneTracer<'a> {
    pub fn new(scene: &'a GpuScene) -> Self {
        Self {
            scene,
            grid: None,
            assets: &[],
        }
    }

    /// With the scene's meshes and sky maps, packed as the device holds
    /// them (`scene::assets::pack`).
    pub fn with_assets(mut self, texels: &'a [u8]) -> Self {
        self.assets = bytemuck::cast_slice(texels);
        self
    }

    /// With the simulated water's grid as the device holds it
    /// (`Renderer::water_grid`): header words, then the control points.
    pub fn with_water_grid(scene: &'a GpuScene, grid: &'a [f32]) -> Self {
        Self {
            scene,
            grid: Some(grid),
            assets: &[],
        }
    }

    /// `grid_surface` in glsl/water_grid.glsl: (height above rest, gradient).
    fn grid_surface(&self, grid: &[f32], p: Vec2) -> (f32, Vec2) {
        let n = self.scene.water_grid_side as i32;
        let spacing =
            (Vec2::from(self.scene.water_max) - Vec2::from(self.scene.water_min)) / n as f32;
        let u = (p - Vec2::from(self.scene.water_min)) / spacing - 0.5;
        let cell = u.floor();
        let t = u - cell;
        let (wx, dx) = bspline_weights(t.x);
        let (wy, dy) = bspline_weights(t.y);
        let mirrored = |i: i32| {
            if i < 0 {
                -i - 1
            } else if i >= n {
                2 * n - 1 - i
            } else {
                i
            }
        };
        let (cx, cy) = (cell.x as i32, cell.y as i32);
        let mut r = Vec3::ZERO;
        for b in 0..4 {
            let mut row = Vec3::ZERO;
            for a in 0..4 {
                let (i, j) = (mirrored(cx - 1 + a as i32), mirrored(cy - 1 + b as i32));
                let v = grid[HEADER + (j * n + i) as usize];
                row += Vec3::new(wx[a], dx[a], wx[a]) * v;
            }
            r += row * Vec3::new(wy[b], wy[b], dy[b]);
        }
        (r.x, Vec2::new(r.y / spacing.x, r.z / spacing.y))
    }

    /// `water_amplitude` in glsl/water.glsl.
    pub(super) fn water_amplitude(&self) -> f32 {
        match self.grid {
            Some(grid) => grid[0],
            None => self.scene.water_amplitude_sum,
        }
    }

    /// `water_slope` in glsl/water.glsl.
    pub fn water_slope(&self) -> f32 {
        match self.grid {
            Some(grid) => {
                let n = self.scene.water_grid_side as f32;
                let spacing =
                    (Vec2::from(self.scene.water_max) - Vec2::from(self.scene.water_min)) / n;
                (Vec2::new(grid[1], grid[2]) / spacing).length()
            }
            None => self.scene.water_slope_bound,
        }
    }

    pub fn water_height(&self, p: Vec2) -> f32 {
        if let Some(grid) = self.grid {
            return self.scene.water_rest_height + self.grid_surface(grid, p).0;
        }
        let mut h = self.scene.water_rest_height;
        for w in self.scene.waves() {
            h += w.amplitude * (w.kx * p.x + w.ky * p.y + w.phase).sin();
        }
        h
    }

    pub fn water_normal(&self, p: Vec2) -> Vec3 {
        if let Some(grid) = self.grid {
            let g = self.grid_surface(grid, p).1;
            return Vec3::new(-g.x, -g.y, 1.0).normalize();
        }
        let mut g = Vec2::ZERO;
        for w in self.scene.waves() {
            g += w.amplitude * (w.kx * p.x + w.ky * p.y + w.phase).cos() * Vec2::new(w.kx, w.ky);
        }
        Vec3::new(-g.x, -g.y, 1.0).normalize()
    }

    pub(super) fn phi(&self, p: Vec3) -> f32 {
        p.z - self.water_height(Vec2::new(p.x, p.y))
    }

    /// `water_span` in glsl/scene.glsl.
    pub(super) fn water_span(&self, o: Vec3, d: Vec3, t_max: f32) -> (f32, f32) {
        let s = self.scene;
        let reach = self.water_amplitude() + 1.0e-4;
        let lo = Vec2::from(s.water_min).extend(s.water_rest_height - reach);
        let hi = Vec2::from(s.water_max).extend(s.water_rest_height + reach);
        let (enter, exit) = box_interval(o, d, lo, hi);
        (enter.max(0.0), exit.min(t_max))
    }

    /// The refinement of `water_root` in glsl/scene.glsl: Illinois regula
    /// falsi. (The shader runs the march and the refinement in one loop; the
    /// phi it evaluates, and in what order, are the same as here.)
    pub(super) fn refine_root(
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
    pub(super) fn water_bracket(
        &self,
        o: Vec3,
        d: Vec3,
        (mut t0, t_end): (f32, f32),
        any_crossing: bool,
    ) -> Option<(f32, f32, f32, f32)> {
        let slope = self.water_slope() * Vec2::new(d.x, d.y).length();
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
    pub(super) fn intersect_water(&self, o: Vec3, d: Vec3, t_max: f32) -> Option<f32> {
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
    pub(super) fn water_occludes(&self, o: Vec3, d: Vec3, t_max: f32) -> bool {
        let s = self.scene;
        if s.has_water == 0 {
            return false;
        }
        let (t0, t1) = self.water_span(o, d, t_max);
        if t0 >= t1 {
            return false;
        }
        let reach = self.water_amplitude() + 0.5e-4;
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
            || self.scene.primitives().iter().any(|p| {
                if p.shape == SHAPE_MESH {
                    self.intersect_mesh(p, from, d, t_max, true).is_some()
                } else {
                    self.intersect_primitive(p, from, d, t_max).is_some()
                }
            })
    }

    /// `intersect_convex` in glsl/intersect.glsl.
    fn intersect_convex(
        &self,
        prim: &GpuPrimitive,
        o: Vec3,
        d: Vec3,
        t_best: f32,
    ) -> Option<(f32, Vec3)> {
        let (enter, exit) = box_interval(o, d, v3(prim.a), v3(prim.b));
        if enter > exit || exit <= 0.0 || enter >= t_best {
            return None;
        }
        let (mut t_in, mut t_out) = (-f32::INFINITY, f32::INFINITY);
        let (mut n_in, mut n_out) = (Vec3::Z, Vec3::Z);
        let (first, count) = (prim.planes & 0xffff, prim.planes >> 16);
        for plane in &self.scene.planes[first as usize..(first + count) as usize] {
            let normal = v3(plane.normal);
            let denom = normal.dot(d);
            let dist = plane.offset - normal.dot(o);
            if denom.abs() < 1.0e-12 {
                if dist < 0.0 {
                    return None;
                }
                continue;
            }
            let th = dist / denom;
            if denom < 0.0 {
                if th > t_in {
                    t_in = th;
                    n_in = normal;
                }
            } else if th < t_out {
                t_out = th;
                n_out = normal;
            }
        }
        if t_in > t_out {
            return None;
        }
        let th = if t_in > 0.0 { t_in } else { t_out };
        if th <= 0.0 || th >= t_best {
            return None;
        }
        Some((th, if t_in > 0.0 { n_in } else { n_out }))
    }

    /// `intersect_primitive` in glsl/scene.glsl: (t, geometric normal).
    pub(super) fn intersect_primitive(
        &self,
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
            SHAPE_CONVEX => self.intersect_convex(prim, o, d, t_best),
            SHAPE_MESH => unreachable!("meshes are intersect_mesh's"),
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

    /// `intersect_scene` in glsl/intersect.glsl.
    pub fn intersect(&self, o: Vec3, d: Vec3, t_max: f32) -> Option<Hit> {
        let mut t = t_max;
        let mut found: Option<(Vec3, HitMaterial)> = None;
        // The mesh triangle hit, its weights, and whether smooth.
        let mut triangle: Option<(u32, Vec3, bool)> = None;
        for prim in self.scene.primitives() {
            if prim.shape == SHAPE_MESH {
                if let Some((th, tri, w)) = self.intersect_mesh(prim, o, d, t, false) {
                    t = th;
                    found = Some((Vec3::Z, HitMaterial::Index(prim.material)));
                    triangle = Some((tri, w, prim.radius > 0.0));
                }
                continue;
            }
            if let Some((th, n)) = self.intersect_primitive(prim, o, d, t) {
                t = th;
                found = Some((n, HitMaterial::Index(prim.material)));
                triangle = None;
            }
        }
        if let Some(tw) = self.intersect_water(o, d, t) {
            t = tw;
            found = Some((Vec3::Z, HitMaterial::Water));
            triangle = None;
        }
        let (mut normal, material) = found?;
        let position = o + t * d;
        if material == HitMaterial::Water {
            normal = self.water_normal(Vec2::new(position.x, position.y));
        }
        let mut shading = normal;
        if let Some((tri, weights, smooth)) = triangle {
            normal = self.triangle_normal(tri);
            shading = normal;
            if smooth {
                let s = self.triangle_shading_normal(tri, weights);
                shading = if s.dot(normal) < 0.0 { -s } else { s };
            }
        }
        Some(Hit {
            t,
            position,
            normal,
            shading,
            material,
        })
    }

    pub(super) fn material(&self, hit: &Hit) -> Option<&GpuMaterial> {
        match hit.material {
            HitMaterial::Index(i) => Some(&self.scene.materials[i as usize]),
            HitMaterial::Water => None,
        }
    }

    pub(super) fn material_kind(&self, hit: &Hit) -> u32 {
        self.material(hit).map_or(MATERIAL_DIELECTRIC, |m| m.kind)
    }

    /// 1 + the index of the hit's dispersion, 0 if none (`dispersion_of`).
    pub(super) fn dispersion_of(&self, hit: &Hit) -> u32 {
        self.material(hit)
            .map_or(self.scene.water_dispersion, |m| m.dispersion)
    }

    /// `picks_wavelength` in glsl/spectrum.glsl.
    pub(super) fn picks_wavelength(&self, hit: &Hit, lambda: f32) -> bool {
        lambda == 0.0 && self.dispersion_of(hit) != 0
    }

    /// `dielectric_interface` in glsl/materials.glsl, at `lambda` (nm; 0:
    /// the material's one index).
    pub(super) fn dielectric_interface(&self, d: Vec3, hit: &Hit, lambda: f32) -> Interface {
        let mut ior = self.material(hit).map_or(self.scene.water_ior, |m| m.ior);
        let dispersion = self.dispersion_of(hit);
        if lambda > 0.0 && dispersion != 0 {
            let s = &self.scene.dispersions[dispersion as usize - 1];
            ior = crate::spectrum::sellmeier(&s.b, &s.c, lambda);
        }
        let entering = d.dot(hit.normal) < 0.0;
        let geometric = if entering { hit.normal } else { -hit.normal };
        let shading = if entering { hit.shading } else { -hit.shading };
        let eta = if entering { 1.0 / ior } else { ior };
        let normal = if shading_holds(d, geometric, shading, eta) {
            shading
        } else {
            geometric
        };
        let cos_i = (-d.dot(normal)).clamp(0.0, 1.0);
        Interface {
            normal,
            geometric,
            eta,
            reflectance: fresnel_dielectric(cos_i, eta),
        }
    }

    pub(super) fn diffuse_albedo(&self, hit: &Hit) -> Vec3 {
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
