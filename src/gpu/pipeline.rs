//! Compute pipelines from embedded SPIR-V. Resources are bound with push
//! descriptors (VK_KHR_push_descriptor), so there are no descriptor pools or
//! sets whose lifetimes could dangle past the buffers they point at.

use super::{vk_check, Buffer, Context, GpuError, StorageImage};
use ash::vk;
use std::sync::Arc;

/// The kind of each binding of set 0, in binding order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BindingKind {
    UniformBuffer,
    StorageBuffer,
    StorageImage,
    /// A buffer's texel view, read as a `(u)samplerBuffer`.
    UniformTexelBuffer,
}

/// A resource bound at the binding of the same position.
#[derive(Clone, Copy)]
pub enum Binding<'a> {
    Buffer(&'a Buffer),
    Image(&'a StorageImage),
    /// A buffer made by `Buffer::with_texel_view`, through that view.
    Texels(&'a Buffer),
}

pub struct ComputePipeline {
    raw: vk::Pipeline,
    layout: vk::PipelineLayout,
    set_layout: vk::DescriptorSetLayout,
    bindings: Vec<BindingKind>,
    push_constant_bytes: u32,
    name: String,
    ctx: Arc<Context>,
}

impl ComputePipeline {
    /// `spirv` is the compiled module's bytes (as `include_bytes!` gives
    /// them); `constants[i]` specializes the shader's `constant_id = i`.
    pub fn new(
        ctx: &Arc<Context>,
        name: &str,
        spirv: &[u8],
        bindings: &[BindingKind],
        push_constant_bytes: u32,
        constants: &[u32],
    ) -> Result<Self, GpuError> {
        let words = ash::util::read_spv(&mut std::io::Cursor::new(spirv))
            .map_err(|_| GpuError::InvalidSpirv(name.to_string()))?;
        let device = &ctx.device;
        let layout_bindings: Vec<_> = bindings
            .iter()
            .enumerate()
            .map(|(i, kind)| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(i as u32)
                    .descriptor_type(descriptor_type(*kind))
                    .descriptor_count(1)
                    .stage_flags(vk::ShaderStageFlags::COMPUTE)
            })
            .collect();
        let set_layout_info = vk::DescriptorSetLayoutCreateInfo::default()
            .flags(vk::DescriptorSetLayoutCreateFlags::PUSH_DESCRIPTOR_KHR)
            .bindings(&layout_bindings);
        // Build the owner first with null handles so every early return
        // destroys what was created (Drop skips nulls).
        let mut pipeline = Self {
            raw: vk::Pipeline::null(),
            layout: vk::PipelineLayout::null(),
            set_layout: vk::DescriptorSetLayout::null(),
            bindings: bindings.to_vec(),
            push_constant_bytes,
            name: name.to_string(),
            ctx: ctx.clone(),
        };
        pipeline.set_layout = vk_check("vkCreateDescriptorSetLayout", unsafe {
            device.create_descriptor_set_layout(&set_layout_info, None)
        })?;
        let ranges = [vk::PushConstantRange::default()
            .stage_flags(vk::ShaderStageFlags::COMPUTE)
            .size(push_constant_bytes)];
        let set_layouts = [pipeline.set_layout];
        let mut layout_info = vk::PipelineLayoutCreateInfo::default().set_layouts(&set_layouts);
        if push_constant_bytes > 0 {
            layout_info = layout_info.push_constant_ranges(&ranges);
        }
        pipeline.layout = vk_check("vkCreatePipelineLayout", unsafe {
            device.create_pipeline_layout(&layout_info, None)
        })?;
        let module = vk_check("vkCreateShaderModule", unsafe {
            device.create_shader_module(&vk::ShaderModuleCreateInfo::default().code(&words), None)
        })?;
        let entries: Vec<vk::SpecializationMapEntry> = (0..constants.len() as u32)
            .map(|i| vk::SpecializationMapEntry {
                constant_id: i,
                offset: 4 * i,
                size: 4,
            })
            .collect();
        let specialization = vk::SpecializationInfo::default()
            .map_entries(&entries)
            .data(bytemuck::cast_slice(constants));
        let stage = vk::PipelineShaderStageCreateInfo::default()
            .stage(vk::ShaderStageFlags::COMPUTE)
            .module(module)
            .name(c"main")
            .specialization_info(&specialization);
        let info = [vk::ComputePipelineCreateInfo::default()
            .stage(stage)
            .layout(pipeline.layout)];
        let created =
            unsafe { device.create_compute_pipelines(vk::PipelineCache::null(), &info, None) };
        unsafe { device.destroy_shader_module(module, None) };
        pipeline.raw =
            created.map_err(|(_, r)| GpuError::vulkan("vkCreateComputePipelines", r))?[0];
        Ok(pipeline)
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    pub(crate) fn raw(&self) -> vk::Pipeline {
        self.raw
    }

    pub(crate) fn layout(&self) -> vk::PipelineLayout {
        self.layout
    }

    pub(crate) fn bindings(&self) -> &[BindingKind] {
        &self.bindings
    }

    pub(crate) fn push_constant_bytes(&self) -> u32 {
        self.push_constant_bytes
    }
}

pub(crate) fn descriptor_type(kind: BindingKind) -> vk::DescriptorType {
    match kind {
        BindingKind::UniformBuffer => vk::DescriptorType::UNIFORM_BUFFER,
        BindingKind::StorageBuffer => vk::DescriptorType::STORAGE_BUFFER,
        BindingKind::StorageImage => vk::DescriptorType::STORAGE_IMAGE,
        BindingKind::UniformTexelBuffer => vk::DescriptorType::UNIFORM_TEXEL_BUFFER,
    }
}

impl Drop for ComputePipeline {
    fn drop(&mut self) {
        let device = &self.ctx.device;
        unsafe {
            if self.raw != vk::Pipeline::null() {
                device.destroy_pipeline(self.raw, None);
            }
            if self.layout != vk::PipelineLayout::null() {
                device.destroy_pipeline_layout(self.layout, None);
            }
            if self.set_layout != vk::DescriptorSetLayout::null() {
                device.destroy_descriptor_set_layout(self.set_layout, None);
            }
        }
    }
}
