//! Aimed emission (`--emit aimed`): a projection map per light. The sphere
//! of directions is cut into equal-area cells (uniform in z = cos θ and in
//! φ); a cell is marked when a direction in it can reach the bounds of a
//! specular object (the water, mirrors, glass). Photons are emitted only into
//! marked cells, uniformly, and carry the fraction of the light's emission
//! those cells stand for, so the irradiance estimate keeps its expectation
//! while far more photons reach the specular objects and are stored.
//!
//! Marking is conservative: each cell is tested with a grid of directions
//! against the bounds grown by a margin, the cells holding the direction to
//! each box's corners and centre are marked, and the marked set is dilated by
//! one cell. For a rectangular light the bounds are also grown by the
//! rectangle's half extent, which covers every emission point on it.

use super::{Light, Material, Scene};
use glam::Vec3;
use std::f32::consts::PI;

/// Cells in z (= cos θ, from +1 down to −1) and in φ.
pub const Z_CELLS: u32 = crate::abi::EMIT_Z_CELLS;
pub const PHI_CELLS: u32 = crate::abi::EMIT_PHI_CELLS;
pub const CELL_COUNT: u32 = Z_CELLS * PHI_CELLS;
/// Test directions per cell and axis.
const SUBSAMPLES: u32 = 4;

/// The marked cells of one light: indices `iz * PHI_CELLS + iφ`.
#[derive(Clone, Debug, PartialEq)]
pub struct ProjectionMap {
    pub cells: Vec<u32>,
}

impl ProjectionMap {
    /// The solid angle of the marked cells, sr.
    pub fn solid_angle(&self) -> f32 {
        self.cells.len() as f32 * (4.0 * PI / CELL_COUNT as f32)
    }
}

/// The centre direction of cell (iz, iφ) offset by (a, b) ∈ [0, 1)² within it.
pub fn cell_direction(iz: u32, iphi: u32, a: f32, b: f32) -> Vec3 {
    let z = 1.0 - 2.0 * (iz as f32 + a) / Z_CELLS as f32;
    let phi = 2.0 * PI * (iphi as f32 + b) / PHI_CELLS as f32;
    let r = (1.0 - z * z).max(0.0).sqrt();
    Vec3::new(r * phi.cos(), r * phi.sin(), z)
}

fn cell_of(d: Vec3) -> (u32, u32) {
    let d = d.normalize();
    let iz = (((1.0 - d.z) * 0.5 * Z_CELLS as f32) as u32).min(Z_CELLS - 1);
    let mut phi = d.y.atan2(d.x);
    if phi < 0.0 {
        phi += 2.0 * PI;
    }
    let iphi = ((phi / (2.0 * PI) * PHI_CELLS as f32) as u32).min(PHI_CELLS - 1);
    (iz, iphi)
}

/// The boxes photons are aimed at: the water's slab and the bounds of every
/// surface with a specular material. `None` when some specular surface is
/// unbounded (an infinite mirror plane): then every direction counts.
pub fn specular_bounds(scene: &Scene) -> Option<Vec<(Vec3, Vec3)>> {
    let mut boxes = Vec::new();
    if let Some(w) = &scene.water {
        let reach = w.amplitude_sum() + 1e-3;
        boxes.push((
            w.min.extend(w.rest_height - reach),
            w.max.extend(w.rest_height + reach),
        ));
    }
    for s in &scene.surfaces {
        if matches!(scene.materials[s.material], Material::Diffuse { .. }) {
            continue;
        }
        boxes.push(s.shape.bounds()?);
    }
    Some(boxes)
}

fn hits_box(o: Vec3, d: Vec3, lo: Vec3, hi: Vec3) -> bool {
    let inv = d.recip();
    let (t0, t1) = ((lo - o) * inv, (hi - o) * inv);
    let enter = t0.min(t1).max_element();
    let exit = t0.max(t1).min_element();
    exit >= enter.max(0.0)
}

/// The projection map of `light` toward `boxes`; `None` when every
/// direction may reach them (the light is inside one), so aiming gains
/// nothing.
pub fn projection_map(light: &Light, boxes: &[(Vec3, Vec3)]) -> Option<ProjectionMap> {
    let (origin, grow) = match light {
        // A sun and a sky are aimed by their discs (`GpuScene::aim_emission`).
        Light::Sun { .. } | Light::Sky { .. } => return None,
        Light::Point { position, .. } => (*position, Vec3::ZERO),
        Light::Rect {
            centre,
            edge_u,
            edge_v,
            ..
        } => (*centre, 0.5 * (edge_u.abs() + edge_v.abs())),
    };
    let boxes: Vec<(Vec3, Vec3)> = boxes
        .iter()
        .map(|(lo, hi)| {
            let margin = grow + Vec3::splat(1e-3 * (*hi - *lo).max_element().max(1e-3));
            (*lo - margin, *hi + margin)
        })
        .collect();
    if boxes
        .iter()
        .any(|(lo, hi)| origin.cmpge(*lo).all() && origin.cmple(*hi).all())
    {
        return None;
    }
    let mut marked = vec![false; CELL_COUNT as usize];
    for iz in 0..Z_CELLS {
        for iphi in 0..PHI_CELLS {
            let hit = (0..SUBSAMPLES * SUBSAMPLES).any(|k| {
                let a = ((k % SUBSAMPLES) as f32 + 0.5) / SUBSAMPLES as f32;
                let b = ((k / SUBSAMPLES) as f32 + 0.5) / SUBSAMPLES as f32;
                let d = cell_direction(iz, iphi, a, b);
                boxes.iter().any(|(lo, hi)| hits_box(origin, d, *lo, *hi))
            });
            marked[(iz * PHI_CELLS + iphi) as usize] = hit;
        }
    }
    // Small or distant boxes: the cells of their corners and centres.
    for (lo, hi) in &boxes {
        for corner in 0..9 {
            let p = if corner == 8 {
                0.5 * (*lo + *hi)
            } else {
                Vec3::new(
                    if corner & 1 == 0 { lo.x } else { hi.x },
                    if corner & 2 == 0 { lo.y } else { hi.y },
                    if corner & 4 == 0 { lo.z } else { hi.z },
                )
            };
            let (iz, iphi) = cell_of(p - origin);
            marked[(iz * PHI_CELLS + iphi) as usize] = true;
        }
    }
    // Dilate by one cell (φ wraps around).
    let mut dilated = marked.clone();
    for iz in 0..Z_CELLS as i32 {
        for iphi in 0..PHI_CELLS as i32 {
            if !marked[(iz as u32 * PHI_CELLS + iphi as u32) as usize] {
                continue;
            }
            for dz in -1..=1 {
                for dp in -1..=1 {
                    let z = iz + dz;
                    if !(0..Z_CELLS as i32).contains(&z) {
                        continue;
                    }
                    let p = (iphi + dp).rem_euclid(PHI_CELLS as i32);
                    dilated[(z as u32 * PHI_CELLS + p as u32) as usize] = true;
                }
            }
        }
    }
    let cells: Vec<u32> = (0..CELL_COUNT).filter(|&c| dilated[c as usize]).collect();
    if cells.len() as u32 == CELL_COUNT {
        return None;
    }
    Some(ProjectionMap { cells })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::LightChoice;

    #[test]
    fn cells_round_trip() {
        for (iz, iphi) in [(0, 0), (5, 17), (127, 255), (64, 128)] {
            assert_eq!(cell_of(cell_direction(iz, iphi, 0.5, 0.5)), (iz, iphi));
        }
    }

    #[test]
    fn the_pool_light_aims_at_the_water_only() {
        let scene = Scene::pool(LightChoice::Point);
        let boxes = specular_bounds(&scene).unwrap();
        let map = projection_map(&scene.lights[0], &boxes).unwrap();
        let fraction = map.solid_angle() / (4.0 * PI);
        // The water below covers well under half the sphere, and every
        // direction that reaches it is marked.
        assert!(fraction > 0.05 && fraction < 0.45, "{fraction}");
        let Light::Point { position, .. } = scene.lights[0] else {
            unreachable!()
        };
        let marked: std::collections::HashSet<u32> = map.cells.iter().copied().collect();
        for i in 0..2000 {
            let t = i as f32 / 2000.0;
            let target = Vec3::new(
                -1.0 + 2.0 * t,
                -1.0 + 2.0 * ((i * 7) % 2000) as f32 / 2000.0,
                0.5,
            );
            let (iz, iphi) = cell_of(target - position);
            assert!(marked.contains(&(iz * PHI_CELLS + iphi)), "{target}");
        }
    }
}
