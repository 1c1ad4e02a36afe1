//! Recording into the context's command buffer, submitting it and waiting on
//! its fence.

use super::conv::{descriptor_type, BindingKind};
use super::sync::{lower, Barrier};
use super::{
    vk_check, Binding, Buffer, ComputePipeline, Context, GpuError, StorageImage, TimestampQueries,
};
use ash::vk;

/// A command buffer being recorded. Only `Context::submit_and_wait` makes one.
pub struct Recorder<'a> {
    pub(super) ctx: &'a Context,
    pub(super) cmd: vk::CommandBuffer,
}

impl Context {
    /// Records `record` into the context's command buffer, submits it and
    /// waits on its fence (both made once with the device and reset here,
    /// under a lock, so submissions never allocate). One call is one
    /// submission: the method's CPU sort sits between two of them, so a
    /// frame is (at least) two.
    pub fn submit_and_wait<R>(
        &self,
        record: impl FnOnce(&mut Recorder<'_>) -> Result<R, GpuError>,
    ) -> Result<R, GpuError> {
        self.submit_with_semaphores_and_wait(&[], &[], record)
    }

    /// `submit_and_wait` with the submission waiting on `waits` and
    /// signalling `signals` (presentation's acquire and present semaphores).
    pub(super) fn submit_with_semaphores_and_wait<R>(
        &self,
        waits: &[vk::SemaphoreSubmitInfo<'_>],
        signals: &[vk::SemaphoreSubmitInfo<'_>],
        record: impl FnOnce(&mut Recorder<'_>) -> Result<R, GpuError>,
    ) -> Result<R, GpuError> {
        let device = &self.device;
        let submission = self.submission();
        let cmd = submission.cmd;
        // SAFETY: the lock is held and the last submission was waited for,
        // so the pool's one buffer is not pending.
        vk_check("vkResetCommandPool", unsafe {
            device.reset_command_pool(submission.pool, vk::CommandPoolResetFlags::empty())
        })?;
        // SAFETY: the pool was just reset, so `cmd` is in the initial state.
        vk_check("vkBeginCommandBuffer", unsafe {
            device.begin_command_buffer(
                cmd,
                &vk::CommandBufferBeginInfo::default()
                    .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT),
            )
        })?;
        let mut recorder = Recorder { ctx: self, cmd };
        let result = record(&mut recorder);
        // SAFETY: `cmd` is recording (begun above).
        let ended = vk_check("vkEndCommandBuffer", unsafe {
            device.end_command_buffer(cmd)
        });
        let result = result?;
        ended?;
        // SAFETY: the fence is not in use by a pending submission.
        vk_check("vkResetFences", unsafe {
            device.reset_fences(&[submission.fence])
        })?;
        let cmd_infos = [vk::CommandBufferSubmitInfo::default().command_buffer(cmd)];
        let submit = [vk::SubmitInfo2::default()
            .wait_semaphore_infos(waits)
            .command_buffer_infos(&cmd_infos)
            .signal_semaphore_infos(signals)];
        // SAFETY: `cmd` is executable and only this thread submits it.
        vk_check("vkQueueSubmit2", unsafe {
            device.queue_submit2(self.queue, &submit, submission.fence)
        })?;
        // SAFETY: the fence was just submitted with the work.
        vk_check("vkWaitForFences", unsafe {
            device.wait_for_fences(&[submission.fence], true, u64::MAX)
        })?;
        drop(submission);
        Ok(result)
    }
}

impl Recorder<'_> {
    pub fn barrier(&mut self, barriers: &[Barrier<'_>]) {
        let lowered = lower(barriers, self.ctx.queue_family());
        let info = vk::DependencyInfo::default()
            .memory_barriers(&lowered.memory)
            .buffer_memory_barriers(&lowered.buffers)
            .image_memory_barriers(&lowered.images);
        // SAFETY: `self.cmd` is recording (a Recorder exists only inside submit_and_wait), and what it records is borrowed for the recording.
        unsafe { self.ctx.device.cmd_pipeline_barrier2(self.cmd, &info) };
    }

    /// Binds `pipeline`, pushes its descriptors and push constants.
    /// `bindings` pairs each resource with the name its shader declares it
    /// by (the names the pipeline was made with, in any order). A name the
    /// pipeline does not have, one left out, or a resource of the wrong kind
    /// is a bug in the caller: it panics, naming the shader and the binding.
    pub fn bind(
        &mut self,
        pipeline: &ComputePipeline,
        named: &[(&str, Binding<'_>)],
        push_constants: &[u8],
    ) {
        let bindings = resolve_bindings(pipeline, named);
        assert_eq!(
            push_constants.len() as u32,
            pipeline.push_constant_bytes(),
            "{}: push constant size",
            pipeline.name()
        );
        let device = &self.ctx.device;
        // SAFETY: `self.cmd` is recording (a Recorder exists only inside submit_and_wait), and what it records is borrowed for the recording.
        unsafe {
            device.cmd_bind_pipeline(self.cmd, vk::PipelineBindPoint::COMPUTE, pipeline.raw());
        }
        self.push_descriptors(pipeline, &bindings);
        // SAFETY: `self.cmd` is recording (a Recorder exists only inside submit_and_wait), and what it records is borrowed for the recording.
        unsafe {
            if !push_constants.is_empty() {
                device.cmd_push_constants(
                    self.cmd,
                    pipeline.layout(),
                    vk::ShaderStageFlags::COMPUTE,
                    0,
                    push_constants,
                );
            }
        }
    }

    /// The descriptors of `bindings` (in the pipeline's slot order), pushed.
    fn push_descriptors(&mut self, pipeline: &ComputePipeline, bindings: &[Binding<'_>]) {
        let slots = pipeline.bindings();
        let buffer_infos: Vec<[vk::DescriptorBufferInfo; 1]> = bindings
            .iter()
            .map(|b| match b {
                Binding::Buffer(buffer) => [vk::DescriptorBufferInfo {
                    buffer: buffer.raw(),
                    offset: 0,
                    range: vk::WHOLE_SIZE,
                }],
                Binding::Image(_) | Binding::Texels(_) => [vk::DescriptorBufferInfo::default()],
            })
            .collect();
        let texel_views: Vec<[vk::BufferView; 1]> = bindings
            .iter()
            .map(|b| match b {
                Binding::Texels(buffer) => [buffer
                    .texel_view()
                    .unwrap_or_else(|| panic!("{} has no texel view", buffer.name()))],
                _ => [vk::BufferView::null()],
            })
            .collect();
        let image_infos: Vec<[vk::DescriptorImageInfo; 1]> = bindings
            .iter()
            .map(|b| match b {
                Binding::Image(image) => [vk::DescriptorImageInfo {
                    sampler: vk::Sampler::null(),
                    image_view: image.view(),
                    image_layout: vk::ImageLayout::GENERAL,
                }],
                Binding::Buffer(_) | Binding::Texels(_) => [vk::DescriptorImageInfo::default()],
            })
            .collect();
        let writes: Vec<vk::WriteDescriptorSet<'_>> = bindings
            .iter()
            .zip(slots)
            .enumerate()
            .map(|(i, (binding, slot))| {
                let write = vk::WriteDescriptorSet::default()
                    .dst_binding(slot.binding)
                    .descriptor_type(descriptor_type(slot.kind));
                match binding {
                    Binding::Buffer(_) => write.buffer_info(&buffer_infos[i]),
                    Binding::Image(_) => write.image_info(&image_infos[i]),
                    Binding::Texels(_) => write.texel_buffer_view(&texel_views[i]),
                }
            })
            .collect();
        // SAFETY: `self.cmd` is recording (a Recorder exists only inside submit_and_wait), and what it records is borrowed for the recording.
        unsafe {
            self.ctx.push_descriptor.cmd_push_descriptor_set(
                self.cmd,
                vk::PipelineBindPoint::COMPUTE,
                pipeline.layout(),
                0,
                &writes,
            );
        }
    }

    pub fn dispatch(&mut self, groups_x: u32, groups_y: u32, groups_z: u32) {
        // SAFETY: `self.cmd` is recording (a Recorder exists only inside submit_and_wait), and what it records is borrowed for the recording.
        unsafe {
            self.ctx
                .device
                .cmd_dispatch(self.cmd, groups_x, groups_y, groups_z)
        };
    }

    /// A dispatch whose workgroup counts (three u32) the device reads from
    /// `args` at `offset` when it runs.
    pub fn dispatch_indirect(&mut self, args: &Buffer, offset: u64) {
        assert!(
            offset + 12 <= args.size(),
            "indirect arguments out of range"
        );
        // SAFETY: `self.cmd` is recording (a Recorder exists only inside submit_and_wait), and what it records is borrowed for the recording.
        unsafe {
            self.ctx
                .device
                .cmd_dispatch_indirect(self.cmd, args.raw(), offset)
        };
    }

    /// Copies the first `bytes` of `src` to the start of `dst`.
    pub fn copy_buffer(&mut self, src: &Buffer, dst: &Buffer, bytes: u64) {
        assert!(
            bytes <= src.size() && bytes <= dst.size(),
            "copy of {bytes} bytes out of range"
        );
        if bytes == 0 {
            return;
        }
        let region = [vk::BufferCopy {
            src_offset: 0,
            dst_offset: 0,
            size: bytes,
        }];
        // SAFETY: `self.cmd` is recording (a Recorder exists only inside submit_and_wait), and what it records is borrowed for the recording.
        unsafe {
            self.ctx
                .device
                .cmd_copy_buffer(self.cmd, src.raw(), dst.raw(), &region)
        };
    }

    /// Copies `bytes` from `src` at `src_offset` to `dst` at `dst_offset`.
    pub fn copy_buffer_region(
        &mut self,
        src: &Buffer,
        src_offset: u64,
        dst: &Buffer,
        dst_offset: u64,
        bytes: u64,
    ) {
        assert!(
            src_offset + bytes <= src.size() && dst_offset + bytes <= dst.size(),
            "copy of {bytes} bytes out of range"
        );
        if bytes == 0 {
            return;
        }
        let region = [vk::BufferCopy {
            src_offset,
            dst_offset,
            size: bytes,
        }];
        // SAFETY: `self.cmd` is recording (a Recorder exists only inside submit_and_wait), and what it records is borrowed for the recording.
        unsafe {
            self.ctx
                .device
                .cmd_copy_buffer(self.cmd, src.raw(), dst.raw(), &region)
        };
    }

    /// Copies the first `bytes` of `src` to the start of `dst` as `chunks`
    /// separate copy commands of (nearly) equal size, the way a streaming
    /// uploader would.
    pub fn copy_buffer_chunked(&mut self, src: &Buffer, dst: &Buffer, bytes: u64, chunks: u64) {
        assert!(
            bytes <= src.size() && bytes <= dst.size(),
            "copy of {bytes} bytes out of range"
        );
        let chunks = chunks.clamp(1, bytes.max(1));
        let step = bytes.div_ceil(chunks);
        let mut offset = 0;
        while offset < bytes {
            let size = step.min(bytes - offset);
            let region = [vk::BufferCopy {
                src_offset: offset,
                dst_offset: offset,
                size,
            }];
            // SAFETY: `self.cmd` is recording (a Recorder exists only inside submit_and_wait), and what it records is borrowed for the recording.
            unsafe {
                self.ctx
                    .device
                    .cmd_copy_buffer(self.cmd, src.raw(), dst.raw(), &region)
            };
            offset += size;
        }
    }

    /// Writes `words` at the start of `buffer` from the command buffer itself
    /// (a transfer write; small data only).
    pub fn update_buffer(&mut self, buffer: &Buffer, words: &[u32]) {
        let bytes: &[u8] = bytemuck::cast_slice(words);
        assert!(
            !bytes.is_empty() && bytes.len() <= 65536 && bytes.len() as u64 <= buffer.size(),
            "update of {} bytes out of range",
            bytes.len()
        );
        // SAFETY: `self.cmd` is recording (a Recorder exists only inside submit_and_wait), and what it records is borrowed for the recording.
        unsafe {
            self.ctx
                .device
                .cmd_update_buffer(self.cmd, buffer.raw(), 0, bytes)
        };
    }

    /// Fills a whole buffer with a repeated u32.
    pub fn fill_buffer(&mut self, buffer: &Buffer, value: u32) {
        let size = buffer.size() & !3;
        // SAFETY: `self.cmd` is recording (a Recorder exists only inside submit_and_wait), and what it records is borrowed for the recording.
        unsafe {
            self.ctx
                .device
                .cmd_fill_buffer(self.cmd, buffer.raw(), 0, size, value)
        };
    }

    /// Copies the image (in TRANSFER_SRC_OPTIMAL) tightly into `dst`.
    pub fn copy_image_to_buffer(&mut self, image: &StorageImage, dst: &Buffer) {
        assert!(
            image.byte_size() <= dst.size(),
            "image does not fit the buffer"
        );
        let region = [vk::BufferImageCopy {
            buffer_offset: 0,
            buffer_row_length: 0,
            buffer_image_height: 0,
            image_subresource: vk::ImageSubresourceLayers {
                aspect_mask: vk::ImageAspectFlags::COLOR,
                mip_level: 0,
                base_array_layer: 0,
                layer_count: 1,
            },
            image_offset: vk::Offset3D::default(),
            image_extent: vk::Extent3D {
                width: image.width(),
                height: image.height(),
                depth: 1,
            },
        }];
        // SAFETY: `self.cmd` is recording (a Recorder exists only inside submit_and_wait), and what it records is borrowed for the recording.
        unsafe {
            self.ctx.device.cmd_copy_image_to_buffer(
                self.cmd,
                image.raw(),
                vk::ImageLayout::TRANSFER_SRC_OPTIMAL,
                dst.raw(),
                &region,
            )
        };
    }

    /// Resets every query of `queries`; do this before writing any of them.
    pub fn reset_queries(&mut self, queries: &TimestampQueries) {
        // SAFETY: `self.cmd` is recording (a Recorder exists only inside submit_and_wait), and what it records is borrowed for the recording.
        unsafe {
            self.ctx
                .device
                .cmd_reset_query_pool(self.cmd, queries.raw(), 0, queries.capacity())
        };
    }

    /// Writes timestamp `index` once all earlier commands have finished
    /// (ALL_COMMANDS: the stamp closes whatever came before it).
    pub fn timestamp(&mut self, queries: &TimestampQueries, index: u32) {
        assert!(index < queries.capacity(), "timestamp index out of range");
        // SAFETY: `self.cmd` is recording (a Recorder exists only inside submit_and_wait), and what it records is borrowed for the recording.
        unsafe {
            self.ctx.device.cmd_write_timestamp2(
                self.cmd,
                vk::PipelineStageFlags2::ALL_COMMANDS,
                queries.raw(),
                index,
            )
        };
    }
}

/// `named` in the order of `pipeline`'s slots, each checked to be a slot of
/// the pipeline and of the slot's kind, and every slot given once. The bind
/// list is the only place the host names a shader's resources; a name that
/// disagrees with the shader is a bug in the caller, so it panics, naming
/// the shader, the binding and what the shader has.
fn resolve_bindings<'a>(
    pipeline: &ComputePipeline,
    named: &[(&str, Binding<'a>)],
) -> Vec<Binding<'a>> {
    let slots = pipeline.bindings();
    for (i, (name, _)) in named.iter().enumerate() {
        assert!(
            slots.iter().any(|s| s.name == *name),
            "shader {}: binding `{name}`: the shader declares no such binding; it has {}",
            pipeline.name(),
            slots
                .iter()
                .map(|s| s.name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        );
        assert!(
            named[..i].iter().all(|(n, _)| n != name),
            "shader {}: binding `{name}` named twice",
            pipeline.name()
        );
    }
    let bindings: Vec<Binding<'a>> = slots
        .iter()
        .map(|slot| {
            let (_, binding) = named
                .iter()
                .find(|(name, _)| *name == slot.name)
                .unwrap_or_else(|| {
                    panic!(
                        "shader {}: binding `{}` ({:?}, binding {}) is not bound",
                        pipeline.name(),
                        slot.name,
                        slot.kind,
                        slot.binding
                    )
                });
            let fits = matches!(
                (binding, slot.kind),
                (
                    Binding::Buffer(_),
                    BindingKind::UniformBuffer | BindingKind::StorageBuffer
                ) | (
                    Binding::Texels(_),
                    BindingKind::UniformTexelBuffer | BindingKind::StorageTexelBuffer
                ) | (Binding::Image(_), BindingKind::StorageImage)
            );
            assert!(
                fits,
                "{}: `{}` is a {:?}, not what was bound",
                pipeline.name(),
                slot.name,
                slot.kind
            );
            *binding
        })
        .collect();
    bindings
}
