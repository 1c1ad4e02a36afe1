//! Push constants of the two passes (`PhotonPassParams`, `GatherParams` in
//! glsl/common.glsl).

use bytemuck::{Pod, Zeroable};

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct PhotonPassParams {
    pub map_side: u32,
    pub seed: u32,
    pub max_bounces: u32,
    /// W per photon: the light's power over the photons emitted.
    pub photon_power: f32,
}

#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub struct GatherParams {
    pub width: u32,
    pub height: u32,
    pub trace_depth: u32,
    pub gather_mode: u32,
    /// Naive: every slot of the map; sorted: the stored count.
    pub photon_count: u32,
    pub sort_axis: u32,
    /// Scene units.
    pub gather_radius: f32,
    pub photon_power: f32,
}

pub const GATHER_NAIVE: u32 = 0;
pub const GATHER_SORTED: u32 = 1;
