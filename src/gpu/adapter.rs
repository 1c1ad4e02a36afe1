//! Choosing the physical device and describing it: the limits that matter
//! here, a discrete GPU preferred, a CPU device such as lavapipe accepted.

use super::GpuError;
use ash::vk;
use std::ffi::CStr;

/// What we report about a physical device (`caustics devices`).
#[derive(Clone, Debug)]
pub struct DeviceInfo {
    pub name: String,
    pub device_type: String,
    /// A CPU implementation (VK_PHYSICAL_DEVICE_TYPE_CPU: lavapipe).
    pub cpu_device: bool,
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

fn device_rank(kind: vk::PhysicalDeviceType) -> u32 {
    match kind {
        vk::PhysicalDeviceType::DISCRETE_GPU => 0,
        vk::PhysicalDeviceType::INTEGRATED_GPU => 1,
        vk::PhysicalDeviceType::VIRTUAL_GPU => 2,
        vk::PhysicalDeviceType::CPU => 3,
        _ => 4,
    }
}

pub(super) fn pick_device(
    instance: &ash::Instance,
    wanted: Option<&str>,
) -> Result<vk::PhysicalDevice, GpuError> {
    // SAFETY: the instance is alive for the call.
    let devices = unsafe { instance.enumerate_physical_devices() }
        .map_err(|r| GpuError::vulkan("vkEnumeratePhysicalDevices", r))?;
    if devices.is_empty() {
        return Err(GpuError::NoDevice);
    }
    let described: Vec<(vk::PhysicalDevice, DeviceInfo, u32)> = devices
        .into_iter()
        .map(|d| {
            let info = describe(instance, d);
            // SAFETY: the instance is alive and `device` is one of its physical devices.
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

pub(super) fn describe(instance: &ash::Instance, device: vk::PhysicalDevice) -> DeviceInfo {
    let mut driver = vk::PhysicalDeviceDriverProperties::default();
    let mut subgroup = vk::PhysicalDeviceSubgroupProperties::default();
    let mut props2 = vk::PhysicalDeviceProperties2::default()
        .push_next(&mut driver)
        .push_next(&mut subgroup);
    // SAFETY: the instance is alive and `device` is one of its physical devices.
    unsafe { instance.get_physical_device_properties2(device, &mut props2) };
    let props = props2.properties;
    let mut f13 = vk::PhysicalDeviceVulkan13Features::default();
    let mut f2 = vk::PhysicalDeviceFeatures2::default().push_next(&mut f13);
    // SAFETY: the instance is alive and `device` is one of its physical devices.
    unsafe { instance.get_physical_device_features2(device, &mut f2) };
    let extensions =
        unsafe { instance.enumerate_device_extension_properties(device) }.unwrap_or_default();
    let has_push_descriptor = extensions.iter().any(|e| {
        e.extension_name_as_c_str()
            .is_ok_and(|n| n == ash::khr::push_descriptor::NAME)
    });
    let mut problems = missing_requirements(&props, &f13, has_push_descriptor);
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
    // SAFETY: the instance is alive and `device` is one of its physical devices.
    let memory = unsafe { instance.get_physical_device_memory_properties(device) };
    let memory_types = memory_types(&memory);
    let c_str = |s: Result<&CStr, _>| {
        s.map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    DeviceInfo {
        name: c_str(props.device_name_as_c_str()),
        device_type: format!("{:?}", props.device_type),
        cpu_device: props.device_type == vk::PhysicalDeviceType::CPU,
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
            // SAFETY: the instance is alive and `device` is one of its physical devices.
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

/// What the renderer needs that the device lacks, each in a line.
fn missing_requirements(
    props: &vk::PhysicalDeviceProperties,
    f13: &vk::PhysicalDeviceVulkan13Features<'_>,
    has_push_descriptor: bool,
) -> Vec<String> {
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
    problems
}

/// Each memory type with its heap, for `caustics devices`.
fn memory_types(memory: &vk::PhysicalDeviceMemoryProperties) -> Vec<String> {
    memory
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
        .collect()
}
