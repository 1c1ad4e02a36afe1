//! What the scene's files hold, in one texel buffer as the device reads it
//! (`asset_texels` in glsl/scene.glsl): the meshes' BVH nodes, triangles
//! and normals (`mesh::pack`), then each sky light's map (`sky_map`).

use super::mesh::{self, MeshLayout};
use super::{Light, Scene};
use crate::abi::SKY_MAP_NONE;

/// Where everything starts, in texels of 16 bytes.
#[derive(Clone, Debug, Default)]
pub struct AssetLayout {
    pub meshes: MeshLayout,
    /// Each light's map (SKY_MAP_NONE: none), in the scene's order.
    pub light_maps: Vec<u32>,
    /// All of them, at least one (a buffer cannot be empty).
    pub texel_count: u64,
}

impl AssetLayout {
    pub fn of(scene: &Scene) -> Self {
        let meshes = MeshLayout::of(scene.meshes());
        let mut texel_count = meshes.texel_count();
        let light_maps = scene
            .lights
            .iter()
            .map(|light| match light {
                Light::Sky { map: Some(map), .. } => {
                    // Past u32, the device cannot index it: the renderer
                    // refuses the scene by its texel count.
                    let at = u32::try_from(texel_count).unwrap_or(SKY_MAP_NONE);
                    texel_count += map.texel_count();
                    at
                }
                _ => SKY_MAP_NONE,
            })
            .collect();
        Self {
            meshes,
            light_maps,
            texel_count,
        }
    }
}

/// The asset texels' bytes, laid out as [`AssetLayout::of`] says.
pub fn pack(scene: &Scene) -> Vec<u8> {
    let mut bytes = mesh::pack(scene.meshes());
    for light in &scene.lights {
        if let Light::Sky {
            map: Some(map),
            rotation,
            ..
        } = light
        {
            bytes.extend(map.pack(*rotation));
        }
    }
    debug_assert_eq!(bytes.len() as u64, 16 * AssetLayout::of(scene).texel_count);
    bytes
}
