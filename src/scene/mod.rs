//! The scene as data: the paper's water pool (floor, walls, a water surface
//! from a sum of physical water waves), a light and a camera. Uploaded to the
//! GPU as one `GpuScene`.

pub mod layout;
mod waves;

pub use layout::{GpuCamera, GpuLight, GpuScene, GpuWave, MAX_WAVES};
pub use waves::{angular_frequency, Wave, GRAVITY};

use glam::{Vec2, Vec3};

/// A pinhole camera.
#[derive(Clone, Debug, PartialEq)]
pub struct Camera {
    pub origin: Vec3,
    pub target: Vec3,
    pub up: Vec3,
    /// Vertical field of view, degrees.
    pub fov_y_degrees: f32,
}

#[derive(Clone, Debug, PartialEq)]
pub enum Light {
    /// Emits uniformly in all directions.
    Point {
        position: Vec3,
        /// Total emitted power, W (radiant intensity is power / 4π W/sr).
        power: f32,
        color: Vec3,
    },
    /// One-sided Lambertian rectangle `centre ± edge_u/2 ± edge_v/2`,
    /// emitting on the side of `edge_u × edge_v`.
    Rect {
        centre: Vec3,
        edge_u: Vec3,
        edge_v: Vec3,
        power: f32,
        color: Vec3,
    },
}

impl Light {
    pub fn power(&self) -> f32 {
        match self {
            Light::Point { power, .. } | Light::Rect { power, .. } => *power,
        }
    }
}

/// Which light the built-in pool uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum LightChoice {
    #[default]
    Point,
    Rect,
}

/// The pool: a floor of tiles at z = 0 over [-half_size, half_size]² and four
/// diffuse walls up to `wall_height`.
#[derive(Clone, Debug, PartialEq)]
pub struct Pool {
    pub half_size: f32,
    pub wall_height: f32,
    pub tile_size: f32,
    pub grout_width: f32,
    pub tile_albedo_a: Vec3,
    pub tile_albedo_b: Vec3,
    pub grout_albedo: Vec3,
    pub wall_albedo: Vec3,
}

/// Water filling the pool up to `rest_height`; its surface is the zero level
/// of φ(x, y, z) = z − h(x, y, t), h = rest + Σ A·sin(k·(x, y) + phase − ω(k)·t).
#[derive(Clone, Debug, PartialEq)]
pub struct Water {
    pub rest_height: f32,
    pub ior: f32,
    pub waves: Vec<Wave>,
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
    pub light: Light,
    pub pool: Pool,
    pub water: Water,
    /// Uniform ambient irradiance on diffuse surfaces, W/m² (a small fill).
    pub ambient_irradiance: f32,
    /// Radiance of rays that leave the scene, W/(m²·sr).
    pub sky_radiance: Vec3,
}

impl Scene {
    /// The paper's evaluation scene: a 2×2 pool with water up to z = 0.5.
    pub fn pool(light: LightChoice) -> Self {
        let light_color = Vec3::new(1.0, 0.97, 0.9);
        let light = match light {
            LightChoice::Point => Light::Point {
                position: Vec3::new(0.35, -0.25, 1.6),
                power: 120.0,
                color: light_color,
            },
            LightChoice::Rect => Light::Rect {
                // Facing down (edge_u × edge_v = −z).
                centre: Vec3::new(0.35, -0.25, 1.6),
                edge_u: Vec3::new(0.0, 0.3, 0.0),
                edge_v: Vec3::new(0.3, 0.0, 0.0),
                power: 60.0,
                color: light_color,
            },
        };
        // Directional waves (amplitude m, wave vector rad/m, phase rad),
        // wavelengths 0.2 – 0.6 m: capillary-gravity ripples a pool shows.
        let waves = [
            (0.0065, Vec2::new(11.0, 3.0), 0.0),
            (0.0050, Vec2::new(-4.0, 13.5), 1.3),
            (0.0036, Vec2::new(17.0, -9.0), 2.1),
            (0.0030, Vec2::new(-14.0, -18.0), 4.0),
            (0.0024, Vec2::new(25.0, 11.0), 0.7),
            (0.0018, Vec2::new(-6.0, 29.0), 5.2),
        ]
        .into_iter()
        .map(|(amplitude, k, phase)| Wave {
            amplitude,
            k,
            phase,
        })
        .collect();
        Scene {
            camera: Camera {
                origin: Vec3::new(0.0, -1.45, 2.9),
                target: Vec3::new(0.0, -0.12, 0.0),
                up: Vec3::Z,
                fov_y_degrees: 48.0,
            },
            light,
            pool: Pool {
                half_size: 1.0,
                wall_height: 0.8,
                tile_size: 0.2,
                grout_width: 0.012,
                tile_albedo_a: Vec3::new(0.55, 0.78, 0.85),
                tile_albedo_b: Vec3::new(0.72, 0.88, 0.92),
                grout_albedo: Vec3::new(0.12, 0.2, 0.26),
                wall_albedo: Vec3::new(0.8, 0.82, 0.8),
            },
            water: Water {
                rest_height: 0.5,
                ior: 1.33,
                waves,
            },
            ambient_irradiance: 0.25,
            sky_radiance: Vec3::new(0.35, 0.45, 0.6),
        }
    }

    /// Where photons can land: the pool's box.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let s = self.pool.half_size;
        (
            Vec3::new(-s, -s, 0.0),
            Vec3::new(s, s, self.pool.wall_height),
        )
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
}
