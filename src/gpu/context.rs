//! Instance, physical device, device, queue, command pool and allocator, and
//! the order in which they are destroyed.

pub use super::adapter::DeviceInfo;
use super::adapter::{describe, pick_device};
use super::instance::{instance_error, PartialInstance};
use super::validation::ValidationLog;
use super::{vk_check, GpuError};
use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};
use std::mem::ManuallyDrop;
use std::sync::{Arc, Mutex};

/// How to create a [`Context`].
#[derive(Clone, Debug, Default)]
pub struct ContextOptions {
    /// Enable `VK_LAYER_KHRONOS_validation` with synchronization validation
    /// and record every warning and error in [`Context::validation_log`].
    pub validation: bool,
    /// Pick the first device whose name contains this (case-insensitive).
    /// `None` reads `CAUSTICS_DEVICE`; if that is unset too, the best device
    /// wins (discrete, then integrated, then virtual, then CPU).
    pub device_name: Option<String>,
    /// Presentation to windows of this display (`gpu::present`): the
    /// instance gets the display's surface extensions and the device
    /// VK_KHR_swapchain.
    pub presentation: Option<raw_window_handle::RawDisplayHandle>,
}

/// The device and everything that lives as long as it. Shared by `Arc`:
/// every buffer, image and pipeline holds one, so none can outlive it.
pub struct Context {
    // Destroyed by hand in `Drop`, in reverse order of creation.
    allocator: ManuallyDrop<Mutex<Allocator>>,
    submission: Mutex<Submission>,
    pub(crate) push_descriptor: ash::khr::push_descriptor::Device,
    pub(crate) device: ash::Device,
    pub(crate) queue: vk::Queue,
    queue_family: u32,
    physical_device: vk::PhysicalDevice,
    debug_utils: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    instance: ash::Instance,
    _entry: ash::Entry,
    log: Arc<ValidationLog>,
    info: DeviceInfo,
    limits: vk::PhysicalDeviceLimits,
}

// SAFETY: Vulkan handles are plain identifiers; externally synchronised
// objects (queue, command pool, allocator) are behind mutexes or used only
// through `&mut` recorders created under the pool lock.
unsafe impl Send for Context {}
unsafe impl Sync for Context {}

impl Context {
    pub fn new(options: &ContextOptions) -> Result<Arc<Self>, GpuError> {
        // SAFETY: loading the Vulkan loader library; its symbols are used per spec.
        let entry = unsafe { ash::Entry::load() }.map_err(|e| GpuError::NoLoader(e.to_string()))?;
        let log = Arc::new(ValidationLog::default());

        // From here on, a failure must still destroy the instance: its
        // partial owner's Drop does that.
        let surface_extensions = match options.presentation {
            Some(display) => ash_window::enumerate_required_extensions(display)
                .map_err(|r| GpuError::vulkan("vkEnumerateInstanceExtensionProperties", r))?,
            None => &[],
        };
        let partial =
            PartialInstance::create(&entry, options.validation, &log, surface_extensions)?;
        let wanted = options.device_name.clone().or_else(|| {
            std::env::var("CAUSTICS_DEVICE")
                .ok()
                .filter(|s| !s.is_empty())
        });
        let physical_device = pick_device(&partial.instance, wanted.as_deref())?;
        let info = describe(&partial.instance, physical_device);
        // SAFETY: the instance is alive and the physical device is one of its own.
        let properties = unsafe {
            partial
                .instance
                .get_physical_device_properties(physical_device)
        };

        // SAFETY: the instance is alive and the physical device is one of its own.
        let queue_family = unsafe {
            partial
                .instance
                .get_physical_device_queue_family_properties(physical_device)
        }
        .iter()
        .position(|q| q.queue_flags.contains(vk::QueueFlags::COMPUTE) && q.timestamp_valid_bits > 0)
        .ok_or_else(|| GpuError::Unsupported {
            device: info.name.clone(),
            why: "no compute queue with timestamps".into(),
        })? as u32;

        let priorities = [1.0];
        let queue_info = [vk::DeviceQueueCreateInfo::default()
            .queue_family_index(queue_family)
            .queue_priorities(&priorities)];
        let mut device_extensions = vec![ash::khr::push_descriptor::NAME.as_ptr()];
        if options.presentation.is_some() {
            device_extensions.push(ash::khr::swapchain::NAME.as_ptr());
        }
        let mut features13 = vk::PhysicalDeviceVulkan13Features::default()
            .synchronization2(true)
            .maintenance4(true);
        let device_info = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queue_info)
            .enabled_extension_names(&device_extensions)
            .push_next(&mut features13);
        // SAFETY: the create info and the features and names it points to outlive the call.
        let device = unsafe {
            partial
                .instance
                .create_device(physical_device, &device_info, None)
        }
        .map_err(|r| GpuError::vulkan("vkCreateDevice", r))?;
        // SAFETY: the queue family and index were requested at device creation.
        let queue = unsafe { device.get_device_queue(queue_family, 0) };

        let submission = match Submission::new(&device, queue_family) {
            Ok(s) => s,
            Err(e) => {
                // SAFETY: we own these handles, and every submission that used them has been waited for, so the device is done with them.
                unsafe { device.destroy_device(None) };
                return Err(e);
            }
        };
        let allocator = Allocator::new(&AllocatorCreateDesc {
            instance: partial.instance.clone(),
            device: device.clone(),
            physical_device,
            debug_settings: Default::default(),
            buffer_device_address: false,
            allocation_sizes: Default::default(),
        });
        let allocator = match allocator {
            Ok(a) => a,
            Err(e) => {
                // SAFETY: we own these handles, and every submission that used them has been waited for, so the device is done with them.
                unsafe {
                    submission.destroy(&device);
                    device.destroy_device(None);
                }
                return Err(GpuError::Allocation(e));
            }
        };
        let push_descriptor = ash::khr::push_descriptor::Device::new(&partial.instance, &device);
        let (instance, debug_utils) = partial.into_parts();

        tracing::info!(device = %info.name, driver = %info.driver, validation = options.validation, "Vulkan device ready");
        Ok(Arc::new(Self {
            allocator: ManuallyDrop::new(Mutex::new(allocator)),
            submission: Mutex::new(submission),
            push_descriptor,
            device,
            queue,
            queue_family,
            physical_device,
            debug_utils,
            instance,
            _entry: entry,
            log,
            info,
            limits: properties.limits,
        }))
    }

    /// Every device the loader reports, usable or not.
    pub fn list_devices() -> Result<Vec<DeviceInfo>, GpuError> {
        // SAFETY: loading the system Vulkan loader runs its initialisation, which is sound to run once here.
        let entry = unsafe { ash::Entry::load() }.map_err(|e| GpuError::NoLoader(e.to_string()))?;
        let app_info = vk::ApplicationInfo::default().api_version(vk::API_VERSION_1_3);
        let instance = unsafe {
            entry.create_instance(
                &vk::InstanceCreateInfo::default().application_info(&app_info),
                None,
            )
        }
        .map_err(instance_error)?;
        let partial = PartialInstance {
            instance,
            debug_utils: None,
        };
        // SAFETY: the instance is alive for the call.
        let devices = unsafe { partial.instance.enumerate_physical_devices() }
            .map_err(|r| GpuError::vulkan("vkEnumeratePhysicalDevices", r))?;
        Ok(devices
            .into_iter()
            .map(|d| describe(&partial.instance, d))
            .collect())
    }

    pub fn info(&self) -> &DeviceInfo {
        &self.info
    }

    pub fn limits(&self) -> &vk::PhysicalDeviceLimits {
        &self.limits
    }

    /// The messages recorded so far (empty unless created with validation).
    /// Keep the `Arc` to read leak reports after the context is dropped.
    pub fn validation_log(&self) -> Arc<ValidationLog> {
        self.log.clone()
    }

    pub(crate) fn allocator(&self) -> std::sync::MutexGuard<'_, Allocator> {
        self.allocator.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The one command buffer and fence every submission reuses, held for
    /// the submission's length.
    pub(crate) fn submission(&self) -> std::sync::MutexGuard<'_, Submission> {
        self.submission.lock().unwrap_or_else(|e| e.into_inner())
    }

    pub(crate) fn queue_family(&self) -> u32 {
        self.queue_family
    }

    pub(crate) fn physical_device(&self) -> vk::PhysicalDevice {
        self.physical_device
    }

    pub(crate) fn instance(&self) -> &ash::Instance {
        &self.instance
    }

    pub(crate) fn entry(&self) -> &ash::Entry {
        &self._entry
    }

    /// Waits until the queue has finished everything submitted.
    pub(crate) fn wait_idle(&self) -> Result<(), GpuError> {
        // SAFETY: the device is alive; the queue is only submitted to under
        // the submission lock, which a caller of this does not hold.
        vk_check("vkDeviceWaitIdle", unsafe {
            self.device.device_wait_idle()
        })
    }
}

/// What `submit_and_wait` records into and waits on: made once with the
/// device, reset for each submission (the pool, then the fence), never
/// allocated per frame.
pub(crate) struct Submission {
    pub(crate) pool: vk::CommandPool,
    pub(crate) cmd: vk::CommandBuffer,
    pub(crate) fence: vk::Fence,
}

impl Submission {
    fn new(device: &ash::Device, queue_family: u32) -> Result<Self, GpuError> {
        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(queue_family)
            .flags(vk::CommandPoolCreateFlags::TRANSIENT);
        // SAFETY: the device is alive and the create info is complete.
        let pool = vk_check("vkCreateCommandPool", unsafe {
            device.create_command_pool(&pool_info, None)
        })?;
        let mut this = Self {
            pool,
            cmd: vk::CommandBuffer::null(),
            fence: vk::Fence::null(),
        };
        let alloc_info = vk::CommandBufferAllocateInfo::default()
            .command_pool(pool)
            .level(vk::CommandBufferLevel::PRIMARY)
            .command_buffer_count(1);
        // SAFETY: the pool was just created on this device.
        let made = vk_check("vkAllocateCommandBuffers", unsafe {
            device.allocate_command_buffers(&alloc_info)
        })
        .map(|buffers| this.cmd = buffers[0])
        .and_then(|()| {
            // SAFETY: the device is alive and the create info is complete.
            vk_check("vkCreateFence", unsafe {
                device.create_fence(&vk::FenceCreateInfo::default(), None)
            })
        });
        match made {
            Ok(fence) => {
                this.fence = fence;
                Ok(this)
            }
            Err(e) => {
                // SAFETY: nothing has been submitted; the pool frees its buffer.
                unsafe { this.destroy(device) };
                Err(e)
            }
        }
    }

    /// # Safety
    /// The device must be idle with respect to this submission.
    unsafe fn destroy(&self, device: &ash::Device) {
        if self.fence != vk::Fence::null() {
            device.destroy_fence(self.fence, None);
        }
        device.destroy_command_pool(self.pool, None);
    }
}

impl Drop for Context {
    fn drop(&mut self) {
        unsafe {
            // SAFETY: teardown, in reverse order of creation: everything that used the device has been dropped
            // (they hold an Arc), but the queue may still be executing.
            let _ = self.device.device_wait_idle();
            // The allocator frees its memory blocks; it must go before the device.
            ManuallyDrop::drop(&mut self.allocator);
            self.submission
                .get_mut()
                .unwrap_or_else(|e| e.into_inner())
                .destroy(&self.device);
            self.device.destroy_device(None);
            if let Some((loader, messenger)) = self.debug_utils.take() {
                loader.destroy_debug_utils_messenger(messenger, None);
            }
            self.instance.destroy_instance(None);
        }
    }
}
