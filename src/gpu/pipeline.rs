//! Compute pipelines from embedded SPIR-V. Resources are bound with push
//! descriptors (VK_KHR_push_descriptor), so there are no descriptor pools or
//! sets whose lifetimes could dangle past the buffers they point at.

use super::conv::descriptor_type;
use super::reflect::{Module, ShaderBinding};
use super::{vk_check, Buffer, Context, GpuError, StorageImage};
use ash::vk;
use std::sync::Arc;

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
    /// The shader's resources, in binding order.
    bindings: Vec<ShaderBinding>,
    push_constant_bytes: u32,
    local_size: [u32; 3],
    name: String,
    ctx: Arc<Context>,
}

impl ComputePipeline {
    /// `spirv` is the compiled module's bytes (as `include_bytes!` gives
    /// them). Everything the layout needs is read from it: the resources
    /// (set 0; `Recorder::bind` names them), the push-constant block's size
    /// and the workgroup size. `constants[i]` specializes `constant_id = i`.
    pub fn new(
        ctx: &Arc<Context>,
        name: &str,
        spirv: &[u8],
        constants: &[u32],
    ) -> Result<Self, GpuError> {
        let words = ash::util::read_spv(&mut std::io::Cursor::new(spirv))
            .map_err(|_| GpuError::InvalidSpirv(name.to_string()))?;
        let module =
            Module::parse(spirv).ok_or_else(|| GpuError::InvalidSpirv(name.to_string()))?;
        let bindings = module
            .shader_bindings()
            .map_err(|problem| GpuError::Binding {
                shader: name.to_string(),
                binding: String::new(),
                problem,
            })?;
        let push_constant_bytes = module.push_constant_bytes();
        let local_size = module
            .local_size()
            .ok_or_else(|| GpuError::InvalidSpirv(name.to_string()))?;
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
            local_size,
            name: name.to_string(),
            ctx: ctx.clone(),
        };
        // SAFETY: the device is alive (its Context outlives every owner through an Arc) and the info passed is complete and valid for the call.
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
        // SAFETY: the device is alive (its Context outlives every owner through an Arc) and the info passed is complete and valid for the call.
        pipeline.layout = vk_check("vkCreatePipelineLayout", unsafe {
            device.create_pipeline_layout(&layout_info, None)
        })?;
        // SAFETY: the device is alive (its Context outlives every owner through an Arc) and the info passed is complete and valid for the call.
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
        let compiling = std::time::Instant::now();
        let created =
            // SAFETY: we own these handles, and every submission that used them has been waited for, so the device is done with them.
            unsafe { device.create_compute_pipelines(vk::PipelineCache::null(), &info, None) };
        tracing::debug!(
            pipeline = name,
            ms = compiling.elapsed().as_secs_f64() * 1e3,
            "compute pipeline made"
        );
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

    /// The shader's resources, in binding order.
    pub(crate) fn bindings(&self) -> &[ShaderBinding] {
        &self.bindings
    }

    pub(crate) fn push_constant_bytes(&self) -> u32 {
        self.push_constant_bytes
    }

    /// The shader's workgroup size, as its SPIR-V declares it.
    pub fn local_size(&self) -> [u32; 3] {
        self.local_size
    }

    /// Workgroups that cover `invocations` (per axis) with this shader's
    /// workgroup size.
    pub fn groups_for(&self, invocations: [u32; 3]) -> [u32; 3] {
        std::array::from_fn(|i| invocations[i].div_ceil(self.local_size[i]))
    }
}

impl Drop for ComputePipeline {
    fn drop(&mut self) {
        let device = &self.ctx.device;
        // SAFETY: we own these handles, and every submission that used them has been waited for, so the device is done with them.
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
