//! The photon map: its layout (shared with GLSL), the CPU sort between the
//! passes, and the sorted-range search the gather does.

mod sort;

pub use sort::{sort_photon_map, sorted_range};

use bytemuck::{Pod, Zeroable};

/// One photon-map slot (`Photon` in glsl/common.glsl, std430, 32 bytes).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Photon {
    pub position: [f32; 3],
    /// A [`PhotonFate`] as u32.
    pub flags: u32,
    /// Direction of travel when it landed (unit).
    pub direction: [f32; 3],
    /// W
    pub power: f32,
}

/// The coordinate every sentinel slot holds: beyond any scene, so it sorts
/// last on every axis and is never within ε of a gather point.
pub const SENTINEL_COORD: f32 = 1.0e30;

/// What became of a photon; only `Stored` slots are photons the gather counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum PhotonFate {
    /// Landed on a diffuse surface after at least one specular event.
    Stored = 0,
    /// Left the scene.
    Escaped = 1,
    /// Hit a diffuse surface straight from the light: pass 2's direct light.
    Direct = 2,
    /// Ran out of bounces.
    Exhausted = 3,
}

impl PhotonFate {
    pub const ALL: [PhotonFate; 4] = [Self::Stored, Self::Escaped, Self::Direct, Self::Exhausted];
}

impl Photon {
    pub fn fate(&self) -> Option<PhotonFate> {
        PhotonFate::ALL.get(self.flags as usize).copied()
    }

    pub fn is_stored(&self) -> bool {
        self.flags == PhotonFate::Stored as u32
    }
}
