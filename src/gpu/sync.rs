//! Named accesses and the barriers between them (synchronization2).
//!
//! As in vk-sync, a barrier is written as (previous access, next access) and
//! the stage, access and layout masks come from one table, `Access::info`.

use super::{Buffer, StorageImage};
use ash::vk;

/// One way a resource is used. Image accesses imply a layout.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Access {
    /// No previous access: contents are discarded (images go from UNDEFINED).
    Nothing,
    /// Storage-buffer, storage-image, uniform-buffer or texel-buffer reads.
    ComputeShaderRead,
    ComputeShaderWrite,
    /// The workgroup counts of an indirect dispatch.
    IndirectCommandRead,
    TransferRead,
    TransferWrite,
    HostRead,
    HostWrite,
}

/// The masks and image layout of an access.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct AccessInfo {
    pub stage: vk::PipelineStageFlags2,
    pub access: vk::AccessFlags2,
    pub layout: vk::ImageLayout,
}

impl Access {
    pub fn info(self) -> AccessInfo {
        use vk::AccessFlags2 as A;
        use vk::ImageLayout as L;
        use vk::PipelineStageFlags2 as S;
        let (stage, access, layout) = match self {
            Access::Nothing => (S::NONE, A::NONE, L::UNDEFINED),
            Access::ComputeShaderRead => (
                S::COMPUTE_SHADER,
                A::SHADER_STORAGE_READ | A::UNIFORM_READ | A::SHADER_SAMPLED_READ,
                L::GENERAL,
            ),
            // Storage writes in our shaders never read back what they wrote
            // from other invocations, but shaders do read-modify-write their
            // own texels, so a write also counts as a read.
            Access::ComputeShaderWrite => (
                S::COMPUTE_SHADER,
                A::SHADER_STORAGE_WRITE | A::SHADER_STORAGE_READ,
                L::GENERAL,
            ),
            Access::IndirectCommandRead => (S::DRAW_INDIRECT, A::INDIRECT_COMMAND_READ, L::GENERAL),
            Access::TransferRead => (S::COPY, A::TRANSFER_READ, L::TRANSFER_SRC_OPTIMAL),
            Access::TransferWrite => (
                S::COPY | S::CLEAR,
                A::TRANSFER_WRITE,
                L::TRANSFER_DST_OPTIMAL,
            ),
            Access::HostRead => (S::HOST, A::HOST_READ, L::GENERAL),
            Access::HostWrite => (S::HOST, A::HOST_WRITE, L::GENERAL),
        };
        AccessInfo {
            stage,
            access,
            layout,
        }
    }

    fn is_write(self) -> bool {
        matches!(
            self,
            Access::ComputeShaderWrite | Access::TransferWrite | Access::HostWrite
        )
    }
}

/// One dependency: everything `from` did to a resource happens before, and
/// is visible to, what `to` does.
#[derive(Clone, Copy)]
pub enum Barrier<'a> {
    Buffer {
        buffer: &'a Buffer,
        from: Access,
        to: Access,
    },
    Image {
        image: &'a StorageImage,
        from: Access,
        to: Access,
    },
    /// All memory, for host accesses and many buffers at once.
    Memory { from: Access, to: Access },
}

impl<'a> Barrier<'a> {
    pub fn buffer(buffer: &'a Buffer, from: Access, to: Access) -> Self {
        Barrier::Buffer { buffer, from, to }
    }

    pub fn image(image: &'a StorageImage, from: Access, to: Access) -> Self {
        Barrier::Image { image, from, to }
    }

    pub fn memory(from: Access, to: Access) -> Self {
        Barrier::Memory { from, to }
    }
}

/// Source masks of a barrier: only writes need to be made available; after a
/// read, an execution dependency is enough (write-after-read).
pub(crate) fn src_masks(from: Access) -> (vk::PipelineStageFlags2, vk::AccessFlags2) {
    let i = from.info();
    let access = if from.is_write() {
        i.access & write_bits()
    } else {
        vk::AccessFlags2::NONE
    };
    (i.stage, access)
}

fn write_bits() -> vk::AccessFlags2 {
    vk::AccessFlags2::SHADER_STORAGE_WRITE
        | vk::AccessFlags2::TRANSFER_WRITE
        | vk::AccessFlags2::HOST_WRITE
}

pub(crate) struct Lowered {
    pub memory: Vec<vk::MemoryBarrier2<'static>>,
    pub buffers: Vec<vk::BufferMemoryBarrier2<'static>>,
    pub images: Vec<vk::ImageMemoryBarrier2<'static>>,
}

pub(crate) fn lower(barriers: &[Barrier<'_>], queue_family: u32) -> Lowered {
    let mut out = Lowered {
        memory: Vec::new(),
        buffers: Vec::new(),
        images: Vec::new(),
    };
    for barrier in barriers {
        match *barrier {
            Barrier::Memory { from, to } => {
                let (src_stage, src_access) = src_masks(from);
                let dst = to.info();
                out.memory.push(
                    vk::MemoryBarrier2::default()
                        .src_stage_mask(src_stage)
                        .src_access_mask(src_access)
                        .dst_stage_mask(dst.stage)
                        .dst_access_mask(dst.access),
                );
            }
            Barrier::Buffer { buffer, from, to } => {
                let (src_stage, src_access) = src_masks(from);
                let dst = to.info();
                out.buffers.push(
                    vk::BufferMemoryBarrier2::default()
                        .src_stage_mask(src_stage)
                        .src_access_mask(src_access)
                        .dst_stage_mask(dst.stage)
                        .dst_access_mask(dst.access)
                        .src_queue_family_index(queue_family)
                        .dst_queue_family_index(queue_family)
                        .buffer(buffer.raw())
                        .offset(0)
                        .size(vk::WHOLE_SIZE),
                );
            }
            Barrier::Image { image, from, to } => {
                let (src_stage, src_access) = src_masks(from);
                let dst = to.info();
                out.images.push(
                    vk::ImageMemoryBarrier2::default()
                        .src_stage_mask(src_stage)
                        .src_access_mask(src_access)
                        .dst_stage_mask(dst.stage)
                        .dst_access_mask(dst.access)
                        .old_layout(from.info().layout)
                        .new_layout(dst.layout)
                        .src_queue_family_index(queue_family)
                        .dst_queue_family_index(queue_family)
                        .image(image.raw())
                        .subresource_range(StorageImage::subresource_range()),
                );
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    //! Each row of the table against the Khronos synchronization examples.
    use super::*;
    use vk::AccessFlags2 as A;
    use vk::PipelineStageFlags2 as S;

    #[test]
    fn compute_write_to_transfer_read() {
        // "Dispatch writes into a storage buffer; copy reads it":
        // src COMPUTE_SHADER/SHADER_STORAGE_WRITE, dst COPY/TRANSFER_READ.
        let (stage, access) = src_masks(Access::ComputeShaderWrite);
        assert_eq!(stage, S::COMPUTE_SHADER);
        assert_eq!(access, A::SHADER_STORAGE_WRITE);
        let dst = Access::TransferRead.info();
        assert_eq!((dst.stage, dst.access), (S::COPY, A::TRANSFER_READ));
        assert_eq!(dst.layout, vk::ImageLayout::TRANSFER_SRC_OPTIMAL);
    }

    #[test]
    fn transfer_write_to_compute_read() {
        let (stage, access) = src_masks(Access::TransferWrite);
        assert!(stage.contains(S::COPY));
        assert_eq!(access, A::TRANSFER_WRITE);
        let dst = Access::ComputeShaderRead.info();
        assert_eq!(
            (dst.stage, dst.access),
            (
                S::COMPUTE_SHADER,
                A::SHADER_STORAGE_READ | A::UNIFORM_READ | A::SHADER_SAMPLED_READ
            )
        );
    }

    #[test]
    fn compute_write_to_indirect_dispatch() {
        // "Dispatch writes into a storage buffer; dispatch indirect reads it":
        // dst DRAW_INDIRECT/INDIRECT_COMMAND_READ (the stage of every
        // indirect command, dispatches included).
        let dst = Access::IndirectCommandRead.info();
        assert_eq!(
            (dst.stage, dst.access),
            (S::DRAW_INDIRECT, A::INDIRECT_COMMAND_READ)
        );
    }

    #[test]
    fn transfer_write_to_host_read() {
        let (_, access) = src_masks(Access::TransferWrite);
        assert_eq!(access, A::TRANSFER_WRITE);
        let dst = Access::HostRead.info();
        assert_eq!((dst.stage, dst.access), (S::HOST, A::HOST_READ));
    }

    #[test]
    fn read_sources_need_only_execution_dependency() {
        for read in [
            Access::ComputeShaderRead,
            Access::IndirectCommandRead,
            Access::TransferRead,
            Access::HostRead,
            Access::Nothing,
        ] {
            assert_eq!(src_masks(read).1, A::NONE, "{read:?}");
        }
    }

    #[test]
    fn image_layouts() {
        assert_eq!(Access::Nothing.info().layout, vk::ImageLayout::UNDEFINED);
        assert_eq!(
            Access::ComputeShaderWrite.info().layout,
            vk::ImageLayout::GENERAL
        );
        assert_eq!(
            Access::TransferWrite.info().layout,
            vk::ImageLayout::TRANSFER_DST_OPTIMAL
        );
    }
}
