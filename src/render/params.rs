//! Push constants of the two passes (`PhotonPassParams`, `GatherParams` in
//! glsl/common.glsl), the records pass 2's stages hand each other
//! (`PixelPath`, `ShadingPoint`, `DirectResult`, `GatherResult`, `HitQueue`),
//! and the gather pass's specialization constants (`GatherConstants`, the
//! `constant_id`s of glsl/gather_stages.glsl).

use bytemuck::{Pod, Zeroable};

pub use crate::abi::PhotonPassParams;

pub use crate::abi::GatherParams;

pub use crate::abi::AccumulateParams;

pub use crate::abi::PixelPath;

pub use crate::abi::ShadingPoint;

pub use crate::abi::DirectResult;

pub use crate::abi::GatherResult;

pub use crate::abi::HitQueue;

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
