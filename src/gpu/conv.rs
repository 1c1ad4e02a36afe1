//! Our kinds as Vulkan spells them (as wgpu-hal's conv.rs): the one place a
//! resource kind meets its `vk::DescriptorType`, so the SPIR-V reader
//! (`reflect`) and the pipelines (`pipeline`) depend on this and not on each
//! other.

use ash::vk;

/// The kind of a resource a shader binds (set 0).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BindingKind {
    UniformBuffer,
    StorageBuffer,
    StorageImage,
    /// A buffer's texel view, read as a `(u)samplerBuffer`.
    UniformTexelBuffer,
    /// A buffer's texel view, read and written as a `(u)imageBuffer`.
    StorageTexelBuffer,
}

pub(crate) fn descriptor_type(kind: BindingKind) -> vk::DescriptorType {
    match kind {
        BindingKind::UniformBuffer => vk::DescriptorType::UNIFORM_BUFFER,
        BindingKind::StorageBuffer => vk::DescriptorType::STORAGE_BUFFER,
        BindingKind::StorageImage => vk::DescriptorType::STORAGE_IMAGE,
        BindingKind::UniformTexelBuffer => vk::DescriptorType::UNIFORM_TEXEL_BUFFER,
        BindingKind::StorageTexelBuffer => vk::DescriptorType::STORAGE_TEXEL_BUFFER,
    }
}
