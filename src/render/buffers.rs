//! The buffers a frame is made of, grouped by the data they hold: the photon
//! map on its way through the CPU round trip (or the GPU sort), and the image
//! with its gather counts and their sums over progressive passes (and SPPM's
//! per-pixel statistics).

use super::settings::GATHER_COUNT_BYTES;
use crate::abi::{PixelStatistics, SplatSum, SplatTarget, SPLAT_WORDS};
use crate::error::Result;
use crate::gpu::{Buffer, BufferUsage, Context, MemoryKind, StorageImage, TexelFormat};
use std::sync::Arc;

/// Pass 1's counters: a photon's four fates, then the invocations the
/// device's loop limit cut short.
pub(super) const PHOTON_COUNTERS: usize = 5;
pub(super) const COUNTER_BYTES: u64 = PHOTON_COUNTERS as u64 * 4;

const STORAGE: BufferUsage = BufferUsage::STORAGE;
const SRC: BufferUsage = BufferUsage::TRANSFER_SRC;
const DST: BufferUsage = BufferUsage::TRANSFER_DST;

/// The photon map from pass 1 to pass 2.
pub(super) struct MapBuffers {
    /// Pass 1 writes here (device-local).
    pub photons: Buffer,
    pub photon_download: Buffer,
    pub photon_upload: Buffer,
    /// The sorted map pass 2 reads in sorted and grid modes (device-local).
    pub sorted_photons: Buffer,
    /// Grid gather: cell c holds sorted slots [starts[c], starts[c + 1]).
    pub cell_starts: Buffer,
    pub cell_upload: Buffer,
    pub counters: Buffer,
    pub counters_readback: Buffer,
}

impl MapBuffers {
    /// `map_bytes` of photons, as many of sorted ones (a stored photon is
    /// one entry in every gather) and a cell table of `table_bytes`.
    pub fn new(ctx: &Arc<Context>, map_bytes: u64, table_bytes: u64) -> Result<Self> {
        let sorted_bytes = map_bytes;
        let rgba32 = TexelFormat::Rgba32Uint;
        // Texel views: pass 2 reads the maps and the cell table as texels
        // (glsl/photon_gather.glsl).
        Ok(Self {
            photons: Buffer::with_texel_view(ctx, "photons", map_bytes, STORAGE | SRC, rgba32)?,
            photon_download: readback(ctx, "photon download", map_bytes)?,
            photon_upload: upload(ctx, "photon upload", sorted_bytes)?,
            // TRANSFER_SRC: `sorted_map` copies it out for inspection.
            sorted_photons: Buffer::with_texel_view(
                ctx,
                "sorted photons",
                sorted_bytes,
                STORAGE | SRC | DST,
                rgba32,
            )?,
            cell_starts: Buffer::with_texel_view(
                ctx,
                "cell starts",
                table_bytes,
                STORAGE | SRC | DST,
                TexelFormat::R32Uint,
            )?,
            cell_upload: upload(ctx, "cell starts upload", table_bytes)?,
            counters: device(ctx, "photon counters", COUNTER_BYTES, STORAGE | SRC | DST)?,
            counters_readback: readback(ctx, "photon counters readback", COUNTER_BYTES)?,
        })
    }
}

/// The image of a pass, its gather counts, and their sums over passes.
pub(super) struct ImageBuffers {
    pub image: StorageImage,
    pub image_readback: Buffer,
    pub gather_counts: Buffer,
    pub gather_counts_readback: Buffer,
    /// Progressive rendering: the sums over passes of the image and of the
    /// gather counts (device-local).
    pub radiance_sum: Buffer,
    pub count_sum: Buffer,
    /// SPPM: each pixel's statistics across passes (`PixelStatistics`),
    /// and their readback; a placeholder record each otherwise.
    pub pixel_stats: Buffer,
    pub pixel_stats_readback: Buffer,
    /// SPPM: the largest pixel radius after a pass (its float's bits, a
    /// maximum taken by glsl/accumulate.comp), and its readback.
    pub largest_radius: Buffer,
    pub largest_radius_readback: Buffer,
    /// Light tracing (`Splat::Direct`): each pixel's target this pass
    /// (`SplatTarget`), the pass's fixed-point sums (`SPLAT_WORDS` a pixel),
    /// the sums over passes (`SplatSum`) and their readback; a placeholder
    /// record each otherwise.
    pub splat_targets: Buffer,
    pub splat_pass: Buffer,
    pub splat_sums: Buffer,
    pub splat_sums_readback: Buffer,
    /// The viewer's light-tracing weights (glsl/splat_weights.comp).
    pub splat_weights: Buffer,
}

impl ImageBuffers {
    pub fn new(
        ctx: &Arc<Context>,
        width: u32,
        height: u32,
        per_pixel: bool,
        splat: bool,
    ) -> Result<Self> {
        let image = StorageImage::new(ctx, "radiance", width, height)?;
        let image_bytes = image.byte_size();
        let count_bytes = width as u64 * height as u64 * GATHER_COUNT_BYTES;
        let stats_records = if per_pixel {
            width as u64 * height as u64
        } else {
            1
        };
        let stats_bytes = stats_records * std::mem::size_of::<PixelStatistics>() as u64;
        let splat_records = if splat {
            width as u64 * height as u64
        } else {
            1
        };
        let splat_sum_bytes = splat_records * std::mem::size_of::<SplatSum>() as u64;
        Ok(Self {
            // TRANSFER_DST: a film's sums are put back (`Renderer::resume`).
            pixel_stats: device(ctx, "pixel statistics", stats_bytes, STORAGE | SRC | DST)?,
            pixel_stats_readback: readback(ctx, "pixel statistics readback", stats_bytes)?,
            image_readback: readback(ctx, "radiance readback", image_bytes)?,
            image,
            // Texel views here and below: glsl/accumulate.comp reads the
            // pass's counts and reads and writes the sums over passes as
            // texels.
            gather_counts: device_texels(ctx, "gather counts", count_bytes, STORAGE | SRC | DST)?,
            gather_counts_readback: readback(ctx, "gather counts readback", count_bytes)?,
            radiance_sum: device_texels(ctx, "radiance sum", image_bytes, STORAGE | SRC | DST)?,
            count_sum: device_texels(ctx, "gather count sum", count_bytes, STORAGE | SRC | DST)?,
            largest_radius: device(ctx, "largest radius", 4, STORAGE | SRC | DST)?,
            largest_radius_readback: readback(ctx, "largest radius readback", 4)?,
            // A texel view: glsl/splat.comp and accumulate.comp read the
            // targets as texels.
            // TRANSFER_SRC here and below: tests copy them out.
            splat_targets: device_texels(
                ctx,
                "splat targets",
                splat_records * std::mem::size_of::<SplatTarget>() as u64,
                STORAGE | SRC,
            )?,
            // A texel view: glsl/accumulate.comp reads the pass's sums as texels.
            splat_pass: device_texels(
                ctx,
                "splat pass sums",
                splat_records * SPLAT_WORDS as u64 * 4,
                STORAGE | SRC | DST,
            )?,
            splat_sums: device_texels(ctx, "splat sums", splat_sum_bytes, STORAGE | SRC | DST)?,
            splat_sums_readback: readback(ctx, "splat sums readback", splat_sum_bytes)?,
            splat_weights: device(ctx, "splat weights", splat_records * 8, STORAGE)?,
        })
    }
}

fn device(ctx: &Arc<Context>, name: &str, bytes: u64, usage: BufferUsage) -> Result<Buffer> {
    Ok(Buffer::new(
        ctx,
        name,
        bytes,
        usage,
        MemoryKind::DeviceLocal,
    )?)
}

/// A device-local buffer of per-pixel records with a texel view of whole
/// vectors (`Buffer::with_texel_view`).
fn device_texels(ctx: &Arc<Context>, name: &str, bytes: u64, usage: BufferUsage) -> Result<Buffer> {
    Ok(Buffer::with_texel_view(
        ctx,
        name,
        bytes,
        usage,
        TexelFormat::Rgba32Uint,
    )?)
}

fn readback(ctx: &Arc<Context>, name: &str, bytes: u64) -> Result<Buffer> {
    Ok(Buffer::new(ctx, name, bytes, DST, MemoryKind::Readback)?)
}

fn upload(ctx: &Arc<Context>, name: &str, bytes: u64) -> Result<Buffer> {
    Ok(Buffer::new(ctx, name, bytes, SRC, MemoryKind::Upload)?)
}
