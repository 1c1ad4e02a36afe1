//! Compute pipelines from embedded SPIR-V. Resources are bound with push
//! descriptors (VK_KHR_push_descriptor), so there are no descriptor pools or
//! sets whose lifetimes could dangle past the buffers they point at.

use super::reflect::{Module, ShaderBinding};
use super::{vk_check, Buffer, Context, GpuError, StorageImage};
use ash::vk;
use std::sync::Arc;

/// The kind of a resource a shader binds (set 0).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BindingKind {
    UniformBuffer,
    StorageBuffer,
    StorageImage,
    /// A buffer's texel view, read as a `(u)samplerBuffer`.
    UniformTexelBuffer,
}

/// A resource, bound by the name its shader gives it (`Recorder::bind`).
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
    /// The shader's resources, in the order the host named them.
    bindings: Vec<ShaderBinding>,
    push_constant_bytes: u32,
    name: String,
    ctx: Arc<Context>,
}

impl ComputePipeline {
    /// `spirv` is the compiled module's bytes (as `include_bytes!` gives
    /// them); `bindings` names every resource the host binds (a buffer
    /// block's type name, or an image's or texel buffer's variable name),
    /// and the set layout is read from the shader: a name the shader does
    /// not declare, or a resource of the shader's that is not named, is an
    /// error that names both. `constants[i]` specializes `constant_id = i`.
    pub fn new(
        ctx: &Arc<Context>,
        name: &str,
        spirv: &[u8],
        bindings: &[&str],
        push_constant_bytes: u32,
        constants: &[u32],
    ) -> Result<Self, GpuError> {
        let words = ash::util::read_spv(&mut std::io::Cursor::new(spirv))
            .map_err(|_| GpuError::InvalidSpirv(name.to_string()))?;
        let declared = Module::parse(spirv)
            .ok_or_else(|| GpuError::InvalidSpirv(name.to_string()))?
            .shader_bindings()
            .map_err(|problem| GpuError::Binding {
                shader: name.to_string(),
                binding: String::new(),
                problem,
            })?;
        let bindings = match_bindings(name, &declared, bindings)?;
        let device = &ctx.device;
        let layout_bindings: Vec<_> = bindings
            .iter()
            .map(|b| {
                vk::DescriptorSetLayoutBinding::default()
                    .binding(b.binding)
                    .descriptor_type(descriptor_type(b.kind))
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
            bindings,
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

    /// The shader's resources, in the order the host named them.
    pub(crate) fn bindings(&self) -> &[ShaderBinding] {
        &self.bindings
    }

    pub(crate) fn push_constant_bytes(&self) -> u32 {
        self.push_constant_bytes
    }
}

/// The shader's bindings in the order of `names`: each name declared once,
/// every binding named.
fn match_bindings(
    shader: &str,
    declared: &[ShaderBinding],
    names: &[&str],
) -> Result<Vec<ShaderBinding>, GpuError> {
    let problem = |binding: &str, problem: String| GpuError::Binding {
        shader: shader.to_string(),
        binding: binding.to_string(),
        problem,
    };
    let mut ordered = Vec::with_capacity(names.len());
    for (i, name) in names.iter().enumerate() {
        if names[..i].contains(name) {
            return Err(problem(name, "named twice by the host".into()));
        }
        let found = declared.iter().find(|b| b.name == *name).ok_or_else(|| {
            let known: Vec<&str> = declared.iter().map(|b| b.name.as_str()).collect();
            problem(
                name,
                format!(
                    "the shader declares no such binding; it has {}",
                    known.join(", ")
                ),
            )
        })?;
        ordered.push(found.clone());
    }
    if let Some(unbound) = declared.iter().find(|b| !names.contains(&b.name.as_str())) {
        return Err(problem(
            &unbound.name,
            format!(
                "the shader's binding {} ({:?}) is not bound by the host",
                unbound.binding, unbound.kind
            ),
        ));
    }
    Ok(ordered)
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
