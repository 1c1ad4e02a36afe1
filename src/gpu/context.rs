//! Instance, physical device, device, queue, command pool and allocator, and
//! the order in which they are destroyed.

use super::validation::{messenger_info, ValidationLog};
use super::{vk_check, GpuError};
use ash::vk;
use gpu_allocator::vulkan::{Allocator, AllocatorCreateDesc};
use std::ffi::{c_char, CStr};
use std::mem::ManuallyDrop;
use std::sync::{Arc, Mutex};

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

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
}

/// What we report about a physical device (`caustics devices`).
#[derive(Clone, Debug)]
pub struct DeviceInfo {
    pub name: String,
    pub device_type: String,
    pub driver: String,
    pub api_version: String,
    pub max_storage_buffer_range: u64,
    /// Texels one texel-buffer view may hold.
    pub max_texel_buffer_elements: u64,
    pub max_memory_allocation_size: u64,
    pub max_workgroup_invocations: u32,
    pub max_workgroup_count: [u32; 3],
    pub max_push_constants_size: u32,
    pub subgroup_size: u32,
    /// Subgroup arithmetic and ballot in compute shaders (the staged pass
    /// 2's camera walk reserves its queue slots with them).
    pub subgroup_arithmetic: bool,
    pub timestamp_period_ns: f32,
    pub non_coherent_atom_size: u64,
    /// One line per memory type: its heap and property flags.
    pub memory_types: Vec<String>,
    /// Why this device cannot run caustics, if it cannot.
    pub unsupported: Option<String>,
}

/// The device and everything that lives as long as it. Shared by `Arc`:
/// every buffer, image and pipeline holds one, so none can outlive it.
pub struct Context {
    // Destroyed by hand in `Drop`, in reverse order of creation.
    allocator: ManuallyDrop<Mutex<Allocator>>,
    command_pool: Mutex<vk::CommandPool>,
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

        let mut layers: Vec<*const c_char> = Vec::new();
        let mut extensions: Vec<*const c_char> = Vec::new();
        if options.validation {
            let available = unsafe { entry.enumerate_instance_layer_properties() }
                .map_err(|r| GpuError::vulkan("vkEnumerateInstanceLayerProperties", r))?;
            let found = available
                .iter()
                .any(|l| l.layer_name_as_c_str().is_ok_and(|n| n == VALIDATION_LAYER));
            if !found {
                return Err(GpuError::NoValidationLayer);
            }
            layers.push(VALIDATION_LAYER.as_ptr());
            extensions.push(ash::ext::debug_utils::NAME.as_ptr());
        }

        let app_info = vk::ApplicationInfo::default()
            .application_name(c"caustics")
            .engine_name(c"caustics")
            .api_version(vk::API_VERSION_1_3);
        let enables = [vk::ValidationFeatureEnableEXT::SYNCHRONIZATION_VALIDATION];
        let mut features =
            vk::ValidationFeaturesEXT::default().enabled_validation_features(&enables);
        // Chained into the create info too, so messages from vkCreateInstance
        // and vkDestroyInstance are caught.
        let mut instance_messenger = messenger_info(&log);
        let mut create_info = vk::InstanceCreateInfo::default()
            .application_info(&app_info)
            .enabled_layer_names(&layers)
            .enabled_extension_names(&extensions);
        if options.validation {
            create_info = create_info
                .push_next(&mut features)
                .push_next(&mut instance_messenger);
        }
        let instance =
            unsafe { entry.create_instance(&create_info, None) }.map_err(instance_error)?;

        let debug_utils = if options.validation {
            let loader = ash::ext::debug_utils::Instance::new(&entry, &instance);
            match unsafe { loader.create_debug_utils_messenger(&messenger_info(&log), None) } {
                Ok(messenger) => Some((loader, messenger)),
                Err(r) => {
                    unsafe { instance.destroy_instance(None) };
                    return Err(GpuError::vulkan("vkCreateDebugUtilsMessengerEXT", r));
                }
            }
        } else {
            None
        };

        // From here on, a failure must still destroy the instance: build a
        // partial owner whose Drop does that.
        let partial = PartialInstance {
            instance,
            debug_utils,
        };
        let wanted = options.device_name.clone().or_else(|| {
            std::env::var("CAUSTICS_DEVICE")
                .ok()
                .filter(|s| !s.is_empty())
        });
        let physical_device = pick_device(&partial.instance, wanted.as_deref())?;
        let info = describe(&partial.instance, physical_device);
        let properties = unsafe {
            partial
                .instance
                .get_physical_device_properties(physical_device)
        };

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
        let device_extensions = [ash::khr::push_descriptor::NAME.as_ptr()];
        let mut features13 = vk::PhysicalDeviceVulkan13Features::default()
            .synchronization2(true)
            .maintenance4(true);
        let device_info = vk::DeviceCreateInfo::default()
            .queue_create_infos(&queue_info)
            .enabled_extension_names(&device_extensions)
            .push_next(&mut features13);
        let device = unsafe {
            partial
                .instance
                .create_device(physical_device, &device_info, None)
        }
        .map_err(|r| GpuError::vulkan("vkCreateDevice", r))?;
        let queue = unsafe { device.get_device_queue(queue_family, 0) };

        let pool_info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(queue_family)
            .flags(vk::CommandPoolCreateFlags::TRANSIENT);
        let command_pool = match unsafe { device.create_command_pool(&pool_info, None) } {
            Ok(pool) => pool,
            Err(r) => {
                unsafe { device.destroy_device(None) };
                return Err(GpuError::vulkan("vkCreateCommandPool", r));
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
                unsafe {
                    device.destroy_command_pool(command_pool, None);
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
            command_pool: Mutex::new(command_pool),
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

    pub(crate) fn command_pool(&self) -> std::sync::MutexGuard<'_, vk::CommandPool> {
        self.command_pool.lock().unwrap_or_else(|e| e.into_inner())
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

    /// Blocks until the device is idle. Only for teardown and tests — frames
    /// synchronise with fences and barriers.
    pub fn wait_idle(&self) -> Result<(), GpuError> {
        vk_check("vkDeviceWaitIdle", unsafe {
            self.device.device_wait_idle()
        })
    }
}

impl Drop for Context {
    fn drop(&mut self) {
        unsafe {
            // Teardown only: everything that used the device has been dropped
            // (they hold an Arc), but the queue may still be executing.
            let _ = self.device.device_wait_idle();
            // The allocator frees its memory blocks; it must go before the device.
            ManuallyDrop::drop(&mut self.allocator);
            self.device.destroy_command_pool(
                *self
                    .command_pool
                    .get_mut()
                    .unwrap_or_else(|e| e.into_inner()),
                None,
            );
            self.device.destroy_device(None);
            if let Some((loader, messenger)) = self.debug_utils.take() {
                loader.destroy_debug_utils_messenger(messenger, None);
            }
            self.instance.destroy_instance(None);
        }
    }
}

/// An instance (and messenger) not yet handed to a `Context`: destroyed if
/// device creation fails part way.
struct PartialInstance {
    instance: ash::Instance,
    debug_utils: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
}

impl PartialInstance {
    #[allow(clippy::type_complexity)]
    fn into_parts(
        self,
    ) -> (
        ash::Instance,
        Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
    ) {
        let this = ManuallyDrop::new(self);
        // SAFETY: `this` is never dropped, so each field is moved out once.
        unsafe {
            (
                std::ptr::read(&this.instance),
                std::ptr::read(&this.debug_utils),
            )
        }
    }
}

impl Drop for PartialInstance {
    fn drop(&mut self) {
        unsafe {
            if let Some((loader, messenger)) = self.debug_utils.take() {
                loader.destroy_debug_utils_messenger(messenger, None);
            }
            self.instance.destroy_instance(None);
        }
    }
}

/// The loader answers INCOMPATIBLE_DRIVER when it finds no driver at all.
fn instance_error(result: vk::Result) -> GpuError {
    match result {
        vk::Result::ERROR_INCOMPATIBLE_DRIVER => GpuError::NoDevice,
        r => GpuError::vulkan("vkCreateInstance", r),
    }
}

fn device_rank(kind: vk::PhysicalDeviceType) -> u32 {
    match kind {
        vk::PhysicalDeviceType::DISCRETE_GPU => 0,
        vk::PhysicalDeviceType::INTEGRATED_GPU => 1,
        vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
        vk::PhysicalDeviceType::CPU => 3,
        _ => 4,
    }
}

fn pick_device(
    instance: &ash::Instance,
    wanted: Option<&str>,
) -> Result<vk::PhysicalDevice, GpuError> {
    let devices = unsafe { instance.enumerate_physical_devices() }
        .map_err(|r| GpuError::vulkan("vkEnumeratePhysicalDevices", r))?;
    if devices.is_empty() {
        return Err(GpuError::NoDevice);
    }
    let described: Vec<(vk::PhysicalDevice, DeviceInfo, u32)> = devices
        .into_iter()
        .map(|d| {
            let info = describe(instance, d);
            let kind = unsafe { instance.get_physical_device_properties(d) }.device_type;
            (d, info, device_rank(kind))
        })
        .collect();
    if let Some(wanted) = wanted {
        let needle = wanted.to_lowercase();
        let (device, info, _) = described
            .iter()
            .find(|(_, info, _)| info.name.to_lowercase().contains(&needle))
            .ok_or_else(|| GpuError::NoMatchingDevice {
                wanted: wanted.to_string(),
                found: described.iter().map(|(_, i, _)| i.name.clone()).collect(),
            })?;
        if let Some(why) = &info.unsupported {
            return Err(GpuError::Unsupported {
                device: info.name.clone(),
                why: why.clone(),
            });
        }
        return Ok(*device);
    }
    described
        .iter()
        .filter(|(_, info, _)| info.unsupported.is_none())
        .min_by_key(|(_, _, rank)| *rank)
        .map(|(d, _, _)| *d)
        .ok_or_else(|| GpuError::Unsupported {
            device: described
                .iter()
                .map(|(_, i, _)| i.name.clone())
                .collect::<Vec<_>>()
                .join(", "),
            why: described
                .iter()
                .filter_map(|(_, i, _)| i.unsupported.clone())
                .collect::<Vec<_>>()
                .join("; "),
        })
}

fn describe(instance: &ash::Instance, device: vk::PhysicalDevice) -> DeviceInfo {
    let mut driver = vk::PhysicalDeviceDriverProperties::default();
    let mut subgroup = vk::PhysicalDeviceSubgroupProperties::default();
    let mut props2 = vk::PhysicalDeviceProperties2::default()
        .push_next(&mut driver)
        .push_next(&mut subgroup);
    unsafe { instance.get_physical_device_properties2(device, &mut props2) };
    let props = props2.properties;
    let mut f13 = vk::PhysicalDeviceVulkan13Features::default();
    let mut f2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut f13);
    unsafe { instance.get_physical_device_features2(device, &mut f2) };
    let extensions =
        unsafe { instance.enumerate_device_extension_properties(device) }.unwrap_or_default();
    let has_push_descriptor = extensions.iter().any(|e| {
        e.extension_name_as_c_str()
            .is_ok_and(|n| n == ash::khr::push_descriptor::NAME)
    });
    let mut problems = Vec::new();
    if props.api_version < vk::API_VERSION_1_3 {
        problems.push("Vulkan 1.3 is required".to_string());
    }
    if f13.synchronization2 == vk::FALSE {
        problems.push("synchronization2 is not supported".into());
    }
    if f13.maintenance4 == vk::FALSE {
        problems.push("maintenance4 is not supported".into());
    }
    if !has_push_descriptor {
        problems.push("VK_KHR_push_descriptor is not supported".into());
    }
    // The staged pass 2's camera walk reserves its queue slots a subgroup at a
    // time; without these, only the fused pass 2 runs (Settings::validate_for).
    let subgroup_ops = vk::SubgroupFeatureFlags::ARITHMETIC | vk::SubgroupFeatureFlags::BALLOT;
    let subgroup_arithmetic = subgroup
        .supported_stages
        .contains(vk::ShaderStageFlags::COMPUTE)
        && subgroup.supported_operations.contains(subgroup_ops);
    if props.limits.timestamp_compute_and_graphics == vk::FALSE {
        problems.push("timestamps on compute queues are not supported".into());
    }
    let memory = unsafe { instance.get_physical_device_memory_properties(device) };
    let memory_types = memory
        .memory_types_as_slice()
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let heap = memory.memory_heaps[t.heap_index as usize];
            format!(
                "type {i}: heap {} ({} MiB{}), {:?}",
                t.heap_index,
                heap.size >> 20,
                if heap.flags.contains(vk::MemoryHeapFlags::DEVICE_LOCAL) {
                    ", device-local"
                } else {
                    ""
                },
                t.property_flags
            )
        })
        .collect();
    let c_str = |s: Result<&CStr, _>| {
        s.map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    DeviceInfo {
        name: c_str(props.device_name_as_c_str()),
        device_type: format!("{:?}", props.device_type),
        driver: format!(
            "{} {}",
            c_str(driver.driver_name_as_c_str()),
            c_str(driver.driver_info_as_c_str())
        )
        .trim()
        .to_string(),
        api_version: format!(
            "{}.{}.{}",
            vk::api_version_major(props.api_version),
            vk::api_version_minor(props.api_version),
            vk::api_version_patch(props.api_version)
        ),
        max_storage_buffer_range: props.limits.max_storage_buffer_range as u64,
        max_texel_buffer_elements: props.limits.max_texel_buffer_elements as u64,
        max_memory_allocation_size: {
            let mut m3 = vk::PhysicalDeviceMaintenance3Properties::default();
            let mut p = vk::PhysicalDeviceProperties2::default().push_next(&mut m3);
            unsafe { instance.get_physical_device_properties2(device, &mut p) };
            m3.max_memory_allocation_size
        },
        max_workgroup_invocations: props.limits.max_compute_work_group_invocations,
        max_workgroup_count: props.limits.max_compute_work_group_count,
        max_push_constants_size: props.limits.max_push_constants_size,
        subgroup_size: subgroup.subgroup_size,
        subgroup_arithmetic,
        timestamp_period_ns: props.limits.timestamp_period,
        non_coherent_atom_size: props.limits.non_coherent_atom_size,
        memory_types,
        unsupported: if problems.is_empty() {
            None
        } else {
            Some(problems.join("; "))
        },
    }
}
