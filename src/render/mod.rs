//! One frame of the method: trace photons → download → sort (CPU) → upload →
//! gather ray trace → read back. Each stage is a call, each is timed.

pub mod params;
mod stats;

pub use stats::{GatherStats, PhotonStats, SettingsStats, Stats, Timings, TransferStats};

use crate::error::{Error, Result};
use crate::gpu::{
    Access, Barrier, Binding, BindingKind, Buffer, BufferUsage, ComputePipeline, Context,
    MemoryKind, StorageImage, TimestampQueries,
};
use crate::photon::{sort_photon_map, Photon};
use crate::scene::{GpuScene, Scene};
use crate::shaders;
use params::{
    GatherParams, PhotonPassParams, GATHER_NAIVE, GATHER_SORTED, KERNEL_BOX, KERNEL_CONE,
    OUTPUT_IRRADIANCE, OUTPUT_RADIANCE,
};
use std::sync::Arc;
use std::time::Instant;

/// How pass 2 finds the photons near a point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum GatherMode {
    /// The paper's simple approach: every slot of the unsorted map, no round trip.
    Naive,
    /// The paper's improvement: the map sorted on the CPU, binary search for
    /// the ε-slab, scan only that range.
    #[default]
    Sorted,
}

impl GatherMode {
    pub fn name(self) -> &'static str {
        match self {
            GatherMode::Naive => "naive",
            GatherMode::Sorted => "sorted",
        }
    }
}

/// The density-estimation kernel of the gather.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Kernel {
    /// The paper's count: every photon within ε weighs the same.
    #[default]
    Box,
    /// Jensen's cone filter, weight 1 − d/ε, normalised.
    Cone,
}

impl Kernel {
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Box => "box",
            Kernel::Cone => "cone",
        }
    }
}

/// What pass 2 writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Output {
    /// Radiance toward the camera, W/(m²·sr).
    #[default]
    Radiance,
    /// Irradiance E, W/m², at the first diffuse surface each camera ray
    /// reaches (through dielectrics and mirrors).
    Irradiance,
}

impl Output {
    pub fn name(self) -> &'static str {
        match self {
            Output::Radiance => "radiance",
            Output::Irradiance => "irradiance",
        }
    }
}

/// Where direct light comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum DirectLight {
    /// Shadow rays to the lights in pass 2; the photon map holds only
    /// caustic photons (the paper's split).
    #[default]
    ShadowRays,
    /// Photons stored at direct hits too: the map holds all light that
    /// reaches a diffuse surface (and pass 2 casts no shadow rays).
    Photons,
}

impl DirectLight {
    pub fn name(self) -> &'static str {
        match self {
            DirectLight::ShadowRays => "rays",
            DirectLight::Photons => "photons",
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Settings {
    /// The map is side × side photons (the paper's N×N texture).
    pub photon_map_side: u32,
    pub width: u32,
    pub height: u32,
    /// Specular bounces followed along a camera path, 1..=4.
    pub trace_depth: u32,
    /// The gather radius ε as a fraction of the scene size.
    pub gather_radius_fraction: f32,
    pub gather: GatherMode,
    pub kernel: Kernel,
    pub output: Output,
    pub direct: DirectLight,
    pub seed: u32,
    /// Time of the water simulation, s.
    pub time: f32,
    /// Specular events after which a photon is dropped.
    pub max_bounces: u32,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            photon_map_side: 256,
            width: 512,
            height: 512,
            trace_depth: 2,
            gather_radius_fraction: 0.015,
            gather: GatherMode::Sorted,
            kernel: Kernel::Box,
            output: Output::Radiance,
            direct: DirectLight::ShadowRays,
            seed: 1,
            time: 0.0,
            max_bounces: 8,
        }
    }
}

const WORKGROUP_SIDE: u32 = 8;
const PHOTON_BYTES: u64 = std::mem::size_of::<Photon>() as u64;
const MAX_IMAGE_SIDE: u32 = 16384;

impl Settings {
    /// Checks what needs no device.
    pub fn validate(&self) -> Result<()> {
        let invalid = |s: String| Err(Error::InvalidSettings(s));
        if !(1..=4).contains(&self.trace_depth) {
            return invalid(format!(
                "trace depth {} is out of range; use 1 to 4",
                self.trace_depth
            ));
        }
        if !(self.gather_radius_fraction.is_finite() && self.gather_radius_fraction > 0.0) {
            return invalid(format!(
                "gather radius (epsilon) {} must be a positive number, e.g. 0.015 (1.5 % of the scene size)",
                self.gather_radius_fraction
            ));
        }
        if self.photon_map_side == 0 {
            return invalid(
                "the photon map needs at least 1×1 photons; use --photons 1 or more".into(),
            );
        }
        if self.width == 0
            || self.height == 0
            || self.width > MAX_IMAGE_SIDE
            || self.height > MAX_IMAGE_SIDE
        {
            return invalid(format!(
                "image size {}x{} is out of range; use 1 to {MAX_IMAGE_SIDE} per side",
                self.width, self.height
            ));
        }
        if self.max_bounces == 0 {
            return invalid("max bounces must be at least 1".into());
        }
        if !self.time.is_finite() {
            return invalid(format!(
                "time {} must be a finite number of seconds",
                self.time
            ));
        }
        Ok(())
    }

    /// Checks the sizes against what this device can hold.
    pub fn validate_for(&self, ctx: &Context) -> Result<()> {
        self.validate()?;
        let info = ctx.info();
        let limit = info
            .max_storage_buffer_range
            .min(info.max_memory_allocation_size);
        let groups_limit = info.max_workgroup_count[0].min(info.max_workgroup_count[1]) as u64;
        let max_side = ((limit / PHOTON_BYTES) as f64).sqrt().floor() as u64;
        let max_side = max_side
            .min(groups_limit * WORKGROUP_SIDE as u64)
            .min(u16::MAX as u64) as u32;
        let side = self.photon_map_side;
        if side > max_side {
            return Err(Error::PhotonMapTooLarge {
                side,
                bytes: side as u64 * side as u64 * PHOTON_BYTES,
                device: info.name.clone(),
                limit,
                max_side,
            });
        }
        let count_bytes = self.width as u64 * self.height as u64 * 8;
        if count_bytes > limit {
            return Err(Error::InvalidSettings(format!(
                "image {}x{} is too large for this device's storage buffers",
                self.width, self.height
            )));
        }
        Ok(())
    }

    pub fn photon_count(&self) -> u64 {
        self.photon_map_side as u64 * self.photon_map_side as u64
    }
}

/// One rendered frame: linear radiance (rgba32f, row-major, top row first)
/// and what it cost.
pub struct Frame {
    pub width: u32,
    pub height: u32,
    pub radiance: Vec<[f32; 4]>,
    pub stats: Stats,
}

/// Pipelines and buffers for one scene at one set of settings; renders any
/// number of frames.
pub struct Renderer {
    settings: Settings,
    gpu_scene: GpuScene,
    emitted_power: [f32; 3],
    gather_radius: f32,
    sort_axis: u32,
    photon_pass: ComputePipeline,
    gather_pass: ComputePipeline,
    scene_buffer: Buffer,
    /// Pass 1 writes here (device-local).
    photons: Buffer,
    photon_download: Buffer,
    photon_upload: Buffer,
    /// The CPU-sorted map pass 2 reads in sorted mode (device-local).
    sorted_photons: Buffer,
    counters: Buffer,
    counters_readback: Buffer,
    image: StorageImage,
    image_readback: Buffer,
    gather_counts: Buffer,
    gather_counts_readback: Buffer,
    timestamps: TimestampQueries,
    ctx: Arc<Context>,
}

/// Pass 1's results as the host sees them.
struct Traced {
    counts: [u32; 4],
    photon_pass_ms: f64,
    download_ms: f64,
    download_bytes: u64,
}

struct Sorted {
    stored: u32,
    sort_ms: f64,
    host_copy_ms: f64,
}

struct Gathered {
    upload_ms: f64,
    gather_ms: f64,
    readback_ms: f64,
    upload_bytes: u64,
    readback_bytes: u64,
}

impl Renderer {
    pub fn new(ctx: &Arc<Context>, scene: &Scene, settings: &Settings) -> Result<Self> {
        settings.validate_for(ctx)?;
        let map_bytes = settings.photon_count() * PHOTON_BYTES;
        let image = StorageImage::new(ctx, "radiance", settings.width, settings.height)?;
        let pixel_count = settings.width as u64 * settings.height as u64;
        let storage = BufferUsage::STORAGE;
        let (src, dst) = (BufferUsage::TRANSFER_SRC, BufferUsage::TRANSFER_DST);
        let buffer = |name: &str, bytes: u64, usage: BufferUsage, kind: MemoryKind| {
            Buffer::new(ctx, name, bytes, usage, kind)
        };
        let gpu_scene = GpuScene::new(
            scene,
            settings.time,
            settings.width as f32 / settings.height as f32,
            settings.photon_count() as u32,
        )?;
        let renderer = Self {
            settings: settings.clone(),
            gpu_scene,
            emitted_power: scene.emitted_power().into(),
            gather_radius: settings.gather_radius_fraction * scene.size(),
            sort_axis: scene.sort_axis(),
            photon_pass: ComputePipeline::new(
                ctx,
                "photon_trace",
                shaders::PHOTON_TRACE,
                &[BindingKind::StorageBuffer; 3],
                std::mem::size_of::<PhotonPassParams>() as u32,
            )?,
            gather_pass: ComputePipeline::new(
                ctx,
                "gather_trace",
                shaders::GATHER_TRACE,
                &[
                    BindingKind::StorageBuffer,
                    BindingKind::StorageBuffer,
                    BindingKind::StorageImage,
                    BindingKind::StorageBuffer,
                ],
                std::mem::size_of::<GatherParams>() as u32,
            )?,
            scene_buffer: buffer(
                "scene",
                std::mem::size_of::<GpuScene>() as u64,
                storage | dst,
                MemoryKind::DeviceLocal,
            )?,
            photons: buffer("photons", map_bytes, storage | src, MemoryKind::DeviceLocal)?,
            photon_download: buffer("photon download", map_bytes, dst, MemoryKind::Readback)?,
            photon_upload: buffer("photon upload", map_bytes, src, MemoryKind::Upload)?,
            sorted_photons: buffer(
                "sorted photons",
                map_bytes,
                storage | dst,
                MemoryKind::DeviceLocal,
            )?,
            counters: buffer(
                "photon counters",
                16,
                storage | src | dst,
                MemoryKind::DeviceLocal,
            )?,
            counters_readback: buffer("photon counters readback", 16, dst, MemoryKind::Readback)?,
            image_readback: buffer(
                "radiance readback",
                image.byte_size(),
                dst,
                MemoryKind::Readback,
            )?,
            image,
            gather_counts: buffer(
                "gather counts",
                pixel_count * 8,
                storage | src,
                MemoryKind::DeviceLocal,
            )?,
            gather_counts_readback: buffer(
                "gather counts readback",
                pixel_count * 8,
                dst,
                MemoryKind::Readback,
            )?,
            timestamps: TimestampQueries::new(ctx, 8)?,
            ctx: ctx.clone(),
        };
        renderer.upload_scene()?;
        Ok(renderer)
    }

    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// The gather radius ε in scene units.
    pub fn gather_radius(&self) -> f32 {
        self.gather_radius
    }

    pub fn sort_axis(&self) -> u32 {
        self.sort_axis
    }

    /// Renders one frame, reading like the method.
    pub fn render(&mut self) -> Result<Frame> {
        let frame_start = Instant::now();
        let sorted_gather = self.settings.gather == GatherMode::Sorted;
        let traced = self.trace_photons(sorted_gather)?;
        let sorted = if sorted_gather {
            Some(self.sort_on_cpu()?)
        } else {
            None
        };
        let gathered = self.gather(sorted.as_ref().map(|s| s.stored))?;
        let radiance = self.image_readback.read_vec::<[f32; 4]>()?;
        let counts = self.gather_counts_readback.read_vec::<[u32; 2]>()?;
        let total_ms = ms_since(frame_start);

        let (visited, queries) = counts
            .iter()
            .fold((0u64, 0u64), |(v, q), c| (v + c[0] as u64, q + c[1] as u64));
        let info = self.ctx.info();
        let s = &self.settings;
        let stats = Stats {
            device: info.name.clone(),
            driver: info.driver.clone(),
            settings: SettingsStats {
                photon_map_side: s.photon_map_side,
                width: s.width,
                height: s.height,
                trace_depth: s.trace_depth,
                gather: s.gather.name().into(),
                kernel: s.kernel.name().into(),
                output: s.output.name().into(),
                direct: s.direct.name().into(),
                gather_radius: self.gather_radius,
                gather_radius_fraction: s.gather_radius_fraction,
                sort_axis: self.sort_axis,
                seed: s.seed,
                time: s.time,
            },
            photons: PhotonStats {
                emitted: s.photon_count(),
                stored: traced.counts[0] as u64,
                escaped: traced.counts[1] as u64,
                direct: traced.counts[2] as u64,
                exhausted: traced.counts[3] as u64,
                emitted_power: self.emitted_power,
                stored_fraction: traced.counts[0] as f64 / s.photon_count() as f64,
            },
            gather: GatherStats {
                mode: s.gather.name().into(),
                queries,
                visited,
                visited_per_query_mean: visited as f64 / queries.max(1) as f64,
            },
            transfer: TransferStats {
                download_bytes: traced.download_bytes,
                upload_bytes: gathered.upload_bytes,
                readback_bytes: gathered.readback_bytes,
            },
            timings_ms: Timings {
                photon_pass: traced.photon_pass_ms,
                download: traced.download_ms,
                sort: sorted.as_ref().map_or(0.0, |s| s.sort_ms),
                host_copy: sorted.as_ref().map_or(0.0, |s| s.host_copy_ms),
                upload: gathered.upload_ms,
                gather: gathered.gather_ms,
                readback: gathered.readback_ms,
                total: total_ms,
            },
        };
        Ok(Frame {
            width: s.width,
            height: s.height,
            radiance,
            stats,
        })
    }

    /// The unsorted photon map as pass 1 of the last frame left it (for
    /// inspection and tests; a separate copy, not part of a frame).
    pub fn photon_map(&self) -> Result<Vec<Photon>> {
        let bytes = self.photons.size();
        self.ctx.submit_and_wait(|rec| {
            rec.barrier(&[Barrier::buffer(
                &self.photons,
                Access::ComputeShaderWrite,
                Access::TransferRead,
            )]);
            rec.copy_buffer(&self.photons, &self.photon_download, bytes);
            rec.barrier(&[Barrier::memory(Access::TransferWrite, Access::HostRead)]);
            Ok(())
        })?;
        Ok(self.photon_download.read_vec()?)
    }

    /// The map as the last sorted frame downloaded it, unsorted (what the CPU
    /// sort received); for measuring other sorts on the same data.
    pub fn downloaded_map(&self) -> Result<Vec<Photon>> {
        Ok(self.photon_download.read_vec()?)
    }

    /// The scene as uploaded to the GPU.
    pub fn gpu_scene(&self) -> &GpuScene {
        &self.gpu_scene
    }

    /// Pass 1's push constants.
    pub fn photon_pass_params(&self) -> PhotonPassParams {
        PhotonPassParams {
            map_side: self.settings.photon_map_side,
            seed: self.settings.seed,
            max_bounces: self.settings.max_bounces,
            store_direct: (self.settings.direct == DirectLight::Photons) as u32,
        }
    }

    /// Pass 2's push constants for a gather `mode` over `photon_count` slots.
    pub fn gather_params(&self, mode: u32, photon_count: u32) -> GatherParams {
        let s = &self.settings;
        GatherParams {
            width: s.width,
            height: s.height,
            trace_depth: s.trace_depth,
            gather_mode: mode,
            photon_count,
            sort_axis: self.sort_axis,
            gather_radius: self.gather_radius,
            kernel: match s.kernel {
                Kernel::Box => KERNEL_BOX,
                Kernel::Cone => KERNEL_CONE,
            },
            output_kind: match s.output {
                Output::Radiance => OUTPUT_RADIANCE,
                Output::Irradiance => OUTPUT_IRRADIANCE,
            },
            direct_from_photons: (s.direct == DirectLight::Photons) as u32,
            _pad0: 0,
            _pad1: 0,
        }
    }

    fn upload_scene(&self) -> Result<()> {
        let bytes = std::mem::size_of::<GpuScene>() as u64;
        let mut staging = Buffer::new(
            &self.ctx,
            "scene upload",
            bytes,
            BufferUsage::TRANSFER_SRC,
            MemoryKind::Upload,
        )?;
        staging.write(std::slice::from_ref(&self.gpu_scene))?;
        self.ctx.submit_and_wait(|rec| {
            rec.copy_buffer(&staging, &self.scene_buffer, bytes);
            rec.barrier(&[Barrier::buffer(
                &self.scene_buffer,
                Access::TransferWrite,
                Access::ComputeShaderRead,
            )]);
            Ok(())
        })?;
        Ok(())
    }

    /// Pass 1, then (for the sorted gather) the photon map's download into
    /// host-visible staging. One submission.
    fn trace_photons(&self, download: bool) -> Result<Traced> {
        let side = self.settings.photon_map_side;
        let params = self.photon_pass_params();
        let map_bytes = self.photons.size();
        let q = &self.timestamps;
        self.ctx.submit_and_wait(|rec| {
            rec.reset_queries(q);
            rec.timestamp(q, 0);
            rec.fill_buffer(&self.counters, 0);
            rec.barrier(&[Barrier::buffer(
                &self.counters,
                Access::TransferWrite,
                Access::ComputeShaderWrite,
            )]);
            rec.bind(
                &self.photon_pass,
                &[
                    Binding::Buffer(&self.scene_buffer),
                    Binding::Buffer(&self.photons),
                    Binding::Buffer(&self.counters),
                ],
                bytemuck::bytes_of(&params),
            );
            let groups = side.div_ceil(WORKGROUP_SIDE);
            rec.dispatch(groups, groups, 1);
            rec.timestamp(q, 1);
            rec.barrier(&[
                Barrier::buffer(
                    &self.photons,
                    Access::ComputeShaderWrite,
                    Access::TransferRead,
                ),
                Barrier::buffer(
                    &self.counters,
                    Access::ComputeShaderWrite,
                    Access::TransferRead,
                ),
            ]);
            if download {
                rec.copy_buffer(&self.photons, &self.photon_download, map_bytes);
            }
            rec.copy_buffer(&self.counters, &self.counters_readback, 16);
            rec.barrier(&[Barrier::memory(Access::TransferWrite, Access::HostRead)]);
            rec.timestamp(q, 2);
            Ok(())
        })?;
        let ticks = q.read_ticks(3)?;
        let counters = self.counters_readback.read_vec::<u32>()?;
        Ok(Traced {
            counts: [counters[0], counters[1], counters[2], counters[3]],
            photon_pass_ms: q.elapsed_ms(ticks[0], ticks[1]),
            download_ms: q.elapsed_ms(ticks[1], ticks[2]),
            download_bytes: if download { map_bytes } else { 0 },
        })
    }

    /// The CPU step: read the downloaded map, sort it by the axis of largest
    /// extent (sentinels last), and write the stored prefix into upload staging.
    fn sort_on_cpu(&mut self) -> Result<Sorted> {
        let start = Instant::now();
        let mut map: Vec<Photon> = self.photon_download.read_vec()?;
        let copied_out = start.elapsed();
        let start = Instant::now();
        let stored = sort_photon_map(&mut map, self.sort_axis as usize);
        let sort_ms = ms_since(start);
        let start = Instant::now();
        self.photon_upload.write(&map[..stored])?;
        let host_copy_ms = (copied_out + start.elapsed()).as_secs_f64() * 1e3;
        Ok(Sorted {
            stored: stored as u32,
            sort_ms,
            host_copy_ms,
        })
    }

    /// Upload of the sorted map (sorted mode), pass 2, and the readback of the
    /// image and the per-pixel gather counts. One submission.
    fn gather(&self, sorted_count: Option<u32>) -> Result<Gathered> {
        let s = &self.settings;
        let (map, photon_count, mode) = match sorted_count {
            Some(count) => (&self.sorted_photons, count, GATHER_SORTED),
            None => (&self.photons, s.photon_count() as u32, GATHER_NAIVE),
        };
        let upload_bytes = sorted_count.map_or(0, |c| c as u64 * PHOTON_BYTES);
        let params = self.gather_params(mode, photon_count);
        let q = &self.timestamps;
        self.ctx.submit_and_wait(|rec| {
            rec.reset_queries(q);
            rec.timestamp(q, 0);
            if sorted_count.is_some() {
                rec.copy_buffer(&self.photon_upload, &self.sorted_photons, upload_bytes);
                rec.barrier(&[Barrier::buffer(
                    &self.sorted_photons,
                    Access::TransferWrite,
                    Access::ComputeShaderRead,
                )]);
            } else {
                rec.barrier(&[Barrier::buffer(
                    &self.photons,
                    Access::ComputeShaderWrite,
                    Access::ComputeShaderRead,
                )]);
            }
            rec.timestamp(q, 1);
            rec.barrier(&[Barrier::image(
                &self.image,
                Access::Nothing,
                Access::ComputeShaderWrite,
            )]);
            rec.bind(
                &self.gather_pass,
                &[
                    Binding::Buffer(&self.scene_buffer),
                    Binding::Buffer(map),
                    Binding::Image(&self.image),
                    Binding::Buffer(&self.gather_counts),
                ],
                bytemuck::bytes_of(&params),
            );
            rec.dispatch(
                s.width.div_ceil(WORKGROUP_SIDE),
                s.height.div_ceil(WORKGROUP_SIDE),
                1,
            );
            rec.timestamp(q, 2);
            rec.barrier(&[
                Barrier::image(
                    &self.image,
                    Access::ComputeShaderWrite,
                    Access::TransferRead,
                ),
                Barrier::buffer(
                    &self.gather_counts,
                    Access::ComputeShaderWrite,
                    Access::TransferRead,
                ),
            ]);
            rec.copy_image_to_buffer(&self.image, &self.image_readback);
            rec.copy_buffer(
                &self.gather_counts,
                &self.gather_counts_readback,
                self.gather_counts.size(),
            );
            rec.barrier(&[Barrier::memory(Access::TransferWrite, Access::HostRead)]);
            rec.timestamp(q, 3);
            Ok(())
        })?;
        let ticks = q.read_ticks(4)?;
        Ok(Gathered {
            upload_ms: q.elapsed_ms(ticks[0], ticks[1]),
            gather_ms: q.elapsed_ms(ticks[1], ticks[2]),
            readback_ms: q.elapsed_ms(ticks[2], ticks[3]),
            upload_bytes,
            readback_bytes: self.image.byte_size() + self.gather_counts.size(),
        })
    }
}

fn ms_since(start: Instant) -> f64 {
    start.elapsed().as_secs_f64() * 1e3
}
