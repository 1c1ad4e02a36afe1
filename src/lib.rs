//! caustics: caustics by hybrid CPU/GPU photon mapping on raw Vulkan.

pub mod gpu;
pub mod shaders;
