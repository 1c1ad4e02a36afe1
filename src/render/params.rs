//! Push constants of the two passes (`PhotonPassParams`, `GatherParams` in
//! glsl/common.glsl), the records pass 2's stages hand each other
//! (`PixelPath`, `ShadingPoint`, `DirectResult`, `GatherResult`, `HitQueue`),
//! and the gather pass's specialization constants (`GatherConstants`, the
//! `constant_id`s of glsl/gather_stages.glsl).

use bytemuck::{Pod, Zeroable};

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct PhotonPassParams {
    pub map_side: u32,
    pub seed: u32,
    pub max_bounces: u32,
    /// 1: photons are stored at direct hits too (the map holds all light).
    pub store_direct: u32,
    /// Iterations of the shader's last loop, which tells whether the
    /// device's limit on loop iterations cut a trace short.
    pub loop_probe: u32,
    pub _pad0: u32,
    pub _pad1: u32,
    pub _pad2: u32,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GatherParams {
    pub width: u32,
    pub height: u32,
    /// Naive: every slot of the map; sorted: the stored count.
    pub photon_count: u32,
    pub sort_axis: u32,
    /// Scene units.
    pub gather_radius: f32,
    /// As in `PhotonPassParams`.
    pub loop_probe: u32,
    /// The band of image rows the stages work on.
    pub band_first_row: u32,
    pub band_rows: u32,
    /// Grid gather: the cell grid (see `photon::Grid`).
    pub grid_min: [f32; 3],
    /// The margin photons are filed in rows with (`Grid::reach`).
    pub grid_reach: f32,
    pub cell_size: [f32; 3],
    /// Progressive rendering: the pass, from 0 (which samples pixel
    /// centres and the rect lights' cell centres).
    pub pass_index: u32,
    pub inv_cell_size: [f32; 3],
    /// `progressive::pass_seed(seed, pass_index)`.
    pub pass_seed: u32,
    pub grid_dims: [u32; 3],
    /// The render's seed, the same in every pass (each pixel's sequence
    /// of camera samples is keyed by it).
    pub seed: u32,
}

/// Push constants of glsl/accumulate.comp.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct AccumulateParams {
    pub width: u32,
    pub height: u32,
    /// 1: the sums are set to this pass, not added to.
    pub first_pass: u32,
    pub _pad0: u32,
}

/// Per pixel of a band: the sky its camera walk saw and its queued hits.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct PixelPath {
    pub sky: [f32; 3],
    pub first_hit: u32,
    pub hit_count: u32,
    pub loop_limit: u32,
    pub _pad0: u32,
    pub _pad1: u32,
}

/// One queued diffuse hit of a camera path.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct ShadingPoint {
    pub position: [f32; 3],
    pub _pad0: u32,
    pub normal: [f32; 3],
    pub _pad1: u32,
    pub weight: [f32; 3],
    pub _pad2: u32,
}

/// Direct irradiance at one queued hit.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct DirectResult {
    pub irradiance: [f32; 3],
    pub loop_limit: u32,
}

/// What one queued hit sends along its path, and its gather counts.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GatherResult {
    pub radiance: [f32; 3],
    pub visited: u32,
    pub contributing: u32,
    pub loop_limit: u32,
    pub _pad0: u32,
    pub _pad1: u32,
}

/// The hit queue's length and the indirect dispatch over it.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct HitQueue {
    pub groups_x: u32,
    pub groups_y: u32,
    pub groups_z: u32,
    pub count: u32,
}

impl HitQueue {
    /// Before a band's walk: empty, and a dispatch of no workgroups.
    pub const EMPTY: Self = Self {
        groups_x: 0,
        groups_y: 1,
        groups_z: 1,
        count: 0,
    };
}

/// The pipelines' specialization constants, fixed when they are made: field
/// i is `constant_id = i`, so only the chosen paths are compiled. Pass 2
/// takes them all; pass 1 the scene's (its features and counts).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct GatherConstants {
    /// `GpuScene::features`: what the scene holds.
    pub scene_features: u32,
    pub gather_mode: u32,
    pub kernel: u32,
    pub output_kind: u32,
    /// 1: no shadow rays; the direct light is in the photon map.
    pub direct_from_photons: u32,
    /// Specular bounces followed along a camera path, 1 to 4.
    pub trace_depth: u32,
    /// The scene's lights, primitives and waves: the loops over them get
    /// constant bounds (glsl/scene.glsl).
    pub light_count: u32,
    pub primitive_count: u32,
    pub wave_count: u32,
}

impl GatherConstants {
    /// The constants as `ComputePipeline::new` takes them.
    pub fn words(&self) -> [u32; 9] {
        bytemuck::cast(*self)
    }
}

/// A count constant's default: the shaders read the count from the scene.
pub const COUNT_FROM_SCENE: u32 = u32::MAX;

pub use crate::photon::radix::{SortCount, SortParams};

/// The probe loop's iteration count (`loop_probe` in both passes' push
/// constants): any count the compiler cannot see; 2 costs least.
pub const LOOP_PROBE: u32 = 2;
pub use crate::abi::{
    GATHER_GRID, GATHER_NAIVE, GATHER_SORTED, KERNEL_BOX, KERNEL_CONE, OUTPUT_IRRADIANCE,
    OUTPUT_RADIANCE,
};
