//! Presentation: a window's surface and swapchain, and each frame's copy of
//! a tone-mapped image (packed by glsl/display.comp) into one of its
//! images (`caustics view`).
//!
//! One frame is in flight: the copy's submission is waited for before the
//! next acquire, so the one acquire semaphore is free again by then; the
//! semaphore a present waits on is the acquired image's own, free again
//! once that image is acquired anew (the only point at which a present is
//! known to have waited on it).

use super::{vk_check, Buffer, Context, GpuError};
use ash::vk;
use raw_window_handle::{RawDisplayHandle, RawWindowHandle};
use std::sync::Arc;

/// A window's Vulkan surface, on a context made for its display
/// (`ContextOptions::presentation`).
pub struct Surface {
    ctx: Arc<Context>,
    loader: ash::khr::surface::Instance,
    surface: vk::SurfaceKHR,
}

impl Surface {
    /// # Safety
    /// The window and display the handles name must outlive the surface.
    pub unsafe fn new(
        ctx: &Arc<Context>,
        display: RawDisplayHandle,
        window: RawWindowHandle,
    ) -> Result<Self, GpuError> {
        let surface = vk_check(
            "vkCreateSurfaceKHR",
            ash_window::create_surface(ctx.entry(), ctx.instance(), display, window, None),
        )?;
        let loader = ash::khr::surface::Instance::new(ctx.entry(), ctx.instance());
        let this = Self {
            ctx: ctx.clone(),
            loader,
            surface,
        };
        // SAFETY: the surface is this instance's and the family the device's.
        let supported = vk_check("vkGetPhysicalDeviceSurfaceSupportKHR", unsafe {
            this.loader.get_physical_device_surface_support(
                ctx.physical_device(),
                ctx.queue_family(),
                surface,
            )
        })?;
        if !supported {
            return Err(GpuError::Unsupported {
                device: ctx.info().name.clone(),
                why: "its compute queue cannot present to this window".into(),
            });
        }
        Ok(this)
    }
}

impl Drop for Surface {
    fn drop(&mut self) {
        // SAFETY: the swapchain that used it owns it and is gone.
        unsafe { self.loader.destroy_surface(self.surface, None) };
    }
}

/// What a present did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Presented {
    Shown,
    /// The window changed: `resize` the swapchain before the next frame.
    Stale,
    /// The window took no image in time (hidden: a Wayland compositor
    /// keeps a minimised window's images); this frame is not shown.
    Skipped,
}

/// How long a frame waits for an image before it goes unshown: a few
/// display refreshes, short beside a pass.
const ACQUIRE_TIMEOUT_NS: u64 = 100_000_000;

/// The surface's swapchain, its images written by copies.
pub struct Swapchain {
    loader: ash::khr::swapchain::Device,
    swapchain: vk::SwapchainKHR,
    images: Vec<vk::Image>,
    format: vk::Format,
    extent: vk::Extent2D,
    acquired: vk::Semaphore,
    /// One a swapchain image: the copy into it signals it, its present waits.
    ready: Vec<vk::Semaphore>,
    surface: Surface,
}

/// The formats a copy of tone-mapped sRGB bytes can go into, and whether
/// their bytes are blue first.
const FORMATS: [(vk::Format, bool); 4] = [
    (vk::Format::B8G8R8A8_SRGB, true),
    (vk::Format::B8G8R8A8_UNORM, true),
    (vk::Format::R8G8B8A8_SRGB, false),
    (vk::Format::R8G8B8A8_UNORM, false),
];

impl Swapchain {
    /// A swapchain of `width` × `height` (the window's size, where the
    /// surface leaves it open); `None` while the window has no area
    /// (minimised).
    pub fn new(surface: Surface, width: u32, height: u32) -> Result<Option<Self>, GpuError> {
        let ctx = surface.ctx.clone();
        let loader = ash::khr::swapchain::Device::new(ctx.instance(), &ctx.device);
        let semaphore = || {
            // SAFETY: the device is alive and the create info complete.
            vk_check("vkCreateSemaphore", unsafe {
                ctx.device
                    .create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
            })
        };
        let mut this = Self {
            loader,
            swapchain: vk::SwapchainKHR::null(),
            images: Vec::new(),
            format: vk::Format::UNDEFINED,
            extent: vk::Extent2D::default(),
            acquired: semaphore()?,
            ready: Vec::new(),
            surface,
        };
        Ok(this.resize(width, height)?.then_some(this))
    }

    fn ctx(&self) -> &Arc<Context> {
        &self.surface.ctx
    }

    pub fn extent(&self) -> (u32, u32) {
        (self.extent.width, self.extent.height)
    }

    /// Makes the swapchain anew for a window of `width` × `height`; false
    /// (and no swapchain) while it has no area.
    pub fn resize(&mut self, width: u32, height: u32) -> Result<bool, GpuError> {
        let ctx = self.ctx().clone();
        ctx.wait_idle()?;
        let (physical, surface, loader) = (
            ctx.physical_device(),
            self.surface.surface,
            &self.surface.loader,
        );
        // SAFETY: the surface and the physical device are this instance's.
        let caps = vk_check("vkGetPhysicalDeviceSurfaceCapabilitiesKHR", unsafe {
            loader.get_physical_device_surface_capabilities(physical, surface)
        })?;
        // SAFETY: as above.
        let formats = vk_check("vkGetPhysicalDeviceSurfaceFormatsKHR", unsafe {
            loader.get_physical_device_surface_formats(physical, surface)
        })?;
        // SAFETY: as above.
        let modes = vk_check("vkGetPhysicalDeviceSurfacePresentModesKHR", unsafe {
            loader.get_physical_device_surface_present_modes(physical, surface)
        })?;
        // Mailbox where offered: passes accumulate at the renderer's pace,
        // never the display's, and a Wayland FIFO present would block for
        // as long as the compositor sends no frame callback (a minimised
        // window). FIFO is always there.
        let mode = if modes.contains(&vk::PresentModeKHR::MAILBOX) {
            vk::PresentModeKHR::MAILBOX
        } else {
            vk::PresentModeKHR::FIFO
        };
        let unsupported = |why: &str| GpuError::Unsupported {
            device: ctx.info().name.clone(),
            why: why.into(),
        };
        let format = FORMATS
            .iter()
            .find_map(|(f, _)| formats.iter().find(|s| s.format == *f))
            .ok_or_else(|| unsupported("the window takes no 8-bit RGBA or BGRA format"))?;
        if !caps
            .supported_usage_flags
            .contains(vk::ImageUsageFlags::TRANSFER_DST)
        {
            return Err(unsupported("the window's images cannot be copied into"));
        }
        let extent = if caps.current_extent.width != u32::MAX {
            caps.current_extent
        } else {
            vk::Extent2D {
                width: width.clamp(caps.min_image_extent.width, caps.max_image_extent.width),
                height: height.clamp(caps.min_image_extent.height, caps.max_image_extent.height),
            }
        };
        self.destroy_swapchain();
        if extent.width == 0 || extent.height == 0 {
            return Ok(false);
        }
        let mut count = caps.min_image_count + 1;
        if caps.max_image_count > 0 {
            count = count.min(caps.max_image_count);
        }
        let alpha = [
            vk::CompositeAlphaFlagsKHR::OPAQUE,
            vk::CompositeAlphaFlagsKHR::INHERIT,
            vk::CompositeAlphaFlagsKHR::PRE_MULTIPLIED,
            vk::CompositeAlphaFlagsKHR::POST_MULTIPLIED,
        ]
        .into_iter()
        .find(|a| caps.supported_composite_alpha.contains(*a))
        .unwrap_or(vk::CompositeAlphaFlagsKHR::OPAQUE);
        let info = vk::SwapchainCreateInfoKHR::default()
            .surface(surface)
            .min_image_count(count)
            .image_format(format.format)
            .image_color_space(format.color_space)
            .image_extent(extent)
            .image_array_layers(1)
            .image_usage(vk::ImageUsageFlags::TRANSFER_DST)
            .image_sharing_mode(vk::SharingMode::EXCLUSIVE)
            .pre_transform(caps.current_transform)
            .composite_alpha(alpha)
            .present_mode(mode)
            .clipped(true);
        // SAFETY: the create info is complete and its surface alive.
        self.swapchain = vk_check("vkCreateSwapchainKHR", unsafe {
            self.loader.create_swapchain(&info, None)
        })?;
        // SAFETY: the swapchain was just made.
        self.images = vk_check("vkGetSwapchainImagesKHR", unsafe {
            self.loader.get_swapchain_images(self.swapchain)
        })?;
        for _ in 0..self.images.len() {
            // SAFETY: the device is alive and the create info complete.
            let s = vk_check("vkCreateSemaphore", unsafe {
                ctx.device
                    .create_semaphore(&vk::SemaphoreCreateInfo::default(), None)
            })?;
            self.ready.push(s);
        }
        self.format = format.format;
        self.extent = extent;
        tracing::info!(width = extent.width, height = extent.height, format = ?format.format, mode = ?mode, images = self.images.len(), "swapchain ready");
        Ok(true)
    }

    /// The device is idle (`resize` waited).
    fn destroy_swapchain(&mut self) {
        let device = &self.surface.ctx.device;
        for s in self.ready.drain(..) {
            // SAFETY: idle: no submission or present waits on it.
            unsafe { device.destroy_semaphore(s, None) };
        }
        if self.swapchain != vk::SwapchainKHR::null() {
            // SAFETY: idle, and its images go with it.
            unsafe { self.loader.destroy_swapchain(self.swapchain, None) };
            self.swapchain = vk::SwapchainKHR::null();
            self.images.clear();
        }
    }

    /// Whether the window's pixels are blue first (BGRA): how the pixels
    /// `present` copies must be packed.
    pub fn blue_first(&self) -> bool {
        FORMATS
            .iter()
            .find(|(f, _)| *f == self.format)
            .is_some_and(|(_, b)| *b)
    }

    /// Shows `pixels` (`width` × `height` packed sRGB words, rows top down,
    /// in the order `blue_first` says; written by a compute shader before)
    /// centred in the next image, black around it, cut where the window is
    /// smaller.
    pub fn present(
        &mut self,
        pixels: &Buffer,
        width: u32,
        height: u32,
    ) -> Result<Presented, GpuError> {
        assert!(pixels.size() >= 4 * width as u64 * height as u64);
        let ctx = self.ctx().clone();
        // SAFETY: the swapchain is alive; the semaphore is unsignalled (its
        // last wait was in a submission that has been waited for).
        let acquired = unsafe {
            self.loader.acquire_next_image(
                self.swapchain,
                ACQUIRE_TIMEOUT_NS,
                self.acquired,
                vk::Fence::null(),
            )
        };
        let index = match acquired {
            Ok((index, _suboptimal)) => index,
            Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => return Ok(Presented::Stale),
            // Nothing was acquired and the semaphore stays unsignalled.
            Err(vk::Result::TIMEOUT | vk::Result::NOT_READY) => return Ok(Presented::Skipped),
            Err(r) => return Err(GpuError::vulkan("vkAcquireNextImageKHR", r)),
        };
        let image = self.images[index as usize];
        let ready = self.ready[index as usize];

        // The part of the image that fits, centred both ways.
        let (w, h) = (width.min(self.extent.width), height.min(self.extent.height));
        let dst = ((self.extent.width - w) / 2, (self.extent.height - h) / 2);
        let src = ((width - w) / 2, (height - h) / 2);
        let region = vk::BufferImageCopy::default()
            .buffer_offset(4 * (src.1 as u64 * width as u64 + src.0 as u64))
            .buffer_row_length(width)
            .buffer_image_height(height)
            .image_subresource(color_layers())
            .image_offset(vk::Offset3D {
                x: dst.0 as i32,
                y: dst.1 as i32,
                z: 0,
            })
            .image_extent(vk::Extent3D {
                width: w,
                height: h,
                depth: 1,
            });

        let waits = [vk::SemaphoreSubmitInfo::default()
            .semaphore(self.acquired)
            .stage_mask(vk::PipelineStageFlags2::ALL_TRANSFER)];
        let signals = [vk::SemaphoreSubmitInfo::default()
            .semaphore(ready)
            .stage_mask(vk::PipelineStageFlags2::ALL_TRANSFER)];
        ctx.submit_with_semaphores_and_wait(&waits, &signals, |rec| {
            rec.barrier(&[super::Barrier::buffer(
                pixels,
                super::Access::ComputeShaderWrite,
                super::Access::TransferRead,
            )]);
            let device = &rec.ctx.device;
            let transition =
                |from: vk::ImageLayout,
                 to: vk::ImageLayout,
                 src: (vk::PipelineStageFlags2, vk::AccessFlags2),
                 dst: (vk::PipelineStageFlags2, vk::AccessFlags2)| {
                    let barrier = [vk::ImageMemoryBarrier2::default()
                        .src_stage_mask(src.0)
                        .src_access_mask(src.1)
                        .dst_stage_mask(dst.0)
                        .dst_access_mask(dst.1)
                        .old_layout(from)
                        .new_layout(to)
                        .src_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                        .dst_queue_family_index(vk::QUEUE_FAMILY_IGNORED)
                        .image(image)
                        .subresource_range(color_range())];
                    // SAFETY: `rec.cmd` is recording; the image is the swapchain's.
                    unsafe {
                        device.cmd_pipeline_barrier2(
                            rec.cmd,
                            &vk::DependencyInfo::default().image_memory_barriers(&barrier),
                        )
                    };
                };
            let transfer = vk::PipelineStageFlags2::ALL_TRANSFER;
            let write = vk::AccessFlags2::TRANSFER_WRITE;
            // After the acquire's semaphore (waited at the transfer stage).
            transition(
                vk::ImageLayout::UNDEFINED,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                (transfer, vk::AccessFlags2::NONE),
                (transfer, write),
            );
            // SAFETY: recording; the image is in TRANSFER_DST_OPTIMAL.
            unsafe {
                device.cmd_clear_color_image(
                    rec.cmd,
                    image,
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                    &vk::ClearColorValue::default(),
                    &[color_range()],
                )
            };
            transition(
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                (transfer, write),
                (transfer, write),
            );
            // SAFETY: recording; the buffer holds `region`'s pixels.
            unsafe {
                device.cmd_copy_buffer_to_image(
                    rec.cmd,
                    pixels.raw(),
                    image,
                    vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                    &[region],
                )
            };
            // The present waits on the semaphore signalled after this.
            transition(
                vk::ImageLayout::TRANSFER_DST_OPTIMAL,
                vk::ImageLayout::PRESENT_SRC_KHR,
                (transfer, write),
                (vk::PipelineStageFlags2::NONE, vk::AccessFlags2::NONE),
            );
            Ok(())
        })?;

        let swapchains = [self.swapchain];
        let indices = [index];
        let wait = [ready];
        let info = vk::PresentInfoKHR::default()
            .wait_semaphores(&wait)
            .swapchains(&swapchains)
            .image_indices(&indices);
        // SAFETY: the image was acquired and its copy submitted to signal `ready`.
        match unsafe { self.loader.queue_present(ctx.queue, &info) } {
            Ok(false) => Ok(Presented::Shown),
            Ok(true) | Err(vk::Result::ERROR_OUT_OF_DATE_KHR) => Ok(Presented::Stale),
            Err(r) => Err(GpuError::vulkan("vkQueuePresentKHR", r)),
        }
    }
}

impl Drop for Swapchain {
    fn drop(&mut self) {
        let _ = self.ctx().wait_idle();
        self.destroy_swapchain();
        // SAFETY: idle: nothing waits on it.
        unsafe {
            self.surface
                .ctx
                .device
                .destroy_semaphore(self.acquired, None)
        };
        // The surface goes after, with the field.
    }
}

fn color_range() -> vk::ImageSubresourceRange {
    vk::ImageSubresourceRange::default()
        .aspect_mask(vk::ImageAspectFlags::COLOR)
        .level_count(1)
        .layer_count(1)
}

fn color_layers() -> vk::ImageSubresourceLayers {
    vk::ImageSubresourceLayers::default()
        .aspect_mask(vk::ImageAspectFlags::COLOR)
        .layer_count(1)
}
