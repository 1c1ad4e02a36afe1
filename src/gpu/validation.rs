//! The validation message log: every warning and error the Khronos layer (or
//! the loader) reports through VK_EXT_debug_utils is recorded here, so a test
//! or `--validate` can fail on any of them.

use ash::vk;
use std::ffi::{c_void, CStr};
use std::sync::Mutex;

/// One recorded message.
#[derive(Clone, Debug)]
pub struct ValidationMessage {
    pub severity: &'static str,
    /// The VUID or SYNC-HAZARD-* name, when the layer gives one.
    pub id: String,
    pub text: String,
}

impl std::fmt::Display for ValidationMessage {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "[{}] {}: {}", self.severity, self.id, self.text)
    }
}

/// Messages collected from the debug-utils callback. Shared (by `Arc`) between
/// the context and whoever wants to look after the device is gone, which is
/// when leak reports arrive.
#[derive(Default, Debug)]
pub struct ValidationLog {
    messages: Mutex<Vec<ValidationMessage>>,
}

impl ValidationLog {
    pub fn messages(&self) -> Vec<ValidationMessage> {
        self.lock().clone()
    }

    pub fn count(&self) -> usize {
        self.lock().len()
    }

    /// Whether any message's id or text contains `needle`.
    pub fn contains(&self, needle: &str) -> bool {
        self.lock()
            .iter()
            .any(|m| m.id.contains(needle) || m.text.contains(needle))
    }

    pub fn clear(&self) {
        self.lock().clear();
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Vec<ValidationMessage>> {
        // A panic while holding the lock cannot leave the Vec inconsistent.
        self.messages.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn record(&self, message: ValidationMessage) {
        tracing::error!(target: "vulkan", "{message}");
        self.lock().push(message);
    }
}

/// Severities that count as a failure. Info and verbose are only logged.
pub(crate) fn counted_severities() -> vk::DebugUtilsMessageSeverityFlagsEXT {
    vk::DebugUtilsMessageSeverityFlagsEXT::WARNING | vk::DebugUtilsMessageSeverityFlagsEXT::ERROR
}

pub(crate) fn messenger_info(log: &ValidationLog) -> vk::DebugUtilsMessengerCreateInfoEXT<'_> {
    vk::DebugUtilsMessengerCreateInfoEXT::default()
        .message_severity(counted_severities())
        .message_type(
            vk::DebugUtilsMessageTypeFlagsEXT::GENERAL
                | vk::DebugUtilsMessageTypeFlagsEXT::VALIDATION
                | vk::DebugUtilsMessageTypeFlagsEXT::PERFORMANCE,
        )
        .pfn_user_callback(Some(debug_callback))
        .user_data(log as *const ValidationLog as *mut c_void)
}

unsafe extern "system" fn debug_callback(
    severity: vk::DebugUtilsMessageSeverityFlagsEXT,
    _types: vk::DebugUtilsMessageTypeFlagsEXT,
    data: *const vk::DebugUtilsMessengerCallbackDataEXT<'_>,
    user_data: *mut c_void,
) -> vk::Bool32 {
    // SAFETY: `user_data` is the `ValidationLog` the messenger was created
    // with; the context keeps it alive (Arc) until after the messenger and
    // instance are destroyed. `data` is valid for the call.
    let (log, data) = unsafe { (&*(user_data as *const ValidationLog), &*data) };
    let to_string = |s: Option<&CStr>| {
        s.map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    let message = ValidationMessage {
        severity: if severity.contains(vk::DebugUtilsMessageSeverityFlagsEXT::ERROR) {
            "error"
        } else {
            "warning"
        },
        // SAFETY: the layer passes valid, NUL-terminated strings (or null).
        id: to_string(unsafe { data.message_id_name_as_c_str() }),
        text: to_string(unsafe { data.message_as_c_str() }),
    };
    log.record(message);
    vk::FALSE
}
