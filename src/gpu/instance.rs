//! The Vulkan instance: the validation layer and synchronization validation
//! when asked for, and the debug-utils messenger that records their messages.

use super::validation::{messenger_info, ValidationLog};
use super::GpuError;
use ash::vk;
use std::ffi::{c_char, CStr};
use std::mem::ManuallyDrop;

const VALIDATION_LAYER: &CStr = c"VK_LAYER_KHRONOS_validation";

/// An instance (and messenger) not yet handed to a `Context`: destroyed if
/// device creation fails part way.
pub(super) struct PartialInstance {
    pub(super) instance: ash::Instance,
    pub(super) debug_utils: Option<(ash::ext::debug_utils::Instance, vk::DebugUtilsMessengerEXT)>,
}

impl PartialInstance {
    /// An instance for Vulkan 1.3, with the validation layer (and
    /// synchronization validation, and a messenger into `log`) if asked,
    /// and a display's surface extensions.
    pub(super) fn create(
        entry: &ash::Entry,
        validation: bool,
        log: &std::sync::Arc<ValidationLog>,
        surface_extensions: &[*const c_char],
    ) -> Result<Self, GpuError> {
        let mut layers: Vec<*const c_char> = Vec::new();
        let mut extensions: Vec<*const c_char> = surface_extensions.to_vec();
        if validation {
            // SAFETY: the entry (the loaded Vulkan loader) is alive.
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
        let mut instance_messenger = messenger_info(log);
        let mut create_info = vk::InstanceCreateInfo::default()
            .application_info(&app_info)
            .enabled_layer_names(&layers)
            .enabled_extension_names(&extensions);
        if validation {
            create_info = create_info
                .push_next(&mut features)
                .push_next(&mut instance_messenger);
        }
        let instance =
            // SAFETY: the create info and everything it points to outlive the call.
            unsafe { entry.create_instance(&create_info, None) }.map_err(instance_error)?;

        let debug_utils = if validation {
            let loader = ash::ext::debug_utils::Instance::new(entry, &instance);
            // SAFETY: we own these handles, and every submission that used them has been waited for, so the device is done with them.
            match unsafe { loader.create_debug_utils_messenger(&messenger_info(log), None) } {
                Ok(messenger) => Some((loader, messenger)),
                Err(r) => {
                    // SAFETY: we own these handles, and every submission that used them has been waited for, so the device is done with them.
                    unsafe { instance.destroy_instance(None) };
                    return Err(GpuError::vulkan("vkCreateDebugUtilsMessengerEXT", r));
                }
            }
        } else {
            None
        };
        Ok(Self {
            instance,
            debug_utils,
        })
    }

    #[allow(clippy::type_complexity)]
    pub(super) fn into_parts(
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
        // SAFETY: we own these handles, and every submission that used them has been waited for, so the device is done with them.
        unsafe {
            if let Some((loader, messenger)) = self.debug_utils.take() {
                loader.destroy_debug_utils_messenger(messenger, None);
            }
            self.instance.destroy_instance(None);
        }
    }
}

/// The loader answers INCOMPATIBLE_DRIVER when it finds no driver at all.
pub(super) fn instance_error(result: vk::Result) -> GpuError {
    match result {
        vk::Result::ERROR_INCOMPATIBLE_DRIVER => GpuError::NoDevice,
        r => GpuError::vulkan("vkCreateInstance", r),
    }
}
