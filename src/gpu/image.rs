//! A 2-D rgba32f storage image in device-local memory, with its view.

use super::{vk_check, Context, GpuError};
use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

pub struct StorageImage {
    view: vk::ImageView,
    raw: vk::Image,
    allocation: Option<Allocation>,
    width: u32,
    height: u32,
    ctx: Arc<Context>,
}

impl StorageImage {
    /// Bytes per texel of the format (rgba32f).
    pub const TEXEL_BYTES: u64 = 16;
    pub(crate) const FORMAT: vk::Format = vk::Format::R32G32B32A32_SFLOAT;

    pub fn new(ctx: &Arc<Context>, name: &str, width: u32, height: u32) -> Result<Self, GpuError> {
        let device = &ctx.device;
        let info = vk::ImageCreateInfo::default()
            .image_type(vk::ImageType::TYPE_2D)
            .format(Self::FORMAT)
            .extent(vk::Extent3D {
                width,
                height,
                depth: 1,
            })
            .mip_levels(1)
            .array_layers(1)
            .samples(vk::SampleCountFlags::TYPE_1)
            .tiling(vk::ImageTiling::OPTIMAL)
            .usage(vk::ImageUsageFlags::STORAGE | vk::ImageUsageFlags::TRANSFER_SRC)
            .sharing_mode(vk::SharingMode::EXCLUSIVE)
            .initial_layout(vk::ImageLayout::UNDEFINED);
        // SAFETY: the device is alive (its Context outlives every owner through an Arc) and the info passed is complete and valid for the call.
        let raw = vk_check("vkCreateImage", unsafe { device.create_image(&info, None) })?;
        let requirements = unsafe { device.get_image_memory_requirements(raw) };
        let allocation = match ctx.allocator().allocate(&AllocationCreateDesc {
            name,
            requirements,
            location: MemoryLocation::GpuOnly,
            linear: false,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        }) {
            Ok(a) => a,
            Err(e) => {
                // SAFETY: we own these handles, and every submission that used them has been waited for, so the device is done with them.
                unsafe { device.destroy_image(raw, None) };
                return Err(e.into());
            }
        };
        let mut image = Self {
            view: vk::ImageView::null(),
            raw,
            allocation: Some(allocation),
            width,
            height,
            ctx: ctx.clone(),
        };
        let a = image.allocation.as_ref().unwrap();
        // SAFETY: the device is alive (its Context outlives every owner through an Arc) and the info passed is complete and valid for the call.
        vk_check("vkBindImageMemory", unsafe {
            device.bind_image_memory(raw, a.memory(), a.offset())
        })?;
        let view_info = vk::ImageViewCreateInfo::default()
            .image(raw)
            .view_type(vk::ImageViewType::TYPE_2D)
            .format(Self::FORMAT)
            .subresource_range(Self::subresource_range());
        // SAFETY: the device is alive (its Context outlives every owner through an Arc) and the info passed is complete and valid for the call.
        image.view = vk_check("vkCreateImageView", unsafe {
            device.create_image_view(&view_info, None)
        })?;
        Ok(image)
    }

    pub fn width(&self) -> u32 {
        self.width
    }

    pub fn height(&self) -> u32 {
        self.height
    }

    /// Size of the image's texels copied tightly into a buffer.
    pub fn byte_size(&self) -> u64 {
        self.width as u64 * self.height as u64 * Self::TEXEL_BYTES
    }

    pub(crate) fn raw(&self) -> vk::Image {
        self.raw
    }

    pub(crate) fn view(&self) -> vk::ImageView {
        self.view
    }

    pub(crate) fn subresource_range() -> vk::ImageSubresourceRange {
        vk::ImageSubresourceRange {
            aspect_mask: vk::ImageAspectFlags::COLOR,
            base_mip_level: 0,
            level_count: 1,
            base_array_layer: 0,
            layer_count: 1,
        }
    }
}

impl Drop for StorageImage {
    fn drop(&mut self) {
        // SAFETY: we own these handles, and every submission that used them has been waited for, so the device is done with them.
        unsafe {
            if self.view != vk::ImageView::null() {
                self.ctx.device.destroy_image_view(self.view, None);
            }
            self.ctx.device.destroy_image(self.raw, None);
        }
        if let Some(allocation) = self.allocation.take() {
            if let Err(e) = self.ctx.allocator().free(allocation) {
                tracing::error!("freeing storage image: {e}");
            }
        }
    }
}
