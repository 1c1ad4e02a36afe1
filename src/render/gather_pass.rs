//! Pass 2, in one of two forms that give the same image bit for bit:
//!
//! `Pass2::Fused`, one kernel: each invocation walks its pixel's camera path,
//! shades the diffuse hits it collected, and writes the pixel. The faster on
//! lavapipe (no queue to write and read back).
//!
//! `Pass2::Staged`, a wavefront of four stages, a band of image rows at a
//! time:
//!
//! 1. `gather_walk`: Whitted tracing of the camera paths; the sky each path
//!    sees, and each diffuse hit it ends in queued (one subgroup's hits take
//!    one run of the queue);
//! 2. `gather_direct`: shadow rays from every queued hit;
//! 3. `gather_photons`: the photon estimate at every queued hit (the ε-gather
//!    proper: full scan, sorted range or grid cells), and with the direct
//!    light what the hit sends along its path;
//! 4. `gather_resolve`: each pixel's sum over its hits, in the walk's order,
//!    into the image and the gather counts.
//!
//! Stages 2 and 3 run one hit per invocation over the queue's length, by an
//! indirect dispatch whose workgroup count the walk wrote: every invocation
//! shades, none waits on a neighbour with more hits or none, the layout a
//! wide GPU wants. It also times each stage, the ε-gather apart from the
//! tracing that every gather mode shares. On lavapipe it costs about a tenth
//! more than the fused kernel (the queue's traffic and the resolve).

use crate::abi::{
    DirectResult, GatherConstants, GatherParams, GatherResult, HitQueue, PixelPath, ShadingPoint,
};

/// A band's hit queue before its walk: empty, and a dispatch of no
/// workgroups.
const EMPTY_QUEUE: HitQueue = HitQueue {
    groups_x: 0,
    groups_y: 1,
    groups_z: 1,
    count: 0,
};
use super::stages::stage;
use super::{Pass2, WORKGROUP_SIDE};
use crate::error::{Error, Result};
use crate::gpu::{
    Access, Barrier, Binding, Buffer, BufferUsage, ComputePipeline, Context, GpuError, MemoryKind,
    Recorder, StageMillis, StorageImage, TexelFormat, Timeline,
};
use crate::shaders;
use std::mem::size_of;
use std::sync::Arc;
use std::thread::JoinHandle;

/// The most bytes one of the queue's buffers takes: bands are as tall as fits.
const QUEUE_BUDGET_BYTES: u64 = 64 << 20;

/// Timestamps a band writes: one after each stage.
const STAMPS_PER_BAND: u32 = 4;

/// GPU time of each stage over the frame's bands, ms.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StageTimes {
    pub walk: f64,
    pub direct: f64,
    pub photons: f64,
    pub resolve: f64,
}

/// What pass 2 reads and writes besides its own queue.
pub struct GatherTargets<'a> {
    pub scene: &'a Buffer,
    /// The photon map: unsorted (naive) or sorted; both, and the cell
    /// table, with texel views (`Buffer::with_texel_view`).
    pub map: &'a Buffer,
    pub cell_starts: &'a Buffer,
    pub image: &'a StorageImage,
    /// The simulated water's current grid (a placeholder without one).
    pub water_grid: &'a Buffer,
    pub assets: &'a Buffer,
    pub gather_counts: &'a Buffer,
    /// SPPM's per-pixel statistics (`PixelStatistics`).
    pub pixel_stats: &'a Buffer,
    /// Light tracing's per-pixel targets (`SplatTarget`).
    pub splat_targets: &'a Buffer,
}

pub struct GatherPass {
    kernels: Kernels,
    width: u32,
    height: u32,
}

enum Kernels {
    Fused(Compiling),
    Staged(Box<Stages>),
}

/// The fused kernel's pipeline, made on a thread of its own: lavapipe
/// takes a few hundred ms to compile it, time the first photon pass and
/// sort can use. `GatherPass::ready` waits for it; so does the drop, so
/// that the pipeline is gone before its device.
struct Compiling {
    name: &'static str,
    /// The thread making it, until `ready` has waited for it.
    thread: Option<JoinHandle<std::result::Result<ComputePipeline, GpuError>>>,
    made: Option<ComputePipeline>,
}

impl Compiling {
    fn start(
        ctx: &Arc<Context>,
        name: &'static str,
        spirv: &'static [u8],
        words: &[u32],
    ) -> std::result::Result<Self, GpuError> {
        let (owned_ctx, owned_words) = (ctx.clone(), words.to_vec());
        let thread = std::thread::Builder::new()
            .name(format!("{name} pipeline"))
            .spawn(move || ComputePipeline::new(&owned_ctx, name, spirv, &owned_words));
        Ok(match thread {
            Ok(thread) => Self {
                name,
                thread: Some(thread),
                made: None,
            },
            // No thread to be had: made here.
            Err(_) => Self {
                name,
                thread: None,
                made: Some(ComputePipeline::new(ctx, name, spirv, words)?),
            },
        })
    }

    /// Waits for the pipeline (the first time); its error, once, if it
    /// could not be made.
    fn ready(&mut self) -> std::result::Result<(), GpuError> {
        if let Some(thread) = self.thread.take() {
            let made = thread
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
            self.made = Some(made?);
        }
        self.made
            .as_ref()
            .map(|_| ())
            .ok_or(GpuError::Unmade(self.name))
    }

    /// The pipeline `ready` waited for.
    fn made(&self) -> &ComputePipeline {
        self.made.as_ref().expect("GatherPass::ready before record")
    }
}

impl Drop for Compiling {
    fn drop(&mut self) {
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

struct Stages {
    walk: ComputePipeline,
    /// None when the direct light is in the photon map.
    direct: Option<ComputePipeline>,
    photons: ComputePipeline,
    resolve: ComputePipeline,
    pixel_paths: Buffer,
    hits: Buffer,
    direct_results: Buffer,
    gather_results: Buffer,
    queue: Buffer,
    band_rows: u32,
}

/// Builds one of pass 2's pipelines from its name, SPIR-V and bindings.
type PipelineMaker<'a> = dyn Fn(&str, &[u8]) -> Result<ComputePipeline> + 'a;

impl GatherPass {
    pub fn new(
        ctx: &Arc<Context>,
        form: Pass2,
        (width, height): (u32, u32),
        constants: &GatherConstants,
        storage_limit: u64,
    ) -> Result<Self> {
        let words = constants.words();
        let pipeline = |name: &str, spirv: &[u8]| -> Result<ComputePipeline> {
            Ok(ComputePipeline::new(ctx, name, spirv, words)?)
        };
        let kernels = match form {
            Pass2::Fused => Kernels::Fused(Compiling::start(
                ctx,
                "gather_fused",
                shaders::GATHER_FUSED,
                words,
            )?),
            Pass2::Staged => Kernels::Staged(Box::new(Stages::new(
                ctx,
                &pipeline,
                (width, height),
                constants,
                storage_limit,
            )?)),
        };
        Ok(Self {
            kernels,
            width,
            height,
        })
    }

    /// Waits until every pipeline is made; an error if one could not be.
    pub fn ready(&mut self) -> Result<()> {
        match &mut self.kernels {
            Kernels::Fused(kernel) => kernel.ready().map_err(Error::Gpu),
            Kernels::Staged(_) => Ok(()),
        }
    }

    /// Bands of rows the staged pass takes the image in (the fused: one).
    pub fn band_count(&self) -> u32 {
        match &self.kernels {
            Kernels::Fused(_) => 1,
            Kernels::Staged(stages) => stages.band_count(self.height),
        }
    }

    /// Stages `record` stamps.
    pub fn timestamp_count(&self) -> u32 {
        match &self.kernels {
            Kernels::Fused(_) => 1,
            Kernels::Staged(_) => self.band_count() * STAMPS_PER_BAND,
        }
    }

    /// The pass: the image must be in the compute-write state; `timeline`
    /// stamps the end of each stage (`stage::GATHER` fused; each stage of
    /// each band, staged).
    pub fn record(
        &self,
        rec: &mut Recorder<'_>,
        targets: &GatherTargets<'_>,
        params: &GatherParams,
        timeline: &mut Timeline<'_>,
    ) {
        match &self.kernels {
            Kernels::Fused(kernel) => {
                let kernel = kernel.made();
                rec.bind(
                    kernel,
                    &[
                        ("SceneBuffer", Binding::Buffer(targets.scene)),
                        ("photon_texels", Binding::Texels(targets.map)),
                        ("cell_start_texels", Binding::Texels(targets.cell_starts)),
                        ("radiance_image", Binding::Image(targets.image)),
                        ("GatherCounts", Binding::Buffer(targets.gather_counts)),
                        ("PixelStats", Binding::Buffer(targets.pixel_stats)),
                        ("SplatTargets", Binding::Buffer(targets.splat_targets)),
                        ("scene_texels", Binding::Texels(targets.scene)),
                        ("water_grid", Binding::Texels(targets.water_grid)),
                        ("asset_texels", Binding::Texels(targets.assets)),
                    ],
                    bytemuck::bytes_of(params),
                );
                rec.dispatch(
                    self.width.div_ceil(WORKGROUP_SIDE),
                    self.height.div_ceil(WORKGROUP_SIDE),
                    1,
                );
                timeline.end(rec, stage::GATHER);
            }
            Kernels::Staged(stages) => {
                stages.record(rec, targets, params, timeline, (self.width, self.height))
            }
        }
    }

    /// The staged stages' times, summed over bands; all 0 for the fused
    /// kernel.
    pub fn stage_times(times: &StageMillis) -> StageTimes {
        StageTimes {
            walk: times.ms(stage::WALK),
            direct: times.ms(stage::DIRECT),
            photons: times.ms(stage::PHOTONS),
            resolve: times.ms(stage::RESOLVE),
        }
    }
}

impl Stages {
    fn new(
        ctx: &Arc<Context>,
        pipeline: &PipelineMaker<'_>,
        (width, height): (u32, u32),
        constants: &GatherConstants,
        storage_limit: u64,
    ) -> Result<Self> {
        let max_hits = 1u64 << constants.trace_depth;
        // Each queue buffer is one storage buffer and one texel view.
        let texel_limit = ctx.info().max_texel_buffer_elements * 16;
        let band_rows = band_rows(width, height, max_hits, storage_limit.min(texel_limit));
        let band_pixels = width as u64 * band_rows as u64;
        let slots = band_pixels * max_hits;
        let hit_bytes = slots * size_of::<ShadingPoint>() as u64;
        if hit_bytes > storage_limit.min(texel_limit) {
            return Err(Error::InvalidSettings(format!(
                "one row of {width} pixels at depth {} may queue {hit_bytes} bytes of \
                 diffuse hits, more than {} holds in one buffer; use --pass2 fused, \
                 a narrower image or a lower --depth",
                constants.trace_depth,
                ctx.info().name
            )));
        }
        Ok(Stages {
            walk: pipeline("gather_walk", shaders::GATHER_WALK)?,
            direct: (constants.direct_from_photons == 0)
                .then(|| pipeline("gather_direct", shaders::GATHER_DIRECT))
                .transpose()?,
            photons: pipeline("gather_photons", shaders::GATHER_PHOTONS)?,
            resolve: pipeline("gather_resolve", shaders::GATHER_RESOLVE)?,
            pixel_paths: records::<PixelPath>(ctx, "pixel paths", band_pixels)?,
            hits: records::<ShadingPoint>(ctx, "hit queue", slots)?,
            direct_results: records::<DirectResult>(ctx, "direct results", slots)?,
            gather_results: records::<GatherResult>(ctx, "gather results", slots)?,
            queue: Buffer::new(
                ctx,
                "hit queue length",
                size_of::<HitQueue>() as u64,
                BufferUsage::STORAGE | BufferUsage::INDIRECT | BufferUsage::TRANSFER_DST,
                MemoryKind::DeviceLocal,
            )?,
            band_rows,
        })
    }

    fn band_count(&self, height: u32) -> u32 {
        height.div_ceil(self.band_rows)
    }

    /// Every band's four stages, each stamped by `timeline`.
    fn record(
        &self,
        rec: &mut Recorder<'_>,
        targets: &GatherTargets<'_>,
        params: &GatherParams,
        timeline: &mut Timeline<'_>,
        (width, height): (u32, u32),
    ) {
        let groups_x = width.div_ceil(WORKGROUP_SIDE);
        for band in 0..self.band_count(height) {
            let first_row = band * self.band_rows;
            let rows = self.band_rows.min(height - first_row);
            let params = GatherParams {
                band_first_row: first_row,
                band_rows: rows,
                ..*params
            };
            self.reset_queue(rec, band);
            self.record_band(rec, targets, &params, timeline, groups_x);
        }
    }

    /// Empties the hit queue before band `band`'s walk, after the last
    /// band's stages are done with it.
    fn reset_queue(&self, rec: &mut Recorder<'_>, band: u32) {
        if band > 0 {
            // The last band's shading stages read the queue's length.
            rec.barrier(&[
                Barrier::buffer(
                    &self.queue,
                    Access::IndirectCommandRead,
                    Access::TransferWrite,
                ),
                Barrier::buffer(
                    &self.queue,
                    Access::ComputeShaderRead,
                    Access::TransferWrite,
                ),
            ]);
        }
        rec.update_buffer(&self.queue, bytemuck::cast_slice(&[EMPTY_QUEUE]));
        let mut before_walk = vec![Barrier::buffer(
            &self.queue,
            Access::TransferWrite,
            Access::ComputeShaderWrite,
        )];
        if band > 0 {
            // The last band's stages read the buffers this walk rewrites,
            // and its resolve wrote the image and counts this one writes.
            before_walk.push(Barrier::memory(
                Access::ComputeShaderWrite,
                Access::ComputeShaderWrite,
            ));
        }
        rec.barrier(&before_walk);
    }

    /// One band's walk, direct light, photon gather and resolve, each
    /// stamped by `timeline`.
    fn record_band(
        &self,
        rec: &mut Recorder<'_>,
        targets: &GatherTargets<'_>,
        params: &GatherParams,
        timeline: &mut Timeline<'_>,
        groups_x: u32,
    ) {
        let push = bytemuck::bytes_of(params);
        let rows = params.band_rows;
        rec.bind(
            &self.walk,
            &[
                ("SceneBuffer", Binding::Buffer(targets.scene)),
                ("PixelPaths", Binding::Buffer(&self.pixel_paths)),
                ("Hits", Binding::Buffer(&self.hits)),
                ("Queue", Binding::Buffer(&self.queue)),
                ("SplatTargets", Binding::Buffer(targets.splat_targets)),
                ("scene_texels", Binding::Texels(targets.scene)),
                ("water_grid", Binding::Texels(targets.water_grid)),
                ("asset_texels", Binding::Texels(targets.assets)),
            ],
            push,
        );
        rec.dispatch(groups_x, rows.div_ceil(WORKGROUP_SIDE), 1);
        timeline.end(rec, stage::WALK);

        rec.barrier(&[
            Barrier::buffer(
                &self.queue,
                Access::ComputeShaderWrite,
                Access::IndirectCommandRead,
            ),
            Barrier::memory(Access::ComputeShaderWrite, Access::ComputeShaderRead),
        ]);
        if let Some(direct) = &self.direct {
            rec.bind(
                direct,
                &[
                    ("SceneBuffer", Binding::Buffer(targets.scene)),
                    ("hits", Binding::Texels(&self.hits)),
                    ("Queue", Binding::Buffer(&self.queue)),
                    ("DirectResults", Binding::Buffer(&self.direct_results)),
                    ("scene_texels", Binding::Texels(targets.scene)),
                    ("water_grid", Binding::Texels(targets.water_grid)),
                    ("asset_texels", Binding::Texels(targets.assets)),
                ],
                push,
            );
            rec.dispatch_indirect(&self.queue, 0);
            rec.barrier(&[Barrier::buffer(
                &self.direct_results,
                Access::ComputeShaderWrite,
                Access::ComputeShaderRead,
            )]);
        }
        timeline.end(rec, stage::DIRECT);
        rec.bind(
            &self.photons,
            &[
                ("SceneBuffer", Binding::Buffer(targets.scene)),
                ("photon_texels", Binding::Texels(targets.map)),
                ("cell_start_texels", Binding::Texels(targets.cell_starts)),
                ("hits", Binding::Texels(&self.hits)),
                ("Queue", Binding::Buffer(&self.queue)),
                ("direct_results", Binding::Texels(&self.direct_results)),
                ("GatherResults", Binding::Buffer(&self.gather_results)),
                ("PixelStats", Binding::Buffer(targets.pixel_stats)),
                ("scene_texels", Binding::Texels(targets.scene)),
                ("water_grid", Binding::Texels(targets.water_grid)),
                ("asset_texels", Binding::Texels(targets.assets)),
            ],
            push,
        );
        rec.dispatch_indirect(&self.queue, 0);
        timeline.end(rec, stage::PHOTONS);

        rec.barrier(&[Barrier::memory(
            Access::ComputeShaderWrite,
            Access::ComputeShaderRead,
        )]);
        rec.bind(
            &self.resolve,
            &[
                ("pixel_paths", Binding::Texels(&self.pixel_paths)),
                ("gather_results", Binding::Texels(&self.gather_results)),
                ("radiance_image", Binding::Image(targets.image)),
                ("GatherCounts", Binding::Buffer(targets.gather_counts)),
                ("PixelStats", Binding::Buffer(targets.pixel_stats)),
            ],
            push,
        );
        rec.dispatch(groups_x, rows.div_ceil(WORKGROUP_SIDE), 1);
        timeline.end(rec, stage::RESOLVE);
    }
}

/// A device-local storage buffer of `count` records of `T`, which the
/// stages after the one that writes it read through its uvec4 texel view.
fn records<T>(ctx: &Arc<Context>, name: &str, count: u64) -> Result<Buffer> {
    let bytes = count * size_of::<T>() as u64;
    Ok(Buffer::with_texel_view(
        ctx,
        name,
        bytes,
        BufferUsage::STORAGE,
        TexelFormat::Rgba32Uint,
    )?)
}

/// Rows per band: as many as keep the largest queue buffer (a shading point
/// per possible hit) within budget and `buffer_limit` (the device's
/// storage-buffer range and texel-view size); a
/// multiple of the workgroup side unless the band is a single short one.
fn band_rows(width: u32, height: u32, max_hits: u64, buffer_limit: u64) -> u32 {
    let row_bytes = width as u64 * max_hits * size_of::<ShadingPoint>() as u64;
    let fit = (QUEUE_BUDGET_BYTES.min(buffer_limit) / row_bytes).max(1);
    if fit >= height as u64 {
        return height;
    }
    let side = WORKGROUP_SIDE as u64;
    (if fit >= side { fit / side * side } else { fit }) as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_512_image_at_depth_2_is_one_band() {
        assert_eq!(band_rows(512, 512, 4, 128 << 20), 512);
    }

    #[test]
    fn bands_keep_the_queue_within_budget() {
        for (width, height, depth) in [(512, 512, 4), (4096, 4096, 4), (16384, 16384, 4)] {
            let max_hits = 1u64 << depth;
            let rows = band_rows(width, height, max_hits, 128 << 20);
            assert!(rows >= 1 && rows < height);
            let bytes = width as u64 * rows as u64 * max_hits * size_of::<ShadingPoint>() as u64;
            assert!(bytes <= QUEUE_BUDGET_BYTES, "{width}x{height}: {bytes}");
            assert!(rows.is_multiple_of(WORKGROUP_SIDE) || rows < WORKGROUP_SIDE);
        }
    }
}
