//! Pass 1 as the reference traces it: `glsl/photon_trace.comp` (emission,
//! aimed directions, the bounces), on the same random numbers.

use super::*;

pub(super) fn cosine_hemisphere(n: Vec3, u: f32, v: f32) -> Vec3 {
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

pub(super) fn uniform_sphere(u: f32, v: f32) -> Vec3 {
    let z = 1.0 - 2.0 * u;
    let r = (1.0 - z * z).max(0.0).sqrt();
    let a = 2.0 * PI * v;
    Vec3::new(r * a.cos(), r * a.sin(), z)
}

/// `aimed_direction` in glsl/photon_trace.comp.
pub(super) fn aimed_direction(light: &GpuLight, emit_cells: &[u32], u: Vec2) -> Vec3 {
    use crate::scene::emission::{PHI_CELLS, Z_CELLS};
    let count = light.emit_cell_count;
    let t = u.x * count as f32;
    let k = (t as u32).min(count - 1);
    let within = (t - k as f32).min(0.999_999_94);
    let cell = emit_cells[(light.emit_cell_offset + k) as usize];
    let (iz, iphi) = (cell / PHI_CELLS, cell % PHI_CELLS);
    let z = 1.0 - 2.0 * (iz as f32 + within) / Z_CELLS as f32;
    let phi = 2.0 * PI * (iphi as f32 + u.y) / PHI_CELLS as f32;
    let r = (1.0 - z * z).max(0.0).sqrt();
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

use crate::abi::EMISSION_SALT;

/// `emission_pair` in glsl/photon_trace.comp: the two numbers that pick
/// photon `index`'s direction from light `j` (stream 0: in the order of the
/// first) or a rect or sky light's point of emission (stream 1: the
/// index-shuffled Sobol sequence, not tied to the direction).
pub(super) fn emission_pair(light: &GpuLight, j: u32, index: u32, seed: u32, stream: u32) -> Vec2 {
    let seed = rng_init(seed ^ EMISSION_SALT, 2 * j + stream);
    let slot = index - light.photon_begin;
    Vec2::from(match stream {
        0 => ordered_sobol_2d(slot, light.photon_end - light.photon_begin, seed),
        _ => sobol_2d(slot, seed),
    })
}

/// Photon `index` of pass 1, as the GPU traces it; `emit_cells` is the
/// aimed-emission table (empty for uniform emission).
pub fn trace_photon(
    scene: &GpuScene,
    params: &PhotonPassParams,
    emit_cells: &[u32],
    index: u32,
) -> Photon {
    trace_photon_through(&SceneTracer::new(scene), scene, params, emit_cells, index)
}

/// `trace_photon` through `tracer`'s scene (a simulated water's grid too).
pub fn trace_photon_through(
    tracer: &SceneTracer<'_>,
    scene: &GpuScene,
    params: &PhotonPassParams,
    emit_cells: &[u32],
    index: u32,
) -> Photon {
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
            let dir = aimed_direction(light, emit_cells, u);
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
    } else if light.kind == LIGHT_SKY {
        let u = emission_pair(light, j as u32, index, params.seed, 0);
        let toward = if light.map_texel != SKY_MAP_NONE {
            let sky = sky_map::sample(tracer.assets, light.map_texel, u);
            if sky.pdf <= 0.0 {
                return Photon {
                    position: [SENTINEL_COORD; 3],
                    flags: PhotonFate::Escaped as u32,
                    power: [0.0; 3],
                    direction: encode_direction(-sky.direction),
                };
            }
            power *= sky.radiance / sky.pdf;
            sky.direction
        } else {
            let sin_t = (1.0 - u.x * u.x).max(0.0).sqrt();
            let phi = 2.0 * PI * u.y;
            Vec3::new(sin_t * phi.cos(), sin_t * phi.sin(), u.x)
        };
        let at = emission_pair(light, j as u32, index, params.seed, 1);
        let (r, a) = (at.x.sqrt() * light.ball_radius, 2.0 * PI * at.y);
        let t = if toward.x.abs() < 0.9 {
            toward.cross(Vec3::X)
        } else {
            toward.cross(Vec3::Y)
        }
        .normalize();
        let b = toward.cross(t);
        let origin =
            v3(light.position) + 2.0 * light.ball_radius * toward + r * (a.cos() * t + a.sin() * b);
        (origin, -toward)
    } else if light.kind == LIGHT_SUN {
        let at = emission_pair(light, j as u32, index, params.seed, 1);
        let (r, phi) = (at.x.sqrt(), 2.0 * PI * at.y);
        let origin =
            v3(light.position) + r * (phi.cos() * v3(light.edge_u) + phi.sin() * v3(light.edge_v));
        let u = emission_pair(light, j as u32, index, params.seed, 0);
        (origin, sun_ray_direction(light, u))
    } else {
        let u = emission_pair(light, j as u32, index, params.seed, 0);
        let dir = if aimed {
            aimed_direction(light, emit_cells, u)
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
    let mut lambda = 0.0;
    for _ in 0..params.max_bounces {
        let Some(hit) = tracer.intersect(origin, dir, 1.0e30) else {
            return finish(PhotonFate::Escaped, origin, dir, power);
        };
        match tracer.material_kind(&hit) {
            MATERIAL_DIELECTRIC => {
                if tracer.picks_wavelength(&hit, lambda) {
                    lambda = sample_wavelength(rng.next_f32());
                    power *= spectral_weight(scene, lambda);
                }
                let f = tracer.dielectric_interface(dir, &hit, lambda);
                if rng.next_f32() < f.reflectance {
                    dir = reflect(dir, f.normal);
                    origin = hit.position + SURFACE_EPSILON * f.geometric;
                } else {
                    dir = refract(dir, f.normal, f.eta).normalize();
                    origin = hit.position - SURFACE_EPSILON * f.geometric;
                }
                specular = true;
            }
            MATERIAL_MIRROR => {
                power *= v3(tracer.material(&hit).unwrap().color);
                origin = hit.position + SURFACE_EPSILON * facing_normal(dir, hit.normal);
                dir = reflect(dir, mirror_normal(dir, &hit));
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
    trace_photon_map_through(&SceneTracer::new(scene), scene, params, emit_cells)
}

/// `trace_photon_map` through `tracer`'s scene.
pub fn trace_photon_map_through(
    tracer: &SceneTracer<'_>,
    scene: &GpuScene,
    params: &PhotonPassParams,
    emit_cells: &[u32],
) -> Vec<Photon> {
    let count = params.map_side * params.map_side;
    (0..count)
        .map(|i| trace_photon_through(tracer, scene, params, emit_cells, i))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::emission::{PHI_CELLS, Z_CELLS};
    use crate::scene::{LightChoice, Scene};

    /// Aimed emission keeps the net's stratification inside each cell: the
    /// photons of a cell fall evenly into its four quarters (halves in z
    /// and in φ), far more evenly than independent photons would
    /// (variance / mean 3/4 for a quarter's count).
    #[test]
    fn aimed_directions_are_stratified_within_their_cells() {
        let scene = Scene::pool(LightChoice::Point);
        let photons = 1u32 << 18;
        let mut gpu = GpuScene::new(&scene, 0.0, 1.0, photons).unwrap();
        let table = gpu.aim_emission(&scene);
        let light = gpu.lights()[0];
        assert!(light.emit_cell_count > 0 && light.photon_end == photons);
        let mut quarters = std::collections::HashMap::<(u32, u32), [u32; 4]>::new();
        for index in 0..photons {
            let u = emission_pair(&light, 0, index, 7, 0);
            let d = aimed_direction(&light, &table, u);
            let z = (1.0 - d.z) * 0.5 * Z_CELLS as f32;
            let phi = d.y.atan2(d.x).rem_euclid(2.0 * PI) / (2.0 * PI) * PHI_CELLS as f32;
            let quarter = (z.fract() >= 0.5) as usize + 2 * (phi.fract() >= 0.5) as usize;
            quarters.entry((z as u32, phi as u32)).or_default()[quarter] += 1;
        }
        let counts: Vec<f64> = quarters.values().flatten().map(|&c| c as f64).collect();
        let mean = counts.iter().sum::<f64>() / counts.len() as f64;
        let variance = counts.iter().map(|c| (c - mean).powi(2)).sum::<f64>() / counts.len() as f64;
        assert!(mean > 8.0, "{mean} photons a quarter");
        assert!(
            variance / mean < 0.25,
            "variance / mean {}",
            variance / mean
        );
    }
}
