//! Buffers in explicitly chosen memory: device-local, or host-visible staging
//! for upload or readback, with flush/invalidate where memory is not coherent.

use super::{vk_check, Context, GpuError};
use ash::vk;
use gpu_allocator::vulkan::{Allocation, AllocationCreateDesc, AllocationScheme};
use gpu_allocator::MemoryLocation;
use std::sync::Arc;

/// Where a buffer lives. A discrete GPU has separate memories for these;
/// lavapipe has one type for all, but we never rely on that.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MemoryKind {
    /// Fast for the device; not mapped.
    DeviceLocal,
    /// Host-visible, written by the CPU, read by a transfer (write-combined
    /// on many GPUs: write sequentially, never read).
    Upload,
    /// Host-visible and preferably cached, written by a transfer, read by the CPU.
    Readback,
}

/// How a buffer may be used (a small subset of Vulkan's flags).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BufferUsage(vk::BufferUsageFlags);

impl BufferUsage {
    pub const UNIFORM: Self = Self(vk::BufferUsageFlags::UNIFORM_BUFFER);
    pub const STORAGE: Self = Self(vk::BufferUsageFlags::STORAGE_BUFFER);
    pub const TRANSFER_SRC: Self = Self(vk::BufferUsageFlags::TRANSFER_SRC);
    pub const TRANSFER_DST: Self = Self(vk::BufferUsageFlags::TRANSFER_DST);
    /// The arguments of an indirect dispatch.
    pub const INDIRECT: Self = Self(vk::BufferUsageFlags::INDIRECT_BUFFER);
    /// Read by shaders as a `(u)samplerBuffer` through its texel view (see
    /// `Buffer::with_texel_view`).
    pub const UNIFORM_TEXEL: Self = Self(vk::BufferUsageFlags::UNIFORM_TEXEL_BUFFER);
    /// Read and written by shaders as a `uimageBuffer` through its texel view.
    pub const STORAGE_TEXEL: Self = Self(vk::BufferUsageFlags::STORAGE_TEXEL_BUFFER);
}

impl std::ops::BitOr for BufferUsage {
    type Output = Self;
    fn bitor(self, rhs: Self) -> Self {
        Self(self.0 | rhs.0)
    }
}

/// The format of a buffer's texel view.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TexelFormat {
    /// Four 32-bit words a texel (`uvec4`).
    Rgba32Uint,
    /// One 32-bit word a texel (`uint`).
    R32Uint,
}

impl TexelFormat {
    fn vk(self) -> vk::Format {
        match self {
            TexelFormat::Rgba32Uint => vk::Format::R32G32B32A32_UINT,
            TexelFormat::R32Uint => vk::Format::R32_UINT,
        }
    }

    pub fn bytes(self) -> u64 {
        match self {
            TexelFormat::Rgba32Uint => 16,
            TexelFormat::R32Uint => 4,
        }
    }
}

pub struct Buffer {
    raw: vk::Buffer,
    /// The whole buffer as texels, when made by `with_texel_view`.
    texel_view: Option<vk::BufferView>,
    allocation: Option<Allocation>,
    size: u64,
    kind: MemoryKind,
    name: String,
    ctx: Arc<Context>,
}

impl Buffer {
    pub fn new(
        ctx: &Arc<Context>,
        name: &str,
        size: u64,
        usage: BufferUsage,
        kind: MemoryKind,
    ) -> Result<Self, GpuError> {
        let atom = ctx.limits().non_coherent_atom_size.max(1);
        // Host-visible buffers are padded to whole non-coherent atoms so that
        // flush/invalidate ranges never spill past the allocation.
        let alloc_size = match kind {
            MemoryKind::DeviceLocal => size.max(4),
            _ => size.max(4).div_ceil(atom) * atom,
        };
        let info = vk::BufferCreateInfo::default()
            .size(alloc_size)
            .usage(usage.0)
            .sharing_mode(vk::SharingMode::EXCLUSIVE);
        let device = &ctx.device;
        // SAFETY: the device is alive (its Context outlives every owner through an Arc) and the info passed is complete and valid for the call.
        let raw = vk_check("vkCreateBuffer", unsafe {
            device.create_buffer(&info, None)
        })?;
        // SAFETY: the device is alive (its Context outlives every owner through an Arc) and the info passed is complete and valid for the call.
        let mut requirements = unsafe { device.get_buffer_memory_requirements(raw) };
        if kind != MemoryKind::DeviceLocal {
            requirements.alignment = requirements.alignment.max(atom);
        }
        let location = match kind {
            MemoryKind::DeviceLocal => MemoryLocation::GpuOnly,
            MemoryKind::Upload => MemoryLocation::CpuToGpu,
            MemoryKind::Readback => MemoryLocation::GpuToCpu,
        };
        let allocation = ctx.allocator().allocate(&AllocationCreateDesc {
            name,
            requirements,
            location,
            linear: true,
            allocation_scheme: AllocationScheme::GpuAllocatorManaged,
        });
        let allocation = match allocation {
            Ok(a) => a,
            Err(e) => {
                // SAFETY: we own these handles, and every submission that used them has been waited for, so the device is done with them.
                unsafe { device.destroy_buffer(raw, None) };
                return Err(e.into());
            }
        };
        let buffer = Self {
            raw,
            texel_view: None,
            allocation: Some(allocation),
            size,
            kind,
            name: name.to_string(),
            ctx: ctx.clone(),
        };
        let a = buffer.allocation.as_ref().unwrap();
        // SAFETY: the device is alive (its Context outlives every owner through an Arc) and the info passed is complete and valid for the call.
        vk_check("vkBindBufferMemory", unsafe {
            device.bind_buffer_memory(raw, a.memory(), a.offset())
        })?;
        Ok(buffer)
    }

    /// A device-local buffer that shaders can also read, or read and
    /// write, as texels of `format` (a uniform or storage texel buffer: on
    /// lavapipe a texel access is one vector gather or scatter, where a
    /// storage-buffer access loops over the SIMD lanes, a member at a
    /// time). Both formats are mandatory for both kinds of view. `size`
    /// must be whole texels, at most the device's `maxTexelBufferElements`
    /// of them.
    pub fn with_texel_view(
        ctx: &Arc<Context>,
        name: &str,
        size: u64,
        usage: BufferUsage,
        format: TexelFormat,
    ) -> Result<Self, GpuError> {
        assert!(
            size > 0 && size.is_multiple_of(format.bytes()),
            "{name}: {size} bytes are not whole texels"
        );
        let mut buffer = Self::new(
            ctx,
            name,
            size,
            usage | BufferUsage::UNIFORM_TEXEL | BufferUsage::STORAGE_TEXEL,
            MemoryKind::DeviceLocal,
        )?;
        let info = vk::BufferViewCreateInfo::default()
            .buffer(buffer.raw)
            .format(format.vk())
            .offset(0)
            .range(size);
        // SAFETY: the device is alive (its Context outlives every owner through an Arc) and the info passed is complete and valid for the call.
        buffer.texel_view = Some(vk_check("vkCreateBufferView", unsafe {
            ctx.device.create_buffer_view(&info, None)
        })?);
        Ok(buffer)
    }

    pub fn size(&self) -> u64 {
        self.size
    }

    pub(crate) fn texel_view(&self) -> Option<vk::BufferView> {
        self.texel_view
    }

    pub fn kind(&self) -> MemoryKind {
        self.kind
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    pub(crate) fn raw(&self) -> vk::Buffer {
        self.raw
    }

    /// Whether the memory needs explicit flush/invalidate.
    pub fn is_coherent(&self) -> bool {
        self.allocation()
            .memory_properties()
            .contains(vk::MemoryPropertyFlags::HOST_COHERENT)
    }

    /// The memory type's properties the allocator chose, e.g.
    /// "DEVICE_LOCAL | HOST_VISIBLE | HOST_COHERENT | HOST_CACHED".
    pub fn memory_properties(&self) -> String {
        format!("{:?}", self.allocation().memory_properties())
    }

    /// Copies `data` to the start of a host-visible buffer and flushes it, so
    /// a transfer submitted afterwards sees it.
    pub fn write<T: bytemuck::Pod>(&mut self, data: &[T]) -> Result<(), GpuError> {
        let bytes: &[u8] = bytemuck::cast_slice(data);
        if bytes.len() as u64 > self.size {
            return Err(self.access_error(format!(
                "cannot write {} bytes into {} bytes",
                bytes.len(),
                self.size
            )));
        }
        let allocation = self
            .allocation
            .as_mut()
            .expect("allocation lives until drop");
        let mapped = allocation
            .mapped_slice_mut()
            .ok_or_else(|| GpuError::BufferAccess {
                name: self.name.clone(),
                why: "is not host-visible".into(),
            })?;
        mapped[..bytes.len()].copy_from_slice(bytes);
        self.flush_or_invalidate(bytes.len() as u64, true)
    }

    /// Invalidates (where not coherent) and returns the first `size()` bytes,
    /// as written by the device before the fence the caller waited on.
    pub fn read_bytes(&self) -> Result<&[u8], GpuError> {
        self.flush_or_invalidate(self.size, false)?;
        let mapped = self
            .allocation()
            .mapped_slice()
            .ok_or_else(|| self.access_error("is not host-visible".into()))?;
        Ok(&mapped[..self.size as usize])
    }

    /// `read_bytes` copied into a `Vec<T>` (a memcpy out of mapped memory).
    pub fn read_vec<T: bytemuck::Pod>(&self) -> Result<Vec<T>, GpuError> {
        let bytes = self.read_bytes()?;
        let whole = bytes.len() - bytes.len() % std::mem::size_of::<T>();
        Ok(bytemuck::pod_collect_to_vec(&bytes[..whole]))
    }

    fn allocation(&self) -> &Allocation {
        self.allocation
            .as_ref()
            .expect("allocation lives until drop")
    }

    fn access_error(&self, why: String) -> GpuError {
        GpuError::BufferAccess {
            name: self.name.clone(),
            why,
        }
    }

    fn flush_or_invalidate(&self, len: u64, flush: bool) -> Result<(), GpuError> {
        if self.is_coherent() || len == 0 {
            return Ok(());
        }
        let atom = self.ctx.limits().non_coherent_atom_size.max(1);
        let a = self.allocation();
        // Offset and size are atom-aligned by construction (see `new`).
        let range = vk::MappedMemoryRange::default()
            // SAFETY: the allocation is alive while `self` is.
            .memory(unsafe { a.memory() })
            .offset(a.offset())
            .size(len.div_ceil(atom) * atom);
        let device = &self.ctx.device;
        if flush {
            // SAFETY: the device is alive (its Context outlives every owner through an Arc) and the info passed is complete and valid for the call.
            vk_check("vkFlushMappedMemoryRanges", unsafe {
                device.flush_mapped_memory_ranges(&[range])
            })
        } else {
            // SAFETY: the device is alive (its Context outlives every owner through an Arc) and the info passed is complete and valid for the call.
            vk_check("vkInvalidateMappedMemoryRanges", unsafe {
                device.invalidate_mapped_memory_ranges(&[range])
            })
        }
    }
}

impl Drop for Buffer {
    fn drop(&mut self) {
        // SAFETY: we own these handles, and every submission that used them has been waited for, so the device is done with them.
        unsafe {
            if let Some(view) = self.texel_view.take() {
                self.ctx.device.destroy_buffer_view(view, None);
            }
            self.ctx.device.destroy_buffer(self.raw, None)
        };
        if let Some(allocation) = self.allocation.take() {
            if let Err(e) = self.ctx.allocator().free(allocation) {
                tracing::error!("freeing buffer {}: {e}", self.name);
            }
        }
    }
}

/// Test hook: forgets `buffer`'s `vk::Buffer` (freeing its memory and its
/// hold on the context), so a test can show that the harness catches the
/// leak that validation reports at vkDestroyDevice.
#[doc(hidden)]
pub fn leak_for_test(buffer: Buffer) {
    let mut buffer = std::mem::ManuallyDrop::new(buffer);
    if let Some(allocation) = buffer.allocation.take() {
        let _ = buffer.ctx.allocator().free(allocation);
    }
    // SAFETY: `buffer` is never dropped; each field is dropped exactly once
    // here, except the raw handle, which is deliberately leaked.
    unsafe {
        std::ptr::drop_in_place(&mut buffer.ctx);
        std::ptr::drop_in_place(&mut buffer.name);
    }
}
