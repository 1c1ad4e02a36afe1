//! The file's structure, as serde reads it: one struct a table, each field
//! a checked value (`values`), the tables kept with their spans for errors.

use super::values::*;
use serde::Deserialize;
use std::collections::BTreeMap;
use toml::Spanned;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SceneSpec {
    #[serde(default)]
    pub(super) render: crate::settings::RenderOverrides,
    pub(super) camera: Spanned<CameraSpec>,
    #[serde(default)]
    pub(super) light: Vec<Spanned<LightSpec>>,
    #[serde(default)]
    pub(super) materials: BTreeMap<String, Spanned<MaterialSpec>>,
    pub(super) floor: Option<Spanned<FloorSpec>>,
    pub(super) walls: Option<Spanned<WallsSpec>>,
    #[serde(default)]
    pub(super) surface: Vec<Spanned<SurfaceSpec>>,
    pub(super) water: Option<Spanned<WaterSpec>>,
    pub(super) ambient: Option<NonNegative>,
    pub(super) sky: Option<Rgb>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct CameraSpec {
    pub(super) kind: CameraKind,
    pub(super) origin: V3,
    pub(super) target: Option<V3>,
    pub(super) up: Option<V3>,
    pub(super) fov: Option<Positive>,
    pub(super) direction: Option<V3>,
    pub(super) width: Option<Positive>,
    pub(super) height: Option<Positive>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct LightSpec {
    pub(super) kind: LightKind,
    pub(super) position: Option<V3>,
    pub(super) intensity: Option<NonNegative>,
    pub(super) centre: Option<V3>,
    pub(super) normal: Option<V3>,
    pub(super) edge_u: Option<V3>,
    pub(super) edge_v: Option<V3>,
    pub(super) size: Option<Exactly<Positive, 2>>,
    pub(super) radiance: Option<NonNegative>,
    pub(super) power: Option<NonNegative>,
    pub(super) color: Option<Rgb>,
    /// sun: toward it, or its elevation and azimuth (degrees)
    pub(super) direction: Option<V3>,
    pub(super) elevation: Option<Finite>,
    pub(super) azimuth: Option<Finite>,
    /// sun: degrees
    pub(super) angular_diameter: Option<Finite>,
    /// sun: W/m² across its rays, or lux
    pub(super) irradiance: Option<NonNegative>,
    pub(super) illuminance: Option<NonNegative>,
    /// sun: a black body's colour, K, instead of `color`
    pub(super) temperature: Option<Positive>,
    /// sky: an equirectangular map, relative to the scene file; degrees
    /// about +z; the factor its texels are multiplied by
    pub(super) file: Option<String>,
    pub(super) rotation: Option<Finite>,
    pub(super) scale: Option<NonNegative>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct MaterialSpec {
    pub(super) kind: MaterialKind,
    pub(super) albedo: Option<Albedo>,
    pub(super) tiles: Option<TilesSpec>,
    pub(super) reflectance: Option<Albedo>,
    pub(super) ior: Option<Ior>,
    pub(super) abbe: Option<Abbe>,
    pub(super) sellmeier: Option<SellmeierSpec>,
}

/// Sellmeier coefficients: n² = 1 + Σ bᵢλ²/(λ² − cᵢ), λ in µm.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SellmeierSpec {
    pub(super) b: Vec<Finite>,
    pub(super) c: Vec<Finite>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct TilesSpec {
    pub(super) size: Positive,
    pub(super) albedo_b: Albedo,
    pub(super) grout: Option<NonNegative>,
    pub(super) grout_albedo: Option<Albedo>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FloorSpec {
    pub(super) min: V2,
    pub(super) max: V2,
    pub(super) height: Option<Finite>,
    pub(super) material: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct WallsSpec {
    pub(super) height: Positive,
    pub(super) material: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SurfaceSpec {
    pub(super) kind: ShapeKind,
    pub(super) material: String,
    pub(super) centre: Option<V3>,
    pub(super) edge_u: Option<V3>,
    pub(super) edge_v: Option<V3>,
    pub(super) point: Option<V3>,
    pub(super) normal: Option<V3>,
    pub(super) min: Option<V3>,
    pub(super) max: Option<V3>,
    pub(super) radius: Option<Positive>,
    /// convex: [nx, ny, nz, offset] per bounding plane, normals outward
    pub(super) planes: Option<Vec<Exactly<Finite, 4>>>,
    /// prism: the triangle it sweeps, and the sweep
    pub(super) vertices: Option<Exactly<V3, 3>>,
    pub(super) axis: Option<V3>,
    /// mesh: the OBJ or PLY file (relative to the scene file), its shading,
    /// and where it goes: scale, then rotate, then translate, or a matrix
    pub(super) file: Option<String>,
    pub(super) smooth: Option<bool>,
    pub(super) scale: Option<Scale>,
    pub(super) rotate: Option<Rotate>,
    pub(super) translate: Option<V3>,
    /// row-major, the last row [0, 0, 0, 1]
    pub(super) matrix: Option<Exactly<Exactly<Finite, 4>, 4>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct WaterSpec {
    pub(super) min: Option<V2>,
    pub(super) max: Option<V2>,
    pub(super) rest_height: Finite,
    pub(super) ior: Option<Ior>,
    pub(super) abbe: Option<Abbe>,
    pub(super) sellmeier: Option<SellmeierSpec>,
    #[serde(default)]
    pub(super) waves: Vec<WaveSpec>,
    pub(super) simulation: Option<SimulationSpec>,
}

/// `[water.simulation]`: the damped wave equation on a grid.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SimulationSpec {
    pub(super) resolution: Option<
        Count<
            { crate::scene::simulation::MIN_GRID_SIDE },
            { crate::scene::simulation::MAX_GRID_SIDE },
        >,
    >,
    pub(super) damping: Option<NonNegative>,
    pub(super) speed: Option<Positive>,
    pub(super) step: Option<Positive>,
    #[serde(default)]
    pub(super) drops: Vec<DropSpec>,
    pub(super) rain: Option<RainSpec>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct DropSpec {
    pub(super) centre: V2,
    pub(super) time: Option<NonNegative>,
    pub(super) amplitude: Finite,
    pub(super) radius: Positive,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RainSpec {
    /// drops a second
    pub(super) rate: Positive,
    pub(super) amplitude: Finite,
    pub(super) radius: Positive,
    pub(super) seed: Option<u32>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct WaveSpec {
    pub(super) amplitude: Finite,
    pub(super) k: V2,
    pub(super) phase: Option<Finite>,
}
