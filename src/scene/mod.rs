//! The scene as data: a camera, lights, materials, surfaces and the water
//! surface of a wave simulation, in SI units (metres, watts). Built in
//! ([`Scene::pool`], the paper's water pool) or read from a TOML file
//! ([`file`]); uploaded to the GPU as one [`GpuScene`].

pub mod assets;
mod convex;
pub mod emission;
pub mod file;
pub mod layout;
pub mod mesh;
pub mod simulation;
pub mod sky_map;
mod waves;

pub use crate::spectrum::Ior;
pub use convex::Convex;
pub use layout::{GpuCamera, GpuLight, GpuMaterial, GpuPrimitive, GpuScene, GpuWave};
pub use layout::{MAX_LIGHTS, MAX_MATERIALS, MAX_PRIMITIVES, MAX_WAVES, SCENE_TEXEL_BYTES};
pub use mesh::Mesh;
pub use simulation::{Drop, Rain, Simulation};
pub use sky_map::SkyMap;
pub use waves::{angular_frequency, Wave, GRAVITY};

use glam::{Vec2, Vec3};
use std::f32::consts::PI;

#[derive(Clone, Debug, PartialEq)]
pub enum Camera {
    Pinhole {
        origin: Vec3,
        target: Vec3,
        up: Vec3,
        /// Vertical field of view, degrees.
        fov_y_degrees: f32,
    },
    /// Parallel rays along `direction` from a `width` × `height` (m) window
    /// centred on `origin`.
    Orthographic {
        origin: Vec3,
        direction: Vec3,
        up: Vec3,
        width: f32,
        height: f32,
    },
}

impl Camera {
    /// Radians of orbit a pixel of drag turns (`caustics view`).
    pub const ORBIT_PER_PIXEL: f32 = 0.005;
    /// The zoom factor a wheel line gives (`caustics view`).
    pub const ZOOM_PER_LINE: f32 = 0.9;
    /// A pan's slide a pixel, as a share of the distance to the target (of
    /// an orthographic window's height) (`caustics view`).
    pub const PAN_PER_PIXEL: f32 = 0.002;

    /// A drag of (dx, dy) pixels in a viewer: right turns the view right
    /// (the camera left about its target), down lifts the camera.
    pub fn drag(&mut self, dx: f32, dy: f32) {
        self.orbit(-dx * Self::ORBIT_PER_PIXEL, dy * Self::ORBIT_PER_PIXEL);
    }

    /// A pan of (dx, dy) pixels in a viewer (a middle-button drag): the
    /// camera and what it looks at slide across the view, the scene
    /// following the cursor, PAN_PER_PIXEL a pixel.
    pub fn pan(&mut self, dx: f32, dy: f32) {
        let slide = |forward: Vec3, up: Vec3, scale: f32| {
            let right = forward.cross(up).normalize_or_zero();
            let up = right.cross(forward).normalize_or_zero();
            (-dx * right + dy * up) * (scale * Self::PAN_PER_PIXEL)
        };
        match self {
            Camera::Pinhole {
                origin, target, up, ..
            } => {
                let to = *target - *origin;
                let by = slide(to.normalize_or_zero(), *up, to.length());
                *origin += by;
                *target += by;
            }
            Camera::Orthographic {
                origin,
                direction,
                up,
                height,
                ..
            } => *origin += slide(direction.normalize_or_zero(), *up, *height),
        }
    }

    /// `lines` of a wheel in a viewer: forward (positive) comes nearer.
    pub fn wheel(&mut self, lines: f32) {
        self.zoom(Self::ZOOM_PER_LINE.powf(lines));
    }

    /// Turns the camera about the point it looks at (a pinhole's target;
    /// an orthographic camera about its own origin): `azimuth` radians
    /// about +z, `elevation` radians up toward +z (kept off the poles).
    pub fn orbit(&mut self, azimuth: f32, elevation: f32) {
        let turn = |d: Vec3| {
            let (r, a) = (d.length(), d.y.atan2(d.x) + azimuth);
            let e = (d.z / r).clamp(-1.0, 1.0).asin() + elevation;
            let e = e.clamp(-1.5, 1.5);
            r * Vec3::new(e.cos() * a.cos(), e.cos() * a.sin(), e.sin())
        };
        match self {
            Camera::Pinhole { origin, target, .. } => *origin = *target + turn(*origin - *target),
            Camera::Orthographic { direction, .. } => *direction = -turn(-*direction),
        }
    }

    /// Moves a pinhole toward what it looks at (an orthographic camera's
    /// window shrinks): `factor` < 1 nearer, > 1 farther.
    pub fn zoom(&mut self, factor: f32) {
        let factor = factor.clamp(0.01, 100.0);
        match self {
            Camera::Pinhole { origin, target, .. } => {
                *origin = *target + (*origin - *target) * factor
            }
            Camera::Orthographic { width, height, .. } => {
                *width *= factor;
                *height *= factor;
            }
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub enum Light {
    /// Emits uniformly in all directions.
    Point {
        position: Vec3,
        /// Radiant intensity, W/sr (per channel, times `color`).
        intensity: f32,
        color: Vec3,
    },
    /// One-sided Lambertian rectangle `centre ± edge_u/2 ± edge_v/2`,
    /// emitting on the side of `edge_u × edge_v`.
    Rect {
        centre: Vec3,
        edge_u: Vec3,
        edge_v: Vec3,
        /// W/(m²·sr) (per channel, times `color`).
        radiance: f32,
        color: Vec3,
    },
    /// A distant disc of the sky: light arriving from within a cone of
    /// `angular_diameter` about `direction` (0: a directional light). Its
    /// photons leave a disc upstream of the scene that covers all of it
    /// (`Scene::fit_sun_discs`).
    Sun {
        /// Unit, toward the sun.
        direction: Vec3,
        /// Radians.
        angular_diameter: f32,
        /// W/m² across its rays (per channel, times `color`).
        irradiance: f32,
        color: Vec3,
        /// The disc its photons leave: centre and radius, m.
        disc_centre: Vec3,
        disc_radius: f32,
    },
    /// The sky as a light: a constant radiance from every direction above
    /// the horizon, or a map's radiance from every direction. Its photons
    /// come from every such direction through a disc across it that covers
    /// the ball around the scene (`Scene::fit_sun_discs`).
    Sky {
        /// W/(m²·sr) (per channel, times `color`); with a map, the scale
        /// its texels are multiplied by.
        radiance: f32,
        color: Vec3,
        /// An equirectangular map, turned by `rotation` (radians about +z;
        /// see `sky_map`).
        map: Option<std::sync::Arc<SkyMap>>,
        rotation: f32,
        ball_centre: Vec3,
        ball_radius: f32,
    },
}

impl Light {
    /// How far a viewer's key press moves a point or rect light, as a
    /// share of the scene's size (`Scene::nudge_light`).
    pub const NUDGE_PER_STEP: f32 = 0.05;
    /// The degrees of azimuth (a step of x) and of elevation (a step of y)
    /// a key press turns a sun, and of rotation (x) a sky map.
    pub const SUN_AZIMUTH_PER_STEP: f32 = 5.0;
    pub const SUN_ELEVATION_PER_STEP: f32 = 2.0;
    pub const SKY_ROTATION_PER_STEP: f32 = 5.0;

    /// A viewer's nudge of the light by `steps` (a key press each, x and y
    /// on the floor, z up): a point or rect light moves `reach` metres a
    /// step; a sun turns SUN_AZIMUTH_PER_STEP a step of x and
    /// SUN_ELEVATION_PER_STEP a step of y (kept between 1° and 89°); a sky
    /// turns its map SKY_ROTATION_PER_STEP a step of x.
    /// `Scene::nudge_light` fits the suns' discs again after.
    pub fn nudge(&mut self, steps: Vec3, reach: f32) {
        match self {
            Light::Point { position, .. } => *position += steps * reach,
            Light::Rect { centre, .. } => *centre += steps * reach,
            Light::Sun { direction, .. } => {
                let azimuth = direction.y.atan2(direction.x)
                    + (Self::SUN_AZIMUTH_PER_STEP * steps.x).to_radians();
                let elevation = (direction.z.clamp(-1.0, 1.0).asin()
                    + (Self::SUN_ELEVATION_PER_STEP * steps.y).to_radians())
                .clamp(1f32.to_radians(), 89f32.to_radians());
                *direction = Vec3::new(
                    elevation.cos() * azimuth.cos(),
                    elevation.cos() * azimuth.sin(),
                    elevation.sin(),
                );
            }
            Light::Sky { rotation, .. } => {
                *rotation += (Self::SKY_ROTATION_PER_STEP * steps.x).to_radians()
            }
        }
    }

    /// Total emitted power per channel, W: 4πI for a point light, πLA for a
    /// Lambertian rectangle.
    pub fn power(&self) -> Vec3 {
        match self {
            Light::Point {
                intensity, color, ..
            } => 4.0 * PI * intensity * *color,
            Light::Rect {
                radiance, color, ..
            } => PI * radiance * self.area() * *color,
            Light::Sun {
                irradiance, color, ..
            } => irradiance * self.area() * *color,
            // Through a disc of the ball's cross-section from each of the
            // hemisphere's 2π sr, or of the map's directions.
            Light::Sky {
                radiance,
                color,
                map,
                ..
            } => {
                let integral = map.as_ref().map_or(Vec3::splat(2.0 * PI), |m| m.integral());
                radiance * self.area() * integral * *color
            }
        }
    }

    /// A rect's area; the disc a sun's photons leave.
    pub fn area(&self) -> f32 {
        match self {
            Light::Point { .. } => 0.0,
            Light::Rect { edge_u, edge_v, .. } => edge_u.cross(*edge_v).length(),
            Light::Sun { disc_radius, .. } => PI * disc_radius * disc_radius,
            Light::Sky { ball_radius, .. } => PI * ball_radius * ball_radius,
        }
    }
}

/// The ball around the box [lo, hi]: its centre and half its diagonal.
pub fn bounding_ball(lo: Vec3, hi: Vec3) -> (Vec3, f32) {
    (0.5 * (lo + hi), 0.5 * (hi - lo).length())
}

/// The ball a sky light's photons aim at around the box [lo, hi]: its
/// bounding ball, a little wider.
pub fn sky_ball(lo: Vec3, hi: Vec3) -> (Vec3, f32) {
    let (centre, radius) = bounding_ball(lo, hi);
    (centre, radius * 1.001 + 1e-4)
}

/// The disc upstream of the ball (`centre`, `radius`) that every ray from
/// within the sun's cone through the ball crosses: 2 radii upstream, the
/// ball's radius and the cone's spread over the way down.
pub fn sun_disc(direction: Vec3, angular_diameter: f32, centre: Vec3, radius: f32) -> (Vec3, f32) {
    let distance = 2.0 * radius.max(1e-3);
    let spread = (0.5 * angular_diameter).tan() * 2.0 * distance;
    (
        centre + distance * direction,
        radius * 1.001 + spread + 1e-4,
    )
}

/// Which light the built-in pool uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
pub enum LightChoice {
    #[default]
    Point,
    Rect,
}

/// A checker of two albedos with grout lines, on the two axes across the
/// surface's normal.
#[derive(Clone, Debug, PartialEq)]
pub struct Tiles {
    /// Side of a tile, m.
    pub size: f32,
    /// Width of the grout lines, m.
    pub grout_width: f32,
    /// The albedo of every other tile (the first is the material's albedo).
    pub albedo_b: Vec3,
    pub grout_albedo: Vec3,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Material {
    /// Lambertian: reflected radiance albedo/π · E.
    Diffuse { albedo: Vec3, tiles: Option<Tiles> },
    /// A perfect mirror.
    Mirror { reflectance: Vec3 },
    /// A smooth dielectric in air (glass), Fresnel-weighted; dispersive when
    /// its index depends on the wavelength.
    Dielectric { ior: Ior },
}

#[derive(Clone, Debug, PartialEq)]
pub enum Shape {
    /// `centre ± edge_u/2 ± edge_v/2`, double-sided.
    Rect {
        centre: Vec3,
        edge_u: Vec3,
        edge_v: Vec3,
    },
    /// Infinite, double-sided.
    Plane {
        point: Vec3,
        normal: Vec3,
    },
    /// Axis-aligned.
    Box {
        min: Vec3,
        max: Vec3,
    },
    Sphere {
        centre: Vec3,
        radius: f32,
    },
    /// A convex polyhedron: the points inside all of its planes (closed and
    /// bounded; a prism is five).
    Convex(Convex),
    /// Triangles, in world space, with their BVH.
    Mesh(std::sync::Arc<Mesh>),
}

impl Shape {
    /// The axis-aligned bounds; `None` for an infinite plane.
    pub fn bounds(&self) -> Option<(Vec3, Vec3)> {
        match self {
            Shape::Rect {
                centre,
                edge_u,
                edge_v,
            } => {
                let half = 0.5 * (edge_u.abs() + edge_v.abs());
                Some((*centre - half, *centre + half))
            }
            Shape::Plane { .. } => None,
            Shape::Box { min, max } => Some((*min, *max)),
            Shape::Sphere { centre, radius } => Some((
                *centre - Vec3::splat(*radius),
                *centre + Vec3::splat(*radius),
            )),
            Shape::Convex(convex) => Some(convex.bounds()),
            Shape::Mesh(mesh) => Some(mesh.bounds()),
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Surface {
    pub shape: Shape,
    /// Index into `Scene::materials`.
    pub material: usize,
}

/// A water surface over `[min, max]` in x, y: the zero level of
/// φ(x, y, z) = z − h(x, y, t), h = rest + Σ A·sin(k·(x, y) + phase − ω(k)·t).
/// Air above, water below.
#[derive(Clone, Debug, PartialEq)]
pub struct Water {
    pub min: Vec2,
    pub max: Vec2,
    pub rest_height: f32,
    pub ior: Ior,
    pub waves: Vec<Wave>,
    /// A simulated surface instead of the sines (which then start it).
    pub simulation: Option<Simulation>,
}

impl Water {
    /// The surface height at `p` and time `t` (s).
    pub fn height(&self, p: Vec2, time: f32) -> f32 {
        self.rest_height
            + self
                .waves
                .iter()
                .map(|w| w.height(p, time, self.rest_height))
                .sum::<f32>()
    }

    /// Σ|A|: the surface never leaves rest ± this.
    pub fn amplitude_sum(&self) -> f32 {
        self.waves.iter().map(|w| w.amplitude.abs()).sum()
    }

    /// Σ|A||k|: a bound on |∇h|, which makes φ Lipschitz for the ray march.
    pub fn slope_bound(&self) -> f32 {
        self.waves
            .iter()
            .map(|w| w.amplitude.abs() * w.k.length())
            .sum()
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Scene {
    pub camera: Camera,
    pub lights: Vec<Light>,
    pub materials: Vec<Material>,
    pub surfaces: Vec<Surface>,
    pub water: Option<Water>,
    /// Uniform ambient irradiance on diffuse surfaces, W/m² (a small fill).
    pub ambient_irradiance: f32,
    /// Radiance of rays that leave the scene, W/(m²·sr).
    pub sky_radiance: Vec3,
}

/// The pool's parts, shared by [`Scene::pool`] and the `[floor]` and
/// `[walls]` sections of scene files.
pub mod pool {
    use super::Shape;
    use glam::{Vec2, Vec3};

    /// A floor rectangle over `[min, max]` at height `z`.
    pub fn floor(min: Vec2, max: Vec2, z: f32) -> Shape {
        let centre = 0.5 * (min + max);
        Shape::Rect {
            centre: Vec3::new(centre.x, centre.y, z),
            edge_u: Vec3::new(max.x - min.x, 0.0, 0.0),
            edge_v: Vec3::new(0.0, max.y - min.y, 0.0),
        }
    }

    /// Four walls standing on the floor's edges, `height` tall.
    pub fn walls(min: Vec2, max: Vec2, z: f32, height: f32) -> [Shape; 4] {
        let centre = 0.5 * (min + max);
        let size = max - min;
        let mid_z = z + 0.5 * height;
        let up = Vec3::new(0.0, 0.0, height);
        let wall = |x: f32, y: f32, along: Vec3| Shape::Rect {
            centre: Vec3::new(x, y, mid_z),
            edge_u: along,
            edge_v: up,
        };
        [
            wall(min.x, centre.y, Vec3::new(0.0, size.y, 0.0)),
            wall(max.x, centre.y, Vec3::new(0.0, size.y, 0.0)),
            wall(centre.x, min.y, Vec3::new(size.x, 0.0, 0.0)),
            wall(centre.x, max.y, Vec3::new(size.x, 0.0, 0.0)),
        ]
    }
}

impl Scene {
    /// The paper's evaluation scene: a 2×2 m pool of tiles, water up to
    /// z = 0.5 m, lit by a point light (or a small rectangle) above it.
    /// It is `scenes/pool.toml` (or `scenes/pool-rect.toml`), compiled in: one
    /// definition, which tests/scenes.rs parses too.
    pub fn pool(light: LightChoice) -> Self {
        let (name, text) = match light {
            LightChoice::Point => ("scenes/pool.toml", include_str!("../../scenes/pool.toml")),
            LightChoice::Rect => (
                "scenes/pool-rect.toml",
                include_str!("../../scenes/pool-rect.toml"),
            ),
        };
        file::parse(text, std::path::Path::new(name))
            .unwrap_or_else(|e| panic!("the built-in pool does not parse: {e}"))
            .scene
    }

    /// Where photons can land: the bounds of every finite surface and the
    /// water (infinite planes are left out).
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        let mut grow = |(a, b): (Vec3, Vec3)| {
            lo = lo.min(a);
            hi = hi.max(b);
        };
        self.surfaces
            .iter()
            .filter_map(|s| s.shape.bounds())
            .for_each(&mut grow);
        if let Some(w) = &self.water {
            let reach = w.amplitude_sum();
            grow((
                w.min.extend(w.rest_height - reach),
                w.max.extend(w.rest_height + reach),
            ));
        }
        if lo.x > hi.x {
            // Only planes: a unit box around the origin keeps sizes finite.
            return (Vec3::splat(-0.5), Vec3::splat(0.5));
        }
        (lo, hi)
    }

    /// Where photons can be stored: the box of the diffuse surfaces (where
    /// the photon pass stores them) within `bounds`; an axis-aligned plane
    /// is flat in its axis, another plane spans `bounds`. The grid
    /// gather's grid spans it, so that it spends no cells on space no
    /// photon reaches (a floor's photons fill one layer of rows, not the
    /// scene's height); `bounds` where no surface is diffuse.
    pub fn photon_bounds(&self) -> (Vec3, Vec3) {
        let (outer_lo, outer_hi) = self.bounds();
        let mut lo = Vec3::splat(f32::INFINITY);
        let mut hi = Vec3::splat(f32::NEG_INFINITY);
        let diffuse = self
            .surfaces
            .iter()
            .filter(|s| matches!(self.materials[s.material], Material::Diffuse { .. }));
        for surface in diffuse {
            let (a, b) = match (&surface.shape, surface.shape.bounds()) {
                (_, Some(box_)) => box_,
                (Shape::Plane { point, normal }, None) => {
                    let axis = normal.abs().max_position();
                    let flat = normal.abs()[axis] >= normal.length() * (1.0 - 1e-6);
                    let (mut a, mut b) = (outer_lo, outer_hi);
                    if flat {
                        a[axis] = point[axis];
                        b[axis] = point[axis];
                    }
                    (a, b)
                }
                _ => (outer_lo, outer_hi),
            };
            lo = lo.min(a.max(outer_lo));
            hi = hi.max(b.min(outer_hi));
        }
        if lo.x > hi.x || lo.y > hi.y || lo.z > hi.z {
            return (outer_lo, outer_hi);
        }
        (lo, hi)
    }

    /// The scene size that the gather radius is a fraction of: the largest
    /// extent of `bounds`.
    pub fn size(&self) -> f32 {
        let (lo, hi) = self.bounds();
        (hi - lo).max_element()
    }

    /// The axis of largest extent, which the photon map is sorted on: it
    /// spreads photons furthest, so an ε-slab holds the fewest.
    pub fn sort_axis(&self) -> u32 {
        let (lo, hi) = self.bounds();
        let e = hi - lo;
        if e.x >= e.y && e.x >= e.z {
            0
        } else if e.y >= e.z {
            1
        } else {
            2
        }
    }

    /// The meshes, in the order of the surfaces.
    pub fn meshes(&self) -> impl Iterator<Item = &Mesh> + Clone {
        self.surfaces.iter().filter_map(|s| match &s.shape {
            Shape::Mesh(mesh) => Some(&**mesh),
            _ => None,
        })
    }

    /// Places each sun's photon disc upstream of the whole scene (and each
    /// sky's ball around it), wide
    /// enough that every ray of its cone that can reach the scene's bounds
    /// leaves it; call once the surfaces and the water are in place.
    pub fn fit_sun_discs(&mut self) {
        let (lo, hi) = self.bounds();
        let (centre, radius) = bounding_ball(lo, hi);
        for light in &mut self.lights {
            if let Light::Sun {
                direction,
                angular_diameter,
                disc_centre,
                disc_radius,
                ..
            } = light
            {
                (*disc_centre, *disc_radius) =
                    sun_disc(*direction, *angular_diameter, centre, radius);
            }
            if let Light::Sky {
                ball_centre,
                ball_radius,
                ..
            } = light
            {
                (*ball_centre, *ball_radius) = sky_ball(lo, hi);
            }
        }
    }

    /// A viewer's nudge of light `index` (`Light::nudge`): a point or rect
    /// light moves `Light::NUDGE_PER_STEP` of the scene's size a step; the
    /// suns' discs are fitted again.
    pub fn nudge_light(&mut self, index: usize, steps: Vec3) {
        let reach = Light::NUDGE_PER_STEP * self.size();
        self.lights[index].nudge(steps, reach);
        self.fit_sun_discs();
    }

    /// Total emitted power of all lights per channel, W.
    pub fn emitted_power(&self) -> Vec3 {
        self.lights.iter().map(Light::power).sum()
    }
}
