//! The scene as the shaders see it (abi.glsl, generated from `crate::abi`;
//! read in glsl/scene.glsl). Field order
//! and padding mirror the GLSL exactly; tests/layout.rs checks the offsets
//! against the compiled SPIR-V.

use super::assets::AssetLayout;
use super::{Camera, Ior, Light, Material, Scene, Shape};
use bytemuck::Zeroable;
use glam::Vec3;

use crate::abi;

pub const MAX_WAVES: usize = abi::MAX_WAVES as usize;
pub const MAX_LIGHTS: usize = abi::MAX_LIGHTS as usize;
pub const MAX_MATERIALS: usize = abi::MAX_MATERIALS as usize;
pub const MAX_PRIMITIVES: usize = abi::MAX_PRIMITIVES as usize;
/// One texel of the scene buffer's texel view: four 32-bit words. The
/// shaders read the scene's arrays as texels (glsl/scene.glsl), from the
/// texels `SCENE_*_TEXEL`, generated into abi.glsl from the structs' offsets (tests/layout.rs checks them
/// against `offset_of!`).
pub const SCENE_TEXEL_BYTES: usize = 16;

pub use abi::{
    GpuDispersion, GpuPlane, GpuSpectrumBin, CAMERA_ORTHOGRAPHIC, CAMERA_PINHOLE, FEATURE_AIMED,
    FEATURE_DISPERSION, FEATURE_TILES, FEATURE_WATER, LIGHT_POINT, LIGHT_RECT, LIGHT_SKY,
    LIGHT_SUN, MATERIAL_DIELECTRIC, MATERIAL_DIFFUSE, MATERIAL_MIRROR, SHAPE_BOX, SHAPE_CONVEX,
    SHAPE_MESH, SHAPE_PLANE, SHAPE_RECT, SHAPE_SPHERE,
};

// `GpuScene::features` bits (FEATURE_* in `crate::abi`).
pub const fn feature_shape(shape: u32) -> u32 {
    abi::FEATURE_SHAPE_BASE << shape
}
pub const fn feature_light(kind: u32) -> u32 {
    abi::FEATURE_LIGHT_BASE << kind
}
pub const fn feature_material(kind: u32) -> u32 {
    abi::FEATURE_MATERIAL_BASE << kind
}

pub use crate::abi::GpuCamera;

pub use crate::abi::GpuLight;

pub use crate::abi::GpuMaterial;

pub use crate::abi::GpuPrimitive;

pub use crate::abi::GpuWave;

pub use crate::abi::GpuScene;

/// A scene beyond what `GpuScene` holds.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("the scene has {count} {what}; at most {max} are supported")]
pub struct TooMany {
    pub what: &'static str,
    pub count: usize,
    pub max: usize,
}

/// Splits `photon_count` photons among lights in proportion to their power
/// (summed over channels): light j emits photons `[ranges[j], ranges[j+1])`.
pub fn photon_ranges(lights: &[Light], photon_count: u32) -> Vec<u32> {
    let weights: Vec<f64> = lights
        .iter()
        .map(|l| l.power().to_array().iter().map(|&c| c as f64).sum())
        .collect();
    let total: f64 = weights.iter().sum();
    let mut ranges = vec![0u32];
    let mut cumulative = 0.0;
    for (j, w) in weights.iter().enumerate() {
        cumulative += w;
        let end = if j + 1 == weights.len() || total <= 0.0 {
            photon_count
        } else {
            (photon_count as f64 * cumulative / total).round() as u32
        };
        ranges.push(end);
    }
    ranges
}

impl GpuScene {
    /// The scene at `time` (s), seen by a camera of the given aspect ratio,
    /// with `photon_count` photons shared among its lights.
    pub fn new(scene: &Scene, time: f32, aspect: f32, photon_count: u32) -> Result<Self, TooMany> {
        check_counts(scene)?;
        let mut gpu = GpuScene::zeroed();
        gpu.camera = gpu_camera(&scene.camera, aspect);
        let (lo, hi) = scene.bounds();
        gpu.bounds_min = lo.into();
        gpu.bounds_max = hi.into();
        gpu.sky_radiance = scene.sky_radiance.into();
        gpu.ambient_irradiance = scene.ambient_irradiance;

        let ranges = photon_ranges(&scene.lights, photon_count);
        gpu.light_count = scene.lights.len() as u32;
        let assets = AssetLayout::of(scene);
        for (j, light) in scene.lights.iter().enumerate() {
            gpu.lights[j] = gpu_light(light, ranges[j], ranges[j + 1]);
            gpu.lights[j].map_texel = assets.light_maps[j];
        }

        let mut dispersions = 0;
        for (j, m) in scene.materials.iter().enumerate() {
            gpu.materials[j] = material(m);
            if let Material::Dielectric { ior } = m {
                gpu.materials[j].dispersion = gpu.add_dispersion(ior, &mut dispersions);
            }
        }
        for (g, w) in gpu
            .spectrum
            .iter_mut()
            .zip(crate::spectrum::spectral_weights())
        {
            g.weight = [w[0], w[1], w[2]];
        }
        gpu.add_primitives(scene, &assets);

        if let Some(water) = &scene.water {
            gpu.has_water = 1;
            gpu.water_min = water.min.into();
            gpu.water_max = water.max.into();
            gpu.water_rest_height = water.rest_height;
            gpu.water_ior = water.ior.n_d();
            gpu.water_dispersion = gpu.add_dispersion(&water.ior, &mut dispersions);
            gpu.water_amplitude_sum = water.amplitude_sum();
            gpu.water_slope_bound = water.slope_bound();
            gpu.wave_count = water.waves.len() as u32;
            if let Some(sim) = &water.simulation {
                gpu.water_grid_side = sim.resolution;
            }
            for (g, wave) in gpu.waves.iter_mut().zip(&water.waves) {
                *g = GpuWave {
                    amplitude: wave.amplitude,
                    kx: wave.k.x,
                    ky: wave.k.y,
                    phase: wave.phase_at(time, water.rest_height),
                };
            }
        }
        Ok(gpu)
    }

    /// A dispersive index into the next of `used` slots: 1 + its index, or 0
    /// for a constant index.
    fn add_dispersion(&mut self, ior: &Ior, used: &mut usize) -> u32 {
        let Ior::Sellmeier { b, c } = *ior else {
            return 0;
        };
        self.dispersions[*used] = GpuDispersion { b, c };
        *used += 1;
        *used as u32
    }

    /// The surfaces, each convex shape's planes after the last one's, each
    /// mesh's root where [`AssetLayout`] puts it.
    fn add_primitives(&mut self, scene: &Scene, assets: &AssetLayout) {
        self.primitive_count = scene.surfaces.len() as u32;
        let meshes = &assets.meshes;
        self.mesh_triangles_texel = meshes.triangles_texel;
        self.mesh_normals_texel = meshes.normals_texel;
        let mut roots = meshes.roots.iter();
        let mut planes = 0usize;
        for (j, s) in scene.surfaces.iter().enumerate() {
            let mut g = primitive(&s.shape);
            g.material = s.material as u32;
            if let Shape::Mesh(_) = &s.shape {
                g.planes = *roots.next().expect("a root per mesh");
            }
            if let Shape::Convex(convex) = &s.shape {
                g.planes = planes as u32 | (convex.planes().len() as u32) << 16;
                for p in convex.planes() {
                    self.planes[planes] = GpuPlane {
                        normal: p.truncate().into(),
                        offset: p.w,
                    };
                    planes += 1;
                }
            }
            self.primitives[j] = g;
        }
    }

    /// Switches the lights to aimed emission (see [`super::emission`]): fills
    /// their cell ranges and scales their photons' power by the share of the
    /// emission the marked cells stand for. Returns the cell table the photon
    /// pass reads; lights that gain nothing stay uniform.
    pub fn aim_emission(&mut self, scene: &Scene) -> Vec<u32> {
        use super::emission::{projection_map, specular_bounds};
        let mut table = Vec::new();
        let Some(boxes) = specular_bounds(scene) else {
            return table;
        };
        for (gpu, light) in self.lights.iter_mut().zip(&scene.lights) {
            if let Light::Sun {
                direction,
                angular_diameter,
                disc_radius,
                ..
            } = light
            {
                aim_sun(gpu, *direction, *angular_diameter, *disc_radius, &boxes);
                continue;
            }
            if let Light::Sky { ball_radius, .. } = light {
                aim_sky(gpu, *ball_radius, &boxes);
                continue;
            }
            let Some(map) = projection_map(light, &boxes) else {
                continue;
            };
            let scale = match light {
                // Uniform over 4π before, uniform over the marked cells now.
                Light::Point { .. } => map.solid_angle() / (4.0 * std::f32::consts::PI),
                // Cosine-weighted before (pdf cos θ / π); the shader applies cos θ.
                Light::Rect { .. } => map.solid_angle() / std::f32::consts::PI,
                Light::Sun { .. } | Light::Sky { .. } => unreachable!("aimed above"),
            };
            gpu.emit_cell_offset = table.len() as u32;
            gpu.emit_cell_count = map.cells.len() as u32;
            gpu.photon_power = (Vec3::from(gpu.photon_power) * scale).into();
            table.extend_from_slice(&map.cells);
        }
        table
    }

    pub fn lights(&self) -> &[GpuLight] {
        &self.lights[..self.light_count as usize]
    }

    /// What the scene holds, as the shaders' `SCENE_FEATURES` bits: the
    /// shapes, light kinds and material kinds present (the water counts as
    /// a dielectric), tiles, water, aimed emission. The pipelines are
    /// specialized on it so that no path the scene cannot take is compiled.
    pub fn features(&self) -> u32 {
        let mut bits = feature_material(MATERIAL_DIFFUSE);
        for light in self.lights() {
            bits |= feature_light(light.kind);
            if light.emit_cell_count > 0 {
                bits |= FEATURE_AIMED;
            }
        }
        for prim in self.primitives() {
            bits |= feature_shape(prim.shape);
            let material = &self.materials[prim.material as usize];
            bits |= feature_material(material.kind);
            if material.kind == MATERIAL_DIFFUSE && material.tile_size > 0.0 {
                bits |= FEATURE_TILES;
            }
        }
        if self.has_water != 0 {
            bits |= FEATURE_WATER | feature_material(MATERIAL_DIELECTRIC);
            if self.water_grid_side > 0 {
                bits |= abi::FEATURE_WATER_GRID;
            }
        }
        if self
            .dispersions
            .iter()
            .any(|d| *d != GpuDispersion::default())
        {
            bits |= FEATURE_DISPERSION;
        }
        bits
    }

    pub fn primitives(&self) -> &[GpuPrimitive] {
        &self.primitives[..self.primitive_count as usize]
    }

    pub fn waves(&self) -> &[GpuWave] {
        &self.waves[..self.wave_count as usize]
    }
}

/// An orthonormal frame looking along `forward` with `up` as near vertical
/// as it can be.
fn frame(forward: Vec3, up: Vec3) -> (Vec3, Vec3, Vec3) {
    let forward = forward.normalize();
    let right = forward.cross(up).normalize();
    (forward, right, right.cross(forward))
}

/// The camera as the shaders read it, for an image of `aspect` (width over height).
pub fn gpu_camera(camera: &Camera, aspect: f32) -> GpuCamera {
    let (kind, origin, (forward, right, up), half_width, half_height) = match camera {
        Camera::Pinhole {
            origin,
            target,
            up,
            fov_y_degrees,
        } => {
            let half_height = (fov_y_degrees.to_radians() * 0.5).tan();
            (
                CAMERA_PINHOLE,
                *origin,
                frame(*target - *origin, *up),
                half_height * aspect,
                half_height,
            )
        }
        Camera::Orthographic {
            origin,
            direction,
            up,
            width,
            height,
        } => (
            CAMERA_ORTHOGRAPHIC,
            *origin,
            frame(*direction, *up),
            0.5 * width,
            0.5 * height,
        ),
    };
    GpuCamera {
        origin: origin.into(),
        kind,
        forward: forward.into(),
        half_width,
        right: right.into(),
        half_height,
        up: up.into(),
        _pad0: 0.0,
    }
}

fn material(m: &Material) -> GpuMaterial {
    match m {
        Material::Diffuse { albedo, tiles } => {
            let mut g = GpuMaterial {
                kind: MATERIAL_DIFFUSE,
                color: (*albedo).into(),
                ..Default::default()
            };
            if let Some(t) = tiles {
                g.tile_color = t.albedo_b.into();
                g.tile_size = t.size;
                g.grout_color = t.grout_albedo.into();
                g.grout_width = t.grout_width;
            }
            g
        }
        Material::Mirror { reflectance } => GpuMaterial {
            kind: MATERIAL_MIRROR,
            color: (*reflectance).into(),
            ..Default::default()
        },
        Material::Dielectric { ior } => GpuMaterial {
            kind: MATERIAL_DIELECTRIC,
            color: [1.0; 3],
            ior: ior.n_d(),
            ..Default::default()
        },
    }
}

/// The scene fits the fixed arrays of `GpuScene`.
fn check_counts(scene: &Scene) -> Result<(), TooMany> {
    let check = |what, count, max| {
        if count > max {
            Err(TooMany { what, count, max })
        } else {
            Ok(())
        }
    };
    check("lights", scene.lights.len(), MAX_LIGHTS)?;
    check("materials", scene.materials.len(), MAX_MATERIALS)?;
    check("surfaces", scene.surfaces.len(), MAX_PRIMITIVES)?;
    let waves_in = scene.water.as_ref().map_or(&[][..], |w| &w.waves[..]);
    check("waves", waves_in.len(), MAX_WAVES)?;
    let dispersive = scene
        .materials
        .iter()
        .filter(|m| matches!(m, Material::Dielectric { ior } if ior.is_dispersive()))
        .count()
        + scene.water.as_ref().is_some_and(|w| w.ior.is_dispersive()) as usize;
    check(
        "dispersive materials",
        dispersive,
        abi::MAX_DISPERSIONS as usize,
    )?;
    let plane_count: usize = scene
        .surfaces
        .iter()
        .map(|s| match &s.shape {
            Shape::Convex(c) => c.planes().len(),
            _ => 0,
        })
        .sum();
    check(
        "convex shapes' planes",
        plane_count,
        abi::MAX_PLANES as usize,
    )?;
    Ok(())
}

/// A sun aimed: its photons leave the smaller disc that covers only the
/// specular objects' bounding ball, each carrying the same irradiance over
/// that disc's area (no cell table: the disc is the aim).
fn aim_sun(
    gpu: &mut GpuLight,
    direction: Vec3,
    angular_diameter: f32,
    full: f32,
    boxes: &[(Vec3, Vec3)],
) {
    let Some((lo, hi)) = union(boxes) else {
        return;
    };
    let (ball_centre, ball_radius) = super::bounding_ball(lo, hi);
    let (centre, radius) = super::sun_disc(direction, angular_diameter, ball_centre, ball_radius);
    if radius >= full {
        return;
    }
    let shrink = radius / full;
    gpu.position = centre.into();
    gpu.edge_u = (Vec3::from(gpu.edge_u) * shrink).into();
    gpu.edge_v = (Vec3::from(gpu.edge_v) * shrink).into();
    gpu.area *= shrink * shrink;
    gpu.photon_power = (Vec3::from(gpu.photon_power) * (shrink * shrink)).into();
}

/// A sky aimed: its photons are aimed at the ball around the specular
/// objects only, each carrying the same flux over that ball's smaller
/// cross-section.
fn aim_sky(gpu: &mut GpuLight, full: f32, boxes: &[(Vec3, Vec3)]) {
    let Some((lo, hi)) = union(boxes) else {
        return;
    };
    let (centre, radius) = super::sky_ball(lo, hi);
    if radius >= full {
        return;
    }
    let shrink = radius / full;
    gpu.position = centre.into();
    gpu.ball_radius = radius;
    gpu.area *= shrink * shrink;
    gpu.photon_power = (Vec3::from(gpu.photon_power) * (shrink * shrink)).into();
}

/// The box around `boxes`; `None` for none.
fn union(boxes: &[(Vec3, Vec3)]) -> Option<(Vec3, Vec3)> {
    let (first, rest) = boxes.split_first()?;
    Some(
        rest.iter()
            .fold(*first, |(lo, hi), b| (lo.min(b.0), hi.max(b.1))),
    )
}

/// A light with photons `begin..end` of the map.
fn gpu_light(light: &Light, begin: u32, end: u32) -> GpuLight {
    let per_photon = if end > begin {
        light.power() / (end - begin) as f32
    } else {
        Vec3::ZERO
    };
    let mut g = GpuLight {
        photon_begin: begin,
        photon_end: end,
        photon_power: per_photon.into(),
        area: light.area(),
        ..Default::default()
    };
    match light {
        Light::Point {
            position,
            intensity,
            color,
        } => {
            g.kind = LIGHT_POINT;
            g.position = (*position).into();
            g.emission = (*intensity * *color).into();
            g.normal = [0.0, 0.0, -1.0];
        }
        Light::Rect {
            centre,
            edge_u,
            edge_v,
            radiance,
            color,
        } => {
            g.kind = LIGHT_RECT;
            g.position = (*centre).into();
            g.edge_u = (*edge_u).into();
            g.edge_v = (*edge_v).into();
            g.normal = edge_u.cross(*edge_v).normalize().into();
            g.emission = (*radiance * *color).into();
        }
        Light::Sun {
            direction,
            angular_diameter,
            irradiance,
            color,
            disc_centre,
            disc_radius,
        } => {
            g.kind = LIGHT_SUN;
            g.position = (*disc_centre).into();
            let travel = -*direction;
            let (u, v) = travel.any_orthonormal_pair();
            g.edge_u = (u * *disc_radius).into();
            g.edge_v = (v * *disc_radius).into();
            g.normal = travel.into();
            g.emission = (*irradiance * *color).into();
            g.cone_cos = (0.5 * angular_diameter).cos();
            g.cone_solid_angle = 2.0 * std::f32::consts::PI * (1.0 - g.cone_cos);
        }
        Light::Sky {
            radiance,
            color,
            map,
            ball_centre,
            ball_radius,
            ..
        } => {
            g.kind = LIGHT_SKY;
            // Where its map starts is the asset layout's to say.
            if map.is_some() {
                // The shader multiplies by L / pdf of each photon's
                // direction: E[L / pdf] is the map's integral.
                g.photon_power = if end > begin {
                    (light.area() * *radiance * *color / (end - begin) as f32).into()
                } else {
                    [0.0; 3]
                };
            }
            g.position = (*ball_centre).into();
            g.ball_radius = *ball_radius;
            g.normal = [0.0, 0.0, 1.0];
            g.emission = (*radiance * *color).into();
        }
    }
    g
}

/// The shape as the shaders test rays against it (`Primitive`,
/// generated from `crate::abi`), with what every test would otherwise recompute done
/// once here: a rect's unit normal and its edges scaled by 1 / |edge|².
fn primitive(shape: &Shape) -> GpuPrimitive {
    let zero = Vec3::ZERO;
    let (shape, a, b, c, radius, n) = match shape {
        Shape::Rect {
            centre,
            edge_u,
            edge_v,
        } => (
            SHAPE_RECT,
            *centre,
            *edge_u / edge_u.length_squared(),
            *edge_v / edge_v.length_squared(),
            0.0,
            edge_u.cross(*edge_v).normalize(),
        ),
        Shape::Plane { point, normal } => {
            (SHAPE_PLANE, *point, zero, zero, 0.0, normal.normalize())
        }
        Shape::Box { min, max } => (SHAPE_BOX, *min, *max, zero, 0.0, zero),
        Shape::Sphere { centre, radius } => (SHAPE_SPHERE, *centre, zero, zero, *radius, zero),
        Shape::Convex(convex) => {
            let (lo, hi) = convex.bounds();
            (SHAPE_CONVEX, lo, hi, zero, 0.0, zero)
        }
        Shape::Mesh(mesh) => {
            let (lo, hi) = mesh.bounds();
            let smooth = if mesh.normals.is_some() { 1.0 } else { 0.0 };
            (SHAPE_MESH, lo, hi, zero, smooth, zero)
        }
    };
    GpuPrimitive {
        a: a.into(),
        shape,
        b: b.into(),
        material: 0,
        c: c.into(),
        radius,
        n: n.into(),
        planes: 0,
    }
}

#[cfg(test)]
mod feature_tests {
    use super::*;
    use crate::abi::{FEATURE_AIMED, FEATURE_WATER_GRID};

    /// Every feature bit is its own: a shape, light or material kind that
    /// shared a bit with another feature would compile its code into every
    /// scene that has the other (a convex shape's clipping once rode along
    /// with every point light).
    #[test]
    fn every_feature_has_a_bit_of_its_own() {
        let shapes = [
            SHAPE_RECT,
            SHAPE_PLANE,
            SHAPE_BOX,
            SHAPE_SPHERE,
            SHAPE_CONVEX,
            SHAPE_MESH,
        ];
        let lights = [LIGHT_POINT, LIGHT_RECT, LIGHT_SUN, LIGHT_SKY];
        let materials = [MATERIAL_DIFFUSE, MATERIAL_MIRROR, MATERIAL_DIELECTRIC];
        let mut bits: Vec<u32> = shapes.iter().map(|&s| feature_shape(s)).collect();
        bits.extend(lights.iter().map(|&l| feature_light(l)));
        bits.extend(materials.iter().map(|&m| feature_material(m)));
        bits.extend([
            FEATURE_WATER,
            FEATURE_TILES,
            FEATURE_AIMED,
            FEATURE_DISPERSION,
            FEATURE_WATER_GRID,
        ]);
        for (i, a) in bits.iter().enumerate() {
            assert_eq!(a.count_ones(), 1, "feature {i}: {a:#x}");
            for (j, b) in bits[..i].iter().enumerate() {
                assert_ne!(a, b, "features {j} and {i} share bit {a:#x}");
            }
        }
        // Room for the kinds to come: each field's next kind stays inside it.
        assert!(feature_shape(SHAPE_MESH + 1) < crate::abi::FEATURE_LIGHT_BASE);
        assert!(feature_light(LIGHT_SKY + 1) <= crate::abi::FEATURE_MATERIAL_BASE);
        assert!(feature_material(MATERIAL_DIELECTRIC + 1) < FEATURE_WATER);
    }
}
