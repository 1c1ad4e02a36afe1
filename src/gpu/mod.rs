//! The only place that calls Vulkan. Everything here owns what it creates
//! and frees it on `Drop`; callers never see a handle they must destroy.

mod adapter;
mod buffer;
mod commands;
mod context;
mod conv;
mod image;
mod instance;
mod pipeline;
pub mod present;
pub mod reflect;
pub mod sync;
mod timing;
mod validation;

pub use buffer::{leak_for_test, Buffer, BufferUsage, MemoryKind, TexelFormat};
pub use commands::Recorder;
pub use context::{Context, ContextOptions, DeviceInfo};
pub use conv::BindingKind;
pub use image::StorageImage;
pub use pipeline::{Binding, ComputePipeline};
pub use sync::{Access, Barrier};
pub use timing::{StageMillis, StageName, Timeline, TimestampQueries};
pub use validation::{ValidationLog, ValidationMessage};

use ash::vk;

#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    #[error(
        "cannot load the Vulkan loader ({0}); install it and a driver, e.g. \
         `apt-get install libvulkan1 mesa-vulkan-drivers` (lavapipe, Mesa's CPU Vulkan)"
    )]
    NoLoader(String),
    #[error(
        "no Vulkan device found; install a driver, e.g. `apt-get install mesa-vulkan-drivers` \
         (lavapipe, Mesa's CPU Vulkan)"
    )]
    NoDevice,
    #[error("no Vulkan device's name contains {wanted:?} (CAUSTICS_DEVICE); found: {}", found.join(", "))]
    NoMatchingDevice { wanted: String, found: Vec<String> },
    #[error("Vulkan device {device} cannot run caustics: {why}")]
    Unsupported { device: String, why: String },
    #[error(
        "validation requested but VK_LAYER_KHRONOS_validation is not installed; \
         install it with `apt-get install vulkan-validationlayers`"
    )]
    NoValidationLayer,
    #[error("{call} failed: {result:?}")]
    Vulkan {
        call: &'static str,
        result: vk::Result,
    },
    #[error("GPU memory allocation failed: {0}")]
    Allocation(#[from] gpu_allocator::AllocationError),
    #[error("invalid SPIR-V for shader {0}")]
    InvalidSpirv(String),
    /// A pipeline made on a thread of its own failed before (that error
    /// went to the first caller).
    #[error("the {0} pipeline could not be made")]
    Unmade(&'static str),
    /// The host's bindings and the shader's disagree (found when the
    /// pipeline is made, from the shader's SPIR-V).
    #[error("shader {shader}: binding `{binding}`: {problem}")]
    Binding {
        shader: String,
        binding: String,
        problem: String,
    },
    #[error("buffer {name}: {why}")]
    BufferAccess { name: String, why: String },
}

impl GpuError {
    pub(crate) fn vulkan(call: &'static str, result: vk::Result) -> Self {
        Self::Vulkan { call, result }
    }
}

pub(crate) fn vk_check<T>(call: &'static str, r: Result<T, vk::Result>) -> Result<T, GpuError> {
    r.map_err(|result| GpuError::vulkan(call, result))
}
