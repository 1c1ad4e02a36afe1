//! The scene as the shaders see it (`glsl/common.glsl`, std430). Field order
//! and padding mirror the GLSL exactly; tests/layout.rs checks the offsets
//! against the compiled SPIR-V.

use super::{Light, Scene};
use bytemuck::{Pod, Zeroable};

pub const MAX_WAVES: usize = 16;

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuCamera {
    pub origin: [f32; 3],
    pub tan_half_fov_y: f32,
    pub forward: [f32; 3],
    pub aspect: f32,
    pub right: [f32; 3],
    pub _pad0: f32,
    pub up: [f32; 3],
    pub _pad1: f32,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuLight {
    pub position: [f32; 3],
    pub kind: u32,
    pub edge_u: [f32; 3],
    pub power: f32,
    pub edge_v: [f32; 3],
    pub _pad0: f32,
    pub normal: [f32; 3],
    pub _pad1: f32,
    pub color: [f32; 3],
    pub _pad2: f32,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GpuWave {
    pub amplitude: f32,
    pub kx: f32,
    pub ky: f32,
    pub phase: f32,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub struct GpuScene {
    pub camera: GpuCamera,
    pub light: GpuLight,
    pub tile_albedo_a: [f32; 3],
    pub tile_size: f32,
    pub tile_albedo_b: [f32; 3],
    pub grout_width: f32,
    pub grout_albedo: [f32; 3],
    pub ambient_irradiance: f32,
    pub wall_albedo: [f32; 3],
    pub pool_half_size: f32,
    pub sky_radiance: [f32; 3],
    pub wall_height: f32,
    pub bounds_min: [f32; 3],
    pub water_rest_height: f32,
    pub bounds_max: [f32; 3],
    pub water_ior: f32,
    pub water_amplitude_sum: f32,
    pub water_slope_bound: f32,
    pub wave_count: u32,
    pub _pad0: u32,
    pub waves: [GpuWave; MAX_WAVES],
}

pub const LIGHT_POINT: u32 = 0;
pub const LIGHT_RECT: u32 = 1;

impl GpuScene {
    /// The scene at `time` (s), seen by a camera of the given aspect ratio.
    pub fn new(scene: &Scene, time: f32, aspect: f32) -> Self {
        let cam = &scene.camera;
        let forward = (cam.target - cam.origin).normalize();
        let right = forward.cross(cam.up).normalize();
        let up = right.cross(forward);
        let camera = GpuCamera {
            origin: cam.origin.into(),
            tan_half_fov_y: (cam.fov_y_degrees.to_radians() * 0.5).tan(),
            forward: forward.into(),
            aspect,
            right: right.into(),
            up: up.into(),
            ..Default::default()
        };
        let light = match &scene.light {
            Light::Point {
                position,
                power,
                color,
            } => GpuLight {
                position: (*position).into(),
                kind: LIGHT_POINT,
                power: *power,
                color: (*color).into(),
                normal: [0.0, 0.0, -1.0],
                ..Default::default()
            },
            Light::Rect {
                centre,
                edge_u,
                edge_v,
                power,
                color,
            } => GpuLight {
                position: (*centre).into(),
                kind: LIGHT_RECT,
                edge_u: (*edge_u).into(),
                power: *power,
                edge_v: (*edge_v).into(),
                normal: edge_u.cross(*edge_v).normalize().into(),
                color: (*color).into(),
                ..Default::default()
            },
        };
        let water = &scene.water;
        let mut waves = [GpuWave::default(); MAX_WAVES];
        for (gpu, wave) in waves.iter_mut().zip(&water.waves) {
            *gpu = GpuWave {
                amplitude: wave.amplitude,
                kx: wave.k.x,
                ky: wave.k.y,
                phase: wave.phase_at(time, water.rest_height),
            };
        }
        let (bounds_min, bounds_max) = scene.bounds();
        let pool = &scene.pool;
        GpuScene {
            camera,
            light,
            tile_albedo_a: pool.tile_albedo_a.into(),
            tile_size: pool.tile_size,
            tile_albedo_b: pool.tile_albedo_b.into(),
            grout_width: pool.grout_width,
            grout_albedo: pool.grout_albedo.into(),
            ambient_irradiance: scene.ambient_irradiance,
            wall_albedo: pool.wall_albedo.into(),
            pool_half_size: pool.half_size,
            sky_radiance: scene.sky_radiance.into(),
            wall_height: pool.wall_height,
            bounds_min: bounds_min.into(),
            water_rest_height: water.rest_height,
            bounds_max: bounds_max.into(),
            water_ior: water.ior,
            water_amplitude_sum: water.amplitude_sum(),
            water_slope_bound: water.slope_bound(),
            wave_count: water.waves.len().min(MAX_WAVES) as u32,
            _pad0: 0,
            waves,
        }
    }
}
