//! One frame of the method: trace photons → download → sort (CPU) → upload →
//! gather ray trace → read back; or, with the GPU sort, trace → sort →
//! gather → read back on the device. Each stage is a call, each is timed.

mod gather_pass;
pub mod params;
pub mod progressive;
mod stats;

use gather_pass::{GatherPass, GatherTargets, StageTimes};

pub use progressive::{Budget, DEFAULT_ALPHA};
pub use stats::{
    GatherStats, PhotonStats, ProgressiveStats, SettingsStats, Stats, Timings, TransferStats,
};

use progressive::{pass_radius, pass_seed, PassTotals};

use crate::error::{Error, Result};
use crate::gpu::{
    Access, Barrier, Binding, BindingKind, Buffer, BufferUsage, ComputePipeline, Context,
    MemoryKind, Recorder, StorageImage, TexelFormat, TimestampQueries,
};
use crate::photon::radix::{GpuSort, SortKey};
use crate::photon::{sort_photon_map, Grid, Photon, MAX_ROWS_PER_PHOTON};
use crate::scene::{GpuScene, Scene};
use crate::shaders;
use params::{
    AccumulateParams, GatherConstants, GatherParams, PhotonPassParams, COUNT_FROM_SCENE, LOOP_PROBE,
};
use std::sync::Arc;
use std::time::Instant;

/// Pass 1's counters: a photon's four fates, then the invocations the
/// device's loop limit cut short.
const PHOTON_COUNTERS: usize = 5;
const COUNTER_BYTES: u64 = PHOTON_COUNTERS as u64 * 4;

/// A mode's name, as the command line, the scene file and the stats spell it
/// (from its `clap::ValueEnum` derive: no table of names to keep).
pub trait ModeName {
    fn name(&self) -> String;
}

impl<T: clap::ValueEnum> ModeName for T {
    fn name(&self) -> String {
        self.to_possible_value()
            .map_or_else(String::new, |v| v.get_name().to_string())
    }
}

/// How pass 2 finds the photons near a point.
#[derive(
    Clone,
    Copy,
    Debug,
    PartialEq,
    Eq,
    Default,
    clap::ValueEnum,
    serde::Serialize,
    serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
#[repr(u32)]
pub enum GatherMode {
    /// The paper's simple approach: every slot of the unsorted map, no round trip.
    Naive = abi::GATHER_NAIVE,
    /// The paper's improvement: the map sorted on the CPU, binary search for
    /// the ε-slab, scan only that range.
    Sorted = abi::GATHER_SORTED,
    /// Beyond the paper: the map sorted by the cells of a grid whose rows
    /// are more than twice the gather's reach across; each photon filed in
    /// every row within reach, so a query reads one contiguous range
    /// (`photon::Grid`).
    #[default]
    Grid = abi::GATHER_GRID,
}

/// Where photons are sent.
#[derive(
    Clone,
    Copy,
    Debug,
    PartialEq,
    Eq,
    Default,
    clap::ValueEnum,
    serde::Serialize,
    serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum Emission {
    /// The paper's: a point light over the whole sphere, a rectangle over its
    /// cosine-weighted hemisphere.
    Uniform,
    /// Only toward the bounds of the specular objects, each photon carrying
    /// the share of the emission it stands for (`scene::emission`).
    #[default]
    Aimed,
}

/// Where the map is sorted between the passes.
#[derive(
    Clone,
    Copy,
    Debug,
    PartialEq,
    Eq,
    Default,
    clap::ValueEnum,
    serde::Serialize,
    serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum SortMode {
    /// The paper's: download through staging, sort on the CPU, upload.
    Cpu,
    /// A radix sort on the device: the frame never crosses the bus.
    #[default]
    Gpu,
}

/// How pass 2 is run (see `gather_pass`): the same image either way.
#[derive(
    Clone,
    Copy,
    Debug,
    PartialEq,
    Eq,
    Default,
    clap::ValueEnum,
    serde::Serialize,
    serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum Pass2 {
    /// One kernel per pixel: walk, shade, write. The faster on lavapipe.
    #[default]
    Fused,
    /// Four stages over a queue of diffuse hits (walk, shadow rays, photon
    /// gather, resolve), each timed.
    Staged,
}

/// The density-estimation kernel of the gather.
#[derive(
    Clone,
    Copy,
    Debug,
    PartialEq,
    Eq,
    Default,
    clap::ValueEnum,
    serde::Serialize,
    serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
#[repr(u32)]
pub enum Kernel {
    /// The paper's count: every photon within ε weighs the same.
    #[default]
    Box = abi::KERNEL_BOX,
    /// Jensen's cone filter, weight 1 − d/ε, normalised.
    Cone = abi::KERNEL_CONE,
}

/// What pass 2 writes.
#[derive(
    Clone,
    Copy,
    Debug,
    PartialEq,
    Eq,
    Default,
    clap::ValueEnum,
    serde::Serialize,
    serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
#[repr(u32)]
pub enum Output {
    /// Radiance toward the camera, W/(m²·sr).
    #[default]
    Radiance = abi::OUTPUT_RADIANCE,
    /// Irradiance E, W/m², at the first diffuse surface each camera ray
    /// reaches (through dielectrics and mirrors).
    Irradiance = abi::OUTPUT_IRRADIANCE,
}

/// Where direct light comes from.
#[derive(
    Clone,
    Copy,
    Debug,
    PartialEq,
    Eq,
    Default,
    clap::ValueEnum,
    serde::Serialize,
    serde::Deserialize,
)]
#[serde(rename_all = "lowercase")]
pub enum DirectLight {
    /// Shadow rays to the lights in pass 2; the photon map holds only
    /// caustic photons (the paper's split).
    #[default]
    #[value(name = "rays")]
    #[serde(rename = "rays")]
    ShadowRays,
    /// Photons stored at direct hits too: the map holds all light that
    /// reaches a diffuse surface (and pass 2 casts no shadow rays).
    Photons,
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
    pub sort: SortMode,
    pub emit: Emission,
    pub kernel: Kernel,
    pub output: Output,
    pub direct: DirectLight,
    pub pass2: Pass2,
    pub seed: u32,
    /// Progressive rendering's α (Knaus & Zwicker 2011): pass i + 1
    /// gathers with r_{i+1}² = r_i² (i + α) / (i + 1), in (0, 1).
    pub alpha: f32,
    /// Time of the water simulation, s.
    pub time: f32,
    /// Specular events after which a photon is dropped.
    pub max_bounces: u32,
    /// Compile the scene's counts of lights, primitives and waves into the
    /// pipelines (glsl/scene.glsl): the loops over them get constant bounds
    /// and the waves and primitives are copied into private memory once per
    /// invocation, which is what a SIMD CPU device wants. Off, the shaders
    /// read the counts and the arrays from the scene as they go (a GPU, whose
    /// uniform loads are cheap, may prefer that to the registers the copies
    /// take). The same image either way.
    pub specialize_scene_counts: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            photon_map_side: 1024,
            width: 512,
            height: 512,
            trace_depth: 2,
            gather_radius_fraction: 0.008,
            gather: GatherMode::Grid,
            sort: SortMode::Gpu,
            emit: Emission::Aimed,
            kernel: Kernel::Box,
            output: Output::Radiance,
            direct: DirectLight::ShadowRays,
            pass2: Pass2::Fused,
            seed: 1,
            alpha: DEFAULT_ALPHA,
            time: 0.0,
            max_bounces: 8,
            specialize_scene_counts: true,
        }
    }
}

impl Settings {
    /// The paper's settings: a 256×256 map emitted everywhere, sorted on
    /// the CPU through staging, the ε-slab of the sorted range, ε = 1.5 %
    /// of the scene. The defaults differ only in what makes a progressive
    /// render converge faster here (more photons a pass, aimed emission,
    /// the grid gather, the GPU sort, a smaller first radius).
    pub fn paper() -> Self {
        Self {
            photon_map_side: 256,
            gather_radius_fraction: 0.015,
            gather: GatherMode::Sorted,
            sort: SortMode::Cpu,
            emit: Emission::Uniform,
            ..Self::default()
        }
    }
}

const WORKGROUP_SIDE: u32 = 8;
const PHOTON_BYTES: u64 = std::mem::size_of::<Photon>() as u64;
/// The largest image side.
pub const MAX_IMAGE_SIDE: u32 = 16384;
/// The gather radius ε as a fraction of the scene size: below the least,
/// ε² and the grid's cells near f32's smallest normal numbers; above the
/// most, a disc larger than the scene.
pub const MIN_GATHER_RADIUS_FRACTION: f32 = 1.0e-5;
pub const MAX_GATHER_RADIUS_FRACTION: f32 = 1.0;
/// The largest |time| of the water, s: the waves' phases ω t stay exact
/// enough in f32 well below it.
pub const MAX_TIME: f32 = 1.0e6;
/// Per pixel: photons visited, queries, photons contributing, and the mark
/// its pass writes when it finishes the pixel.
const GATHER_COUNT_BYTES: u64 = 16;
use crate::abi::{self, PIXEL_DONE};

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
        if !(MIN_GATHER_RADIUS_FRACTION..=MAX_GATHER_RADIUS_FRACTION)
            .contains(&self.gather_radius_fraction)
        {
            return invalid(format!(
                "gather radius (epsilon) {} is out of range; use 0.00001 to 1 (a fraction of the \
                 scene size, e.g. 0.008)",
                crate::scene::file::shown(self.gather_radius_fraction as f64)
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
        if self.gather == GatherMode::Naive && self.sort == SortMode::Gpu {
            return invalid(
                "the naive gather does not sort; use --sort gpu with --gather sorted or grid"
                    .into(),
            );
        }
        if self.emit == Emission::Aimed && self.direct == DirectLight::Photons {
            return invalid(
                "aimed emission sends photons only toward specular objects, so the map cannot \
                 hold direct light; use --direct rays with --emit aimed"
                    .into(),
            );
        }
        if !(self.alpha > 0.0 && self.alpha < 1.0) {
            return invalid(format!(
                "alpha {} is out of range; use a number between 0 and 1 (exclusive), e.g. 0.667",
                self.alpha
            ));
        }
        if !(-MAX_TIME..=MAX_TIME).contains(&self.time) {
            return invalid(format!(
                "time {} is out of range; use -1000000 to 1000000 s",
                crate::scene::file::shown(self.time as f64)
            ));
        }
        Ok(())
    }

    /// Checks the sizes against what this device can hold.
    pub fn validate_for(&self, ctx: &Context) -> Result<()> {
        self.validate()?;
        let info = ctx.info();
        let limit = storage_limit(ctx);
        let entries = self.sorted_slots_per_photon();
        let hint = if entries > 1 {
            "; the grid gather files each photon in up to 4 rows of cells, so --gather sorted \
             holds 4× as many"
        } else {
            ""
        };
        let max_side = max_photon_map_side_for(ctx, entries);
        let side = self.photon_map_side;
        if side > max_side {
            return Err(Error::PhotonMapTooLarge {
                side,
                hint,
                bytes: side as u64 * side as u64 * PHOTON_BYTES * entries as u64,
                device: info.name.clone(),
                limit,
                max_side,
            });
        }
        if self.pass2 == Pass2::Staged && !info.subgroup_arithmetic {
            return Err(Error::InvalidSettings(format!(
                "--pass2 staged needs subgroup arithmetic and ballot in compute shaders, which {} \
                 lacks; use --pass2 fused",
                info.name
            )));
        }
        let count_bytes = self.width as u64 * self.height as u64 * GATHER_COUNT_BYTES;
        if count_bytes > limit {
            let side = ((limit / GATHER_COUNT_BYTES) as f64).sqrt() as u64;
            return Err(Error::InvalidSettings(format!(
                "image {}x{} needs {count_bytes} bytes of per-pixel counts, more than {} holds in \
                 one storage buffer ({limit} bytes); use at most {} pixels, e.g. --size {side}",
                self.width,
                self.height,
                info.name,
                limit / GATHER_COUNT_BYTES
            )));
        }
        Ok(())
    }

    /// Slots the sorted map has for each photon: one, or for the grid
    /// gather, which files a photon in every row of cells within reach of
    /// it, up to `MAX_ROWS_PER_PHOTON`.
    pub fn sorted_slots_per_photon(&self) -> u32 {
        match self.gather {
            GatherMode::Grid => MAX_ROWS_PER_PHOTON,
            _ => 1,
        }
    }

    pub fn photon_count(&self) -> u64 {
        self.photon_map_side as u64 * self.photon_map_side as u64
    }
}

/// The most bytes one storage buffer may hold on this device.
fn storage_limit(ctx: &Context) -> u64 {
    let info = ctx.info();
    info.max_storage_buffer_range
        .min(info.max_memory_allocation_size)
}

/// The largest photon-map side N this device can hold (N×N photons in one
/// storage buffer and in one texel view, two texels a photon, and N / 8
/// workgroups per axis).
pub fn max_photon_map_side(ctx: &Context) -> u32 {
    max_photon_map_side_for(ctx, 1)
}

/// The largest side N whose map, `entries` slots a photon, this device can
/// hold.
fn max_photon_map_side_for(ctx: &Context, entries: u32) -> u32 {
    let info = ctx.info();
    let groups_limit = info.max_workgroup_count[0].min(info.max_workgroup_count[1]) as u64;
    let slots = (storage_limit(ctx) / PHOTON_BYTES).min(info.max_texel_buffer_elements / 2);
    let photons = slots / entries as u64;
    let max_side = (photons as f64).sqrt().floor() as u64;
    max_side
        .min(groups_limit * WORKGROUP_SIDE as u64)
        .min(u16::MAX as u64) as u32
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
    grid: Grid,
    photon_pass: ComputePipeline,
    gather_pass: GatherPass,
    gather_constants: GatherConstants,
    gpu_sort: Option<GpuSort>,
    scene_buffer: Buffer,
    /// Aimed emission's cell table (a placeholder word when uniform).
    emit_cells: Vec<u32>,
    emit_buffer: Buffer,
    /// Pass 1 writes here (device-local).
    photons: Buffer,
    photon_download: Buffer,
    photon_upload: Buffer,
    /// The sorted map pass 2 reads in sorted and grid modes (device-local).
    sorted_photons: Buffer,
    /// Grid gather: cell c holds sorted slots [starts[c], starts[c + 1]).
    cell_starts: Buffer,
    cell_upload: Buffer,
    counters: Buffer,
    counters_readback: Buffer,
    image: StorageImage,
    image_readback: Buffer,
    gather_counts: Buffer,
    gather_counts_readback: Buffer,
    /// Progressive rendering: the sums over passes of the image and of the
    /// gather counts (device-local), and what adds a pass into them.
    accumulate: ComputePipeline,
    radiance_sum: Buffer,
    count_sum: Buffer,
    /// Passes added into the sums since `reset`, and what they add up to.
    passes: u32,
    /// The pass in progress, or the last one run.
    pass_index: u32,
    totals: PassTotals,
    timestamps: TimestampQueries,
    ctx: Arc<Context>,
}

/// What one pass of a progressive render reports as it ends.
#[derive(Clone, Debug)]
pub struct PassReport {
    /// Passes done, this one included.
    pub passes: u32,
    /// Photons emitted in all passes so far.
    pub photons_emitted: u64,
    /// The radius this pass gathered with, scene units.
    pub gather_radius: f32,
    /// The passes' own time so far (not the setup), ms.
    pub elapsed_ms: f64,
    pub timings: Timings,
}

/// Pass 1's results as the host sees them.
struct Traced {
    counts: [u32; 4],
    photon_pass_ms: f64,
    download_ms: f64,
    download_bytes: u64,
}

struct Sorted {
    /// Slots pass 2 reads: the stored count (CPU sort) or the whole map
    /// (GPU sort, sentinels last).
    count: u32,
    sort_ms: f64,
    host_copy_ms: f64,
    gpu_sort_ms: f64,
}

struct Gathered {
    upload_ms: f64,
    gather_ms: f64,
    stages: StageTimes,
    accumulate_ms: f64,
    upload_bytes: u64,
}

impl Renderer {
    pub fn new(ctx: &Arc<Context>, scene: &Scene, settings: &Settings) -> Result<Self> {
        settings.validate_for(ctx)?;
        check_scene_ranges(scene)?;
        let map_bytes = settings.photon_count() * PHOTON_BYTES;
        let entries_per_photon = settings.sorted_slots_per_photon();
        let sorted_bytes = map_bytes * entries_per_photon as u64;
        let image = StorageImage::new(ctx, "radiance", settings.width, settings.height)?;
        let image_bytes = image.byte_size();
        let pixel_count = settings.width as u64 * settings.height as u64;
        let storage = BufferUsage::STORAGE;
        let (src, dst) = (BufferUsage::TRANSFER_SRC, BufferUsage::TRANSFER_DST);
        let buffer = |name: &str, bytes: u64, usage: BufferUsage, kind: MemoryKind| {
            Buffer::new(ctx, name, bytes, usage, kind)
        };
        let mut gpu_scene = GpuScene::new(
            scene,
            settings.time,
            settings.width as f32 / settings.height as f32,
            settings.photon_count() as u32,
        )?;
        let emit_cells = match settings.emit {
            Emission::Aimed => gpu_scene.aim_emission(scene),
            Emission::Uniform => Vec::new(),
        };
        let gather_radius = settings.gather_radius_fraction * scene.size();
        let (lo, hi) = scene.bounds();
        let grid = Grid::for_radius(lo, hi, gather_radius);
        let table_bytes = if settings.gather == GatherMode::Grid {
            (grid.cell_count() as u64 + 1) * 4
        } else {
            16
        };
        if table_bytes / 4 > ctx.info().max_texel_buffer_elements {
            return Err(Error::InvalidSettings(format!(
                "the grid gather's {} cells are more than {} can index; use a larger --epsilon",
                grid.cell_count(),
                ctx.info().name
            )));
        }
        let rgba32 = TexelFormat::Rgba32Uint;
        let gpu_sort = (settings.sort == SortMode::Gpu)
            .then(|| GpuSort::new(ctx, settings.photon_count() as u32 * entries_per_photon))
            .transpose()?;
        let scene_count = |count: u32| {
            if settings.specialize_scene_counts {
                count
            } else {
                COUNT_FROM_SCENE
            }
        };
        let gather_constants = GatherConstants {
            scene_features: gpu_scene.features(),
            gather_mode: settings.gather as u32,
            kernel: settings.kernel as u32,
            output_kind: settings.output as u32,
            direct_from_photons: (settings.direct == DirectLight::Photons) as u32,
            trace_depth: settings.trace_depth,
            light_count: scene_count(gpu_scene.light_count),
            primitive_count: scene_count(gpu_scene.primitive_count),
            wave_count: scene_count(gpu_scene.wave_count),
        };
        let gather_pass = GatherPass::new(
            ctx,
            settings.pass2,
            (settings.width, settings.height),
            &gather_constants,
            storage_limit(ctx),
        )?;
        // Pass 1's three stamps, the upload's (or the sort's) one, pass 2's,
        // and the readback's.
        let timestamp_count = 4 + gather_pass.timestamp_count() + 1;
        let renderer = Self {
            settings: settings.clone(),
            gpu_scene,
            emitted_power: scene.emitted_power().into(),
            gather_radius,
            sort_axis: scene.sort_axis(),
            grid,
            photon_pass: ComputePipeline::new(
                ctx,
                "photon_trace",
                shaders::PHOTON_TRACE,
                &[
                    BindingKind::UniformBuffer,
                    BindingKind::StorageBuffer,
                    BindingKind::StorageBuffer,
                    BindingKind::StorageBuffer,
                    BindingKind::UniformTexelBuffer,
                ],
                std::mem::size_of::<PhotonPassParams>() as u32,
                &gather_constants.words(),
            )?,
            gather_pass,
            gather_constants,
            gpu_sort,
            // A uniform block, and texels for the arrays the shaders loop
            // over (glsl/scene.glsl).
            scene_buffer: Buffer::with_texel_view(
                ctx,
                "scene",
                std::mem::size_of::<GpuScene>() as u64,
                BufferUsage::UNIFORM | dst,
                rgba32,
            )?,
            emit_buffer: buffer(
                "emission cells",
                (emit_cells.len().max(1) * 4) as u64,
                storage | dst,
                MemoryKind::DeviceLocal,
            )?,
            emit_cells,
            // Texel views: pass 2 reads the maps and the cell table as
            // texels (glsl/photon_gather.glsl).
            photons: Buffer::with_texel_view(ctx, "photons", map_bytes, storage | src, rgba32)?,
            photon_download: buffer("photon download", map_bytes, dst, MemoryKind::Readback)?,
            photon_upload: buffer("photon upload", sorted_bytes, src, MemoryKind::Upload)?,
            // TRANSFER_SRC: `sorted_map` copies it out for inspection.
            sorted_photons: Buffer::with_texel_view(
                ctx,
                "sorted photons",
                sorted_bytes,
                storage | src | dst,
                rgba32,
            )?,
            cell_starts: Buffer::with_texel_view(
                ctx,
                "cell starts",
                table_bytes,
                storage | src | dst,
                TexelFormat::R32Uint,
            )?,
            cell_upload: buffer("cell starts upload", table_bytes, src, MemoryKind::Upload)?,
            counters: buffer(
                "photon counters",
                COUNTER_BYTES,
                storage | src | dst,
                MemoryKind::DeviceLocal,
            )?,
            counters_readback: buffer(
                "photon counters readback",
                COUNTER_BYTES,
                dst,
                MemoryKind::Readback,
            )?,
            image_readback: buffer(
                "radiance readback",
                image.byte_size(),
                dst,
                MemoryKind::Readback,
            )?,
            image,
            gather_counts: buffer(
                "gather counts",
                pixel_count * GATHER_COUNT_BYTES,
                storage | src | dst,
                MemoryKind::DeviceLocal,
            )?,
            gather_counts_readback: buffer(
                "gather counts readback",
                pixel_count * GATHER_COUNT_BYTES,
                dst,
                MemoryKind::Readback,
            )?,
            accumulate: ComputePipeline::new(
                ctx,
                "accumulate",
                shaders::ACCUMULATE,
                &[
                    BindingKind::StorageImage,
                    BindingKind::StorageBuffer,
                    BindingKind::StorageBuffer,
                    BindingKind::StorageBuffer,
                ],
                std::mem::size_of::<AccumulateParams>() as u32,
                &[],
            )?,
            radiance_sum: buffer(
                "radiance sum",
                image_bytes,
                storage | src,
                MemoryKind::DeviceLocal,
            )?,
            count_sum: buffer(
                "gather count sum",
                pixel_count * GATHER_COUNT_BYTES,
                storage | src,
                MemoryKind::DeviceLocal,
            )?,
            passes: 0,
            pass_index: 0,
            totals: PassTotals::default(),
            timestamps: TimestampQueries::new(ctx, timestamp_count)?,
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

    /// Bands of image rows pass 2 takes (staged; the fused kernel: 1).
    pub fn pass2_band_count(&self) -> u32 {
        self.gather_pass.band_count()
    }

    /// The cell grid of the grid gather.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Renders one frame, reading like the method: a one-pass image.
    pub fn render(&mut self) -> Result<Frame> {
        self.render_passes(Budget::passes(1), |_| true)
    }

    /// A progressive render: passes until `budget` is spent or `on_pass`
    /// (told of each pass as it ends) returns false; the image is their
    /// mean.
    pub fn render_passes(
        &mut self,
        budget: Budget,
        mut on_pass: impl FnMut(&PassReport) -> bool,
    ) -> Result<Frame> {
        let start = Instant::now();
        self.reset();
        loop {
            let elapsed_s = start.elapsed().as_secs_f64();
            if !budget.allows_another(self.passes, elapsed_s, self.mean_pass_seconds()) {
                break;
            }
            let report = self.add_pass()?;
            if !on_pass(&report) {
                break;
            }
        }
        self.frame()
    }

    /// Starts a new progressive image: the next pass is pass 0.
    pub fn reset(&mut self) {
        self.passes = 0;
        self.pass_index = 0;
        self.totals = PassTotals::default();
    }

    /// Passes added since `reset`.
    pub fn passes(&self) -> u32 {
        self.passes
    }

    /// The mean wall time of the passes since `reset`, s (0 before any).
    pub fn mean_pass_seconds(&self) -> f64 {
        self.totals.timings.total / 1e3 / self.passes.max(1) as f64
    }

    /// Runs the next pass (a fresh photon map, a fresh camera sample in
    /// every pixel, the next radius) and adds it into the sums on the
    /// device; nothing is read back but the photon counters.
    pub fn add_pass(&mut self) -> Result<PassReport> {
        let pass_start = Instant::now();
        self.pass_index = self.passes;
        let s = self.settings.clone();
        let (traced, sorted, gathered) = match (s.gather, s.sort) {
            (GatherMode::Naive, _) => {
                let traced = self.trace_photons(false)?;
                (traced, None, self.gather(None)?)
            }
            (_, SortMode::Cpu) => {
                let traced = self.trace_photons(true)?;
                let sorted = self.sort_on_cpu()?;
                let gathered = self.gather(Some(&sorted))?;
                (traced, Some(sorted), gathered)
            }
            (_, SortMode::Gpu) => {
                let (traced, sorted, gathered) = self.frame_on_device()?;
                (traced, Some(sorted), gathered)
            }
        };
        let timings = Timings {
            photon_pass: traced.photon_pass_ms,
            download: traced.download_ms,
            sort: sorted.as_ref().map_or(0.0, |s| s.sort_ms),
            host_copy: sorted.as_ref().map_or(0.0, |s| s.host_copy_ms),
            gpu_sort: sorted.as_ref().map_or(0.0, |s| s.gpu_sort_ms),
            upload: gathered.upload_ms,
            gather: gathered.gather_ms,
            gather_walk: gathered.stages.walk,
            gather_direct: gathered.stages.direct,
            gather_photons: gathered.stages.photons,
            gather_resolve: gathered.stages.resolve,
            accumulate: gathered.accumulate_ms,
            readback: 0.0,
            total: ms_since(pass_start),
        };
        let t = &mut self.totals;
        for (total, &n) in t.fates.iter_mut().zip(&traced.counts) {
            *total += n as u64;
        }
        t.timings = t.timings.plus(&timings);
        t.download_bytes += traced.download_bytes;
        t.upload_bytes += gathered.upload_bytes;
        let elapsed_ms = t.timings.total;
        self.passes += 1;
        Ok(PassReport {
            passes: self.passes,
            photons_emitted: self.passes as u64 * s.photon_count(),
            gather_radius: self.pass_gather_radius(),
            elapsed_ms,
            timings,
        })
    }

    /// The mean of the passes so far (at least one), read back from the
    /// sums on the device, with what they cost.
    pub fn frame(&self) -> Result<Frame> {
        assert!(self.passes > 0, "Renderer::frame before any pass");
        let start = Instant::now();
        let readback_ms = self.read_back_sums()?;
        let sums = self.image_readback.read_vec::<[f32; 4]>()?;
        let counts = self.gather_counts_readback.read_vec::<[u32; 4]>()?;
        let passes = self.passes;
        let inverse = 1.0 / passes as f32;
        let radiance = if passes == 1 {
            sums
        } else {
            sums.iter().map(|p| p.map(|c| c * inverse)).collect()
        };
        let (visited, queries, contributing) =
            counts.iter().fold((0u64, 0u64, 0u64), |(v, q, c), n| {
                (v + n[0] as u64, q + n[1] as u64, c + n[2] as u64)
            });
        // Every pass marks each pixel it finishes PIXEL_DONE, so a pixel
        // whose marks do not add up to the passes was cut short in one (or
        // never reached: its pass left 0).
        let cut_short = counts
            .iter()
            .filter(|n| n[3] != PIXEL_DONE * passes)
            .count();
        self.check_loop_limit(
            "gather",
            cut_short,
            "use a smaller photon map, a lower --depth, or --gather sorted/grid instead of naive",
        )?;
        let mut total = self.totals.timings.clone();
        total.readback = readback_ms;
        total.total += ms_since(start);
        let mut mean = total.scaled(1.0 / passes as f64);
        mean.readback = readback_ms;
        Ok(Frame {
            width: self.settings.width,
            height: self.settings.height,
            radiance,
            stats: self.stats(mean, total, (visited, queries, contributing)),
        })
    }

    /// What the passes so far report.
    fn stats(&self, mean: Timings, total: Timings, gather: (u64, u64, u64)) -> Stats {
        let s = &self.settings;
        let (visited, queries, contributing) = gather;
        let per_query = |n: u64| n as f64 / queries.max(1) as f64;
        let emitted = self.passes as u64 * s.photon_count();
        let fates = self.totals.fates;
        let info = self.ctx.info();
        Stats {
            device: info.name.clone(),
            driver: info.driver.clone(),
            settings: SettingsStats {
                photon_map_side: s.photon_map_side,
                width: s.width,
                height: s.height,
                trace_depth: s.trace_depth,
                gather: s.gather.name(),
                sort: s.sort.name(),
                emit: s.emit.name(),
                kernel: s.kernel.name(),
                output: s.output.name(),
                direct: s.direct.name(),
                pass2: s.pass2.name(),
                gather_radius: self.gather_radius,
                gather_radius_fraction: s.gather_radius_fraction,
                sort_axis: self.sort_axis,
                grid_cells: self.grid.dims.into(),
                seed: s.seed,
                time: s.time,
            },
            photons: PhotonStats {
                emitted,
                stored: fates[0],
                escaped: fates[1],
                direct: fates[2],
                exhausted: fates[3],
                emitted_power: self.emitted_power,
                stored_fraction: fates[0] as f64 / emitted as f64,
            },
            gather: GatherStats {
                mode: s.gather.name(),
                queries,
                visited,
                contributing,
                visited_per_query_mean: per_query(visited),
                contributing_per_query_mean: per_query(contributing),
            },
            transfer: TransferStats {
                download_bytes: self.totals.download_bytes,
                upload_bytes: self.totals.upload_bytes,
                readback_bytes: self.radiance_sum.size() + self.count_sum.size(),
            },
            progressive: ProgressiveStats {
                passes: self.passes,
                alpha: s.alpha,
                final_gather_radius: self.pass_gather_radius(),
            },
            timings_ms: mean,
            timings_total_ms: total,
        }
    }

    /// The gather radius of the pass in progress (or the last one run).
    pub fn pass_gather_radius(&self) -> f32 {
        pass_radius(self.gather_radius, self.settings.alpha, self.pass_index)
    }

    /// The sums over passes into readback staging; returns its GPU time.
    fn read_back_sums(&self) -> Result<f64> {
        let q = &self.timestamps;
        self.ctx.submit_and_wait(|rec| {
            rec.reset_queries(q);
            rec.timestamp(q, 0);
            rec.barrier(&[
                Barrier::buffer(
                    &self.radiance_sum,
                    Access::ComputeShaderWrite,
                    Access::TransferRead,
                ),
                Barrier::buffer(
                    &self.count_sum,
                    Access::ComputeShaderWrite,
                    Access::TransferRead,
                ),
            ]);
            rec.copy_buffer(
                &self.radiance_sum,
                &self.image_readback,
                self.radiance_sum.size(),
            );
            rec.copy_buffer(
                &self.count_sum,
                &self.gather_counts_readback,
                self.count_sum.size(),
            );
            rec.barrier(&[Barrier::memory(Access::TransferWrite, Access::HostRead)]);
            rec.timestamp(q, 1);
            Ok(())
        })?;
        let ticks = q.read_ticks(2)?;
        Ok(q.elapsed_ms(ticks[0], ticks[1]))
    }

    /// The unsorted photon map as pass 1 of the last frame left it (for
    /// inspection and tests; a separate copy, not part of a frame).
    pub fn photon_map(&self) -> Result<Vec<Photon>> {
        self.copy_out(&self.photons)
    }

    /// The map pass 2 of the last frame read (sorted and grid modes): the
    /// sorted photons, as many slots as it read.
    pub fn sorted_map(&self) -> Result<Vec<Photon>> {
        self.copy_out(&self.sorted_photons)
    }

    /// The grid gather's cell table of the last frame.
    pub fn cell_starts(&self) -> Result<Vec<u32>> {
        self.copy_out(&self.cell_starts)
    }

    /// A device-local buffer copied out through its own readback buffer, so
    /// the frame's staging (which `downloaded_map` reads) is left as it was.
    fn copy_out<T: bytemuck::Pod>(&self, buffer: &Buffer) -> Result<Vec<T>> {
        let bytes = buffer.size();
        let readback = Buffer::new(
            &self.ctx,
            "inspection readback",
            bytes,
            BufferUsage::TRANSFER_DST,
            MemoryKind::Readback,
        )?;
        self.ctx.submit_and_wait(|rec| {
            rec.barrier(&[Barrier::memory(
                Access::ComputeShaderWrite,
                Access::TransferRead,
            )]);
            rec.copy_buffer(buffer, &readback, bytes);
            rec.barrier(&[Barrier::memory(Access::TransferWrite, Access::HostRead)]);
            Ok(())
        })?;
        Ok(readback.read_vec()?)
    }

    /// The map as the last CPU-sorted frame downloaded it, unsorted (what the
    /// CPU sort received); for measuring other sorts on the same data.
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
            seed: pass_seed(self.settings.seed, self.pass_index),
            max_bounces: self.settings.max_bounces,
            store_direct: (self.settings.direct == DirectLight::Photons) as u32,
            loop_probe: LOOP_PROBE,
            _pad0: 0,
            _pad1: 0,
            _pad2: 0,
        }
    }

    /// Pass 2's push constants for a gather over `photon_count` slots.
    pub fn gather_params(&self, photon_count: u32) -> GatherParams {
        let s = &self.settings;
        GatherParams {
            width: s.width,
            height: s.height,
            photon_count,
            sort_axis: self.sort_axis,
            gather_radius: self.pass_gather_radius(),
            loop_probe: LOOP_PROBE,
            band_first_row: 0,
            band_rows: s.height,
            grid_min: self.grid.min.into(),
            grid_reach: self.grid.reach,
            cell_size: self.grid.cell_size.into(),
            inv_cell_size: self.grid.inv_cell_size.into(),
            grid_dims: self.grid.dims.into(),
            pass_index: self.pass_index,
            pass_seed: pass_seed(s.seed, self.pass_index),
            seed: s.seed,
        }
    }

    /// Pass 2's specialization: the scene's features and the modes.
    pub fn gather_constants(&self) -> GatherConstants {
        self.gather_constants
    }

    fn sort_key(&self) -> SortKey {
        match self.settings.gather {
            GatherMode::Grid => SortKey::Cell(self.grid),
            _ => SortKey::Coordinate {
                axis: self.sort_axis,
            },
        }
    }

    /// The aimed-emission cell table the photon pass reads (empty: uniform).
    pub fn emit_cells(&self) -> &[u32] {
        &self.emit_cells
    }

    /// The scene and the emission table, once, before any frame.
    fn upload_scene(&self) -> Result<()> {
        let scene_bytes = std::mem::size_of::<GpuScene>() as u64;
        let cells: Vec<u32> = if self.emit_cells.is_empty() {
            vec![0]
        } else {
            self.emit_cells.clone()
        };
        let cell_bytes = cells.len() as u64 * 4;
        let mut staging = Buffer::new(
            &self.ctx,
            "scene upload",
            scene_bytes + cell_bytes,
            BufferUsage::TRANSFER_SRC,
            MemoryKind::Upload,
        )?;
        let mut bytes = bytemuck::bytes_of(&self.gpu_scene).to_vec();
        bytes.extend_from_slice(bytemuck::cast_slice(&cells));
        staging.write(&bytes)?;
        self.ctx.submit_and_wait(|rec| {
            rec.copy_buffer(&staging, &self.scene_buffer, scene_bytes);
            rec.copy_buffer_region(&staging, scene_bytes, &self.emit_buffer, 0, cell_bytes);
            rec.barrier(&[Barrier::memory(
                Access::TransferWrite,
                Access::ComputeShaderRead,
            )]);
            Ok(())
        })?;
        Ok(())
    }

    /// Pass 1: clear the counters, trace, and make the map and the counters
    /// ready for transfer reads.
    fn record_photon_pass(&self, rec: &mut Recorder<'_>) {
        let side = self.settings.photon_map_side;
        let params = self.photon_pass_params();
        rec.fill_buffer(&self.counters, 0);
        rec.barrier(&[
            Barrier::buffer(
                &self.counters,
                Access::TransferWrite,
                Access::ComputeShaderWrite,
            ),
            // The previous frame's reads of the map (its copy or its sort)
            // finish before this frame overwrites it.
            Barrier::buffer(
                &self.photons,
                Access::TransferRead,
                Access::ComputeShaderWrite,
            ),
        ]);
        rec.bind(
            &self.photon_pass,
            &[
                Binding::Buffer(&self.scene_buffer),
                Binding::Buffer(&self.photons),
                Binding::Buffer(&self.counters),
                Binding::Buffer(&self.emit_buffer),
                Binding::Texels(&self.scene_buffer),
            ],
            bytemuck::bytes_of(&params),
        );
        let groups = side.div_ceil(WORKGROUP_SIDE);
        rec.dispatch(groups, groups, 1);
    }

    /// The counters (and, for the CPU sort, the map) into host-visible
    /// staging.
    fn record_download(&self, rec: &mut Recorder<'_>, map: bool) {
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
        if map {
            rec.copy_buffer(&self.photons, &self.photon_download, self.photons.size());
        }
        rec.copy_buffer(&self.counters, &self.counters_readback, COUNTER_BYTES);
        rec.barrier(&[Barrier::memory(Access::TransferWrite, Access::HostRead)]);
    }

    /// Pass 2 over `map`, and its image and gather counts added into the
    /// sums over passes. Timestamps `first ..` (after each stage of each
    /// band, see `GatherPass::record`) and one after the sums; `first - 1`
    /// must have been written just before.
    fn record_gather(&self, rec: &mut Recorder<'_>, map: &Buffer, photon_count: u32, first: u32) {
        let q = &self.timestamps;
        rec.fill_buffer(&self.gather_counts, 0);
        rec.barrier(&[
            Barrier::image(&self.image, Access::Nothing, Access::ComputeShaderWrite),
            Barrier::buffer(
                &self.gather_counts,
                Access::TransferWrite,
                Access::ComputeShaderWrite,
            ),
        ]);
        let targets = GatherTargets {
            scene: &self.scene_buffer,
            map,
            cell_starts: &self.cell_starts,
            image: &self.image,
            gather_counts: &self.gather_counts,
        };
        self.gather_pass
            .record(rec, &targets, &self.gather_params(photon_count), q, first);
        let accumulated = first + self.gather_pass.timestamp_count();
        rec.barrier(&[
            Barrier::image(
                &self.image,
                Access::ComputeShaderWrite,
                Access::ComputeShaderRead,
            ),
            Barrier::buffer(
                &self.gather_counts,
                Access::ComputeShaderWrite,
                Access::ComputeShaderRead,
            ),
            // The last pass's sums (or a snapshot's copy of them) first.
            Barrier::buffer(
                &self.radiance_sum,
                Access::ComputeShaderWrite,
                Access::ComputeShaderWrite,
            ),
            Barrier::buffer(
                &self.count_sum,
                Access::ComputeShaderWrite,
                Access::ComputeShaderWrite,
            ),
            Barrier::buffer(
                &self.radiance_sum,
                Access::TransferRead,
                Access::ComputeShaderWrite,
            ),
            Barrier::buffer(
                &self.count_sum,
                Access::TransferRead,
                Access::ComputeShaderWrite,
            ),
        ]);
        let (width, height) = (self.settings.width, self.settings.height);
        let params = AccumulateParams {
            width,
            height,
            first_pass: (self.passes == 0) as u32,
            _pad0: 0,
        };
        rec.bind(
            &self.accumulate,
            &[
                Binding::Image(&self.image),
                Binding::Buffer(&self.gather_counts),
                Binding::Buffer(&self.radiance_sum),
                Binding::Buffer(&self.count_sum),
            ],
            bytemuck::bytes_of(&params),
        );
        rec.dispatch(
            width.div_ceil(WORKGROUP_SIDE),
            height.div_ceil(WORKGROUP_SIDE),
            1,
        );
        rec.timestamp(q, accumulated);
    }

    /// Pass 2's times from the ticks of a frame whose gather stamps start at
    /// `first`.
    fn gathered_times(&self, ticks: &[u64], first: u32) -> (f64, StageTimes, f64) {
        let q = &self.timestamps;
        let accumulated = (first + self.gather_pass.timestamp_count()) as usize;
        let stages = self.gather_pass.stage_times(q, ticks, first);
        let gather_ms = q.elapsed_ms(ticks[first as usize - 1], ticks[accumulated - 1]);
        let accumulate_ms = q.elapsed_ms(ticks[accumulated - 1], ticks[accumulated]);
        (gather_ms, stages, accumulate_ms)
    }

    /// Pass 1, then the download of the counters (and of the map, for the
    /// CPU sort) into host-visible staging. One submission.
    fn trace_photons(&self, download: bool) -> Result<Traced> {
        let q = &self.timestamps;
        self.ctx.submit_and_wait(|rec| {
            rec.reset_queries(q);
            rec.timestamp(q, 0);
            self.record_photon_pass(rec);
            rec.timestamp(q, 1);
            self.record_download(rec, download);
            rec.timestamp(q, 2);
            Ok(())
        })?;
        let ticks = q.read_ticks(3)?;
        Ok(Traced {
            counts: self.read_counters()?,
            photon_pass_ms: q.elapsed_ms(ticks[0], ticks[1]),
            download_ms: if download {
                q.elapsed_ms(ticks[1], ticks[2])
            } else {
                0.0
            },
            download_bytes: if download { self.photons.size() } else { 0 },
        })
    }

    /// The photon fates [stored, escaped, direct, exhausted]; an error if
    /// the device's loop limit cut any photon's trace short.
    fn read_counters(&self) -> Result<[u32; 4]> {
        let c = self.counters_readback.read_vec::<u32>()?;
        // Every photon ends with exactly one fate. One with none was cut off
        // before it could say so, which the shader's own probe cannot see
        // (llvmpipe may leave the rest of the invocation masked off).
        let fates: u64 = c[..4].iter().map(|&n| n as u64).sum();
        let missing = self.settings.photon_count().saturating_sub(fates);
        self.check_loop_limit(
            "photon",
            c[PHOTON_COUNTERS - 1] as usize + missing as usize,
            "use fewer bounces or fewer waves",
        )?;
        Ok([c[0], c[1], c[2], c[3]])
    }

    /// `Error::LoopLimit` if a pass reported invocations whose loops the
    /// device ended early (see `loop_limit_reached` in the shaders).
    fn check_loop_limit(
        &self,
        pass: &'static str,
        invocations: usize,
        fix: &'static str,
    ) -> Result<()> {
        if invocations == 0 {
            return Ok(());
        }
        Err(Error::LoopLimit {
            device: self.ctx.info().name.clone(),
            pass,
            invocations,
            fix,
        })
    }

    /// The CPU step: read the downloaded map, sort it (by the axis of largest
    /// extent, or by grid cell), and write the stored photons (and the cell
    /// table) into upload staging.
    fn sort_on_cpu(&mut self) -> Result<Sorted> {
        let start = Instant::now();
        let mut map: Vec<Photon> = self.photon_download.read_vec()?;
        let copied_out = start.elapsed();
        let start = Instant::now();
        let (stored, table) = if self.settings.gather == GatherMode::Grid {
            let (sorted, starts) = self.grid.sort_into_cells(&map);
            map = sorted;
            (map.len(), Some(starts))
        } else {
            (sort_photon_map(&mut map, self.sort_axis as usize), None)
        };
        let sort_ms = ms_since(start);
        let start = Instant::now();
        self.photon_upload.write(&map[..stored])?;
        if let Some(table) = &table {
            self.cell_upload.write(table)?;
        }
        let host_copy_ms = (copied_out + start.elapsed()).as_secs_f64() * 1e3;
        Ok(Sorted {
            count: stored as u32,
            sort_ms,
            host_copy_ms,
            gpu_sort_ms: 0.0,
        })
    }

    /// Upload of the CPU-sorted map (if any), pass 2, and the readback of the
    /// image and the per-pixel gather counts. One submission.
    fn gather(&self, sorted: Option<&Sorted>) -> Result<Gathered> {
        let (map, photon_count) = match sorted {
            Some(s) => (&self.sorted_photons, s.count),
            None => (&self.photons, self.settings.photon_count() as u32),
        };
        let grid = self.settings.gather == GatherMode::Grid;
        let photon_bytes = sorted.map_or(0, |s| s.count as u64 * PHOTON_BYTES);
        let table_bytes = if grid && sorted.is_some() {
            self.cell_starts.size()
        } else {
            0
        };
        let q = &self.timestamps;
        self.ctx.submit_and_wait(|rec| {
            rec.reset_queries(q);
            rec.timestamp(q, 0);
            if sorted.is_some() {
                // The previous frame's gather read these; then the upload.
                rec.barrier(&[Barrier::memory(
                    Access::ComputeShaderRead,
                    Access::TransferWrite,
                )]);
                rec.copy_buffer(&self.photon_upload, &self.sorted_photons, photon_bytes);
                if table_bytes > 0 {
                    rec.copy_buffer(&self.cell_upload, &self.cell_starts, table_bytes);
                }
                rec.barrier(&[Barrier::memory(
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
            self.record_gather(rec, map, photon_count, 2);
            Ok(())
        })?;
        let ticks = q.read_ticks(2 + self.gather_pass.timestamp_count() + 1)?;
        let (gather_ms, stages, accumulate_ms) = self.gathered_times(&ticks, 2);
        Ok(Gathered {
            upload_ms: q.elapsed_ms(ticks[0], ticks[1]),
            gather_ms,
            stages,
            accumulate_ms,
            upload_bytes: photon_bytes + table_bytes,
        })
    }

    /// The GPU-resident frame: photon pass → radix sort (→ cell table) →
    /// gather → readback of the image, in one submission; only the counters
    /// and the image come back.
    fn frame_on_device(&self) -> Result<(Traced, Sorted, Gathered)> {
        let sort = self.gpu_sort.as_ref().expect("GPU sort pipelines");
        let count = self.settings.photon_count() as u32;
        let key = self.sort_key();
        let q = &self.timestamps;
        self.ctx.submit_and_wait(|rec| {
            rec.reset_queries(q);
            rec.timestamp(q, 0);
            // The previous frame's gather read the sorted map and the table.
            rec.barrier(&[Barrier::memory(
                Access::ComputeShaderRead,
                Access::ComputeShaderWrite,
            )]);
            self.record_photon_pass(rec);
            rec.timestamp(q, 1);
            sort.record(
                rec,
                &self.photons,
                count,
                &key,
                &self.sorted_photons,
                &self.cell_starts,
            );
            rec.barrier(&[Barrier::memory(
                Access::ComputeShaderWrite,
                Access::ComputeShaderRead,
            )]);
            rec.timestamp(q, 2);
            // Every slot: sentinels sort last and are never within ε.
            self.record_gather(rec, &self.sorted_photons, count, 3);
            self.record_download(rec, false);
            Ok(())
        })?;
        let ticks = q.read_ticks(3 + self.gather_pass.timestamp_count() + 1)?;
        let (gather_ms, stages, accumulate_ms) = self.gathered_times(&ticks, 3);
        Ok((
            Traced {
                counts: self.read_counters()?,
                photon_pass_ms: q.elapsed_ms(ticks[0], ticks[1]),
                download_ms: 0.0,
                download_bytes: 0,
            },
            Sorted {
                count,
                sort_ms: 0.0,
                host_copy_ms: 0.0,
                gpu_sort_ms: q.elapsed_ms(ticks[1], ticks[2]),
            },
            Gathered {
                upload_ms: 0.0,
                gather_ms,
                stages,
                accumulate_ms,
                upload_bytes: 0,
            },
        ))
    }
}

/// What the renderer derives from a scene stays within f32: its extent,
/// and the power its lights emit.
fn check_scene_ranges(scene: &Scene) -> Result<()> {
    let (lo, hi) = scene.bounds();
    let size = scene.size();
    if !(lo.is_finite() && hi.is_finite() && (1.0e-5..=1.0e6).contains(&size)) {
        return Err(Error::InvalidSettings(format!(
            "the scene spans {}; keep its objects within 0.00001 to 1000000 m (coordinates within ±100000)",
            crate::scene::file::shown(size as f64)
        )));
    }
    let power = scene.emitted_power();
    if !(power.is_finite() && power.min_element() >= 0.0 && power.max_element() < 1.0e30) {
        return Err(Error::InvalidSettings(
            "the lights' total power is out of range; give them powers up to 100000 W".into(),
        ));
    }
    Ok(())
}

fn ms_since(start: Instant) -> f64 {
    start.elapsed().as_secs_f64() * 1e3
}
