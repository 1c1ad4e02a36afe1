//! The Vulkan layer on its own: buffers, staging, barriers, images, and a
//! harness that demonstrably catches a missing barrier.

mod common;

use caustics::gpu::{
    Access, Barrier, Binding, Buffer, BufferUsage, ComputePipeline, Context, MemoryKind,
    StorageImage, TimestampQueries,
};
use caustics::shaders;
use common::{run_validated, validated};
use std::sync::Arc;

const COUNT: u32 = 10_000;
const MULTIPLIER: u32 = 7;

/// Dispatches the fill kernel into a device-local SSBO and copies it into a
/// readback buffer, with or without the barrier between the two.
fn fill_and_download(ctx: &Arc<Context>, with_barrier: bool) -> Vec<u32> {
    let bytes = COUNT as u64 * 4;
    let pipeline = ComputePipeline::new(ctx, "test_fill", shaders::TEST_FILL, &[]).unwrap();
    let device_buffer = Buffer::new(
        ctx,
        "values",
        bytes,
        BufferUsage::STORAGE | BufferUsage::TRANSFER_SRC,
        MemoryKind::DeviceLocal,
    )
    .unwrap();
    let staging = Buffer::new(
        ctx,
        "values staging",
        bytes,
        BufferUsage::TRANSFER_DST,
        MemoryKind::Readback,
    )
    .unwrap();
    let queries = TimestampQueries::new(ctx, 2).unwrap();
    ctx.submit_and_wait(|rec| {
        rec.reset_queries(&queries);
        rec.timestamp(&queries, 0);
        let push: [u32; 2] = [COUNT, MULTIPLIER];
        rec.bind(
            &pipeline,
            &[("Values", Binding::Buffer(&device_buffer))],
            bytemuck::bytes_of(&push),
        );
        rec.dispatch(COUNT.div_ceil(64), 1, 1);
        if with_barrier {
            rec.barrier(&[Barrier::buffer(
                &device_buffer,
                Access::ComputeShaderWrite,
                Access::TransferRead,
            )]);
        }
        rec.copy_buffer(&device_buffer, &staging, bytes);
        rec.barrier(&[Barrier::memory(Access::TransferWrite, Access::HostRead)]);
        rec.timestamp(&queries, 1);
        Ok(())
    })
    .unwrap();
    let ticks = queries.read_ticks(2).unwrap();
    // Both stamps were written and a dispatch and a copy lie between them:
    // a later tick, and a time that is not absurd.
    assert!(ticks[1] > ticks[0], "{ticks:?}");
    let ms = queries.elapsed_ms(ticks[0], ticks[1]);
    assert!(ms > 0.0 && ms < 10_000.0, "{ms} ms");
    staging.read_vec::<u32>().unwrap()
}

#[test]
fn compute_writes_ssbo_and_staging_reads_it_back() {
    let values = validated(|ctx| fill_and_download(ctx, true));
    assert_eq!(values.len(), COUNT as usize);
    for (i, v) in values.iter().enumerate() {
        assert_eq!(*v, i as u32 * MULTIPLIER + 1, "value {i}");
    }
}

#[test]
fn harness_catches_a_missing_barrier() {
    // A check that cannot fail is not a check: without the compute-write →
    // transfer-read barrier, synchronization validation must report a hazard.
    let (_, messages) = run_validated(|ctx| fill_and_download(ctx, false));
    assert!(
        messages
            .iter()
            .any(|m| m.id.contains("SYNC-HAZARD-READ-AFTER-WRITE")
                || m.text.contains("SYNC-HAZARD-READ-AFTER-WRITE")),
        "expected a SYNC-HAZARD-READ-AFTER-WRITE, got: {messages:#?}"
    );
}

#[test]
fn harness_catches_a_leak_at_device_destruction() {
    // A raw handle nobody destroys is reported when the device goes away.
    let (_, messages) = run_validated(|ctx| {
        let buffer = Buffer::new(
            ctx,
            "leaked",
            256,
            BufferUsage::STORAGE,
            MemoryKind::DeviceLocal,
        )
        .unwrap();
        caustics::gpu::leak_for_test(buffer);
    });
    assert!(
        messages
            .iter()
            .any(|m| m.text.contains("VkBuffer") || m.id.contains("vkDestroyDevice")),
        "expected a leak report, got: {messages:#?}"
    );
}

#[test]
fn upload_staging_round_trip() {
    let data: Vec<u32> = (0..4096u32)
        .map(|i| i.wrapping_mul(2_654_435_761))
        .collect();
    let bytes = data.len() as u64 * 4;
    let back = validated(|ctx| {
        let mut upload = Buffer::new(
            ctx,
            "upload",
            bytes,
            BufferUsage::TRANSFER_SRC,
            MemoryKind::Upload,
        )
        .unwrap();
        let device_buffer = Buffer::new(
            ctx,
            "device",
            bytes,
            BufferUsage::STORAGE | BufferUsage::TRANSFER_SRC | BufferUsage::TRANSFER_DST,
            MemoryKind::DeviceLocal,
        )
        .unwrap();
        let readback = Buffer::new(
            ctx,
            "readback",
            bytes,
            BufferUsage::TRANSFER_DST,
            MemoryKind::Readback,
        )
        .unwrap();
        upload.write(&data).unwrap();
        ctx.submit_and_wait(|rec| {
            rec.copy_buffer(&upload, &device_buffer, bytes);
            rec.barrier(&[Barrier::buffer(
                &device_buffer,
                Access::TransferWrite,
                Access::TransferRead,
            )]);
            rec.copy_buffer(&device_buffer, &readback, bytes);
            rec.barrier(&[Barrier::memory(Access::TransferWrite, Access::HostRead)]);
            Ok(())
        })
        .unwrap();
        readback.read_vec::<u32>().unwrap()
    });
    assert_eq!(back, data);
}

#[test]
fn storage_image_is_written_transitioned_and_read_back() {
    let (width, height) = (37u32, 21u32);
    let texels = validated(|ctx| {
        let pipeline = ComputePipeline::new(ctx, "test_image", shaders::TEST_IMAGE, &[]).unwrap();
        let image = StorageImage::new(ctx, "target", width, height).unwrap();
        let readback = Buffer::new(
            ctx,
            "image readback",
            image.byte_size(),
            BufferUsage::TRANSFER_DST,
            MemoryKind::Readback,
        )
        .unwrap();
        ctx.submit_and_wait(|rec| {
            rec.barrier(&[Barrier::image(
                &image,
                Access::Nothing,
                Access::ComputeShaderWrite,
            )]);
            rec.bind(&pipeline, &[("target", Binding::Image(&image))], &[]);
            rec.dispatch(width.div_ceil(8), height.div_ceil(8), 1);
            rec.barrier(&[Barrier::image(
                &image,
                Access::ComputeShaderWrite,
                Access::TransferRead,
            )]);
            rec.copy_image_to_buffer(&image, &readback);
            rec.barrier(&[Barrier::memory(Access::TransferWrite, Access::HostRead)]);
            Ok(())
        })
        .unwrap();
        readback.read_vec::<[f32; 4]>().unwrap()
    });
    assert_eq!(texels.len(), (width * height) as usize);
    for y in 0..height {
        for x in 0..width {
            let t = texels[(y * width + x) as usize];
            assert_eq!(
                t,
                [x as f32, y as f32, (x + 2 * y) as f32, 1.0],
                "texel ({x}, {y})"
            );
        }
    }
}

#[test]
fn device_list_reports_limits() {
    let devices = Context::list_devices().expect("a Vulkan loader and device");
    assert!(!devices.is_empty());
    for d in &devices {
        assert!(
            d.max_storage_buffer_range > 0 && !d.memory_types.is_empty(),
            "{d:?}"
        );
    }
}
