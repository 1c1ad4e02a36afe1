//! A render, pass by pass: trace photons → download → sort (CPU) → upload →
//! gather ray trace → add into the sums; or, with the GPU sort, trace → sort
//! → gather → sums on the device. Each stage is a call, each is timed.
//!
//! - `settings`: what is asked for and its checks against the ranges
//!   (`crate::limits`) and the device; the modes are `crate::modes`;
//! - `Renderer` (here): the pipelines and buffers of one scene and settings;
//! - `stages`: one pass's stages; `gather_pass`: pass 2, fused or staged;
//! - `progressive`: passes, their radii and seeds, the sums read back;
//!   `sppm`: the per-pixel statistics' host side;
//! - `stats`: what a frame reports; `inspect`: what tests look into.
//!
//! The push constants and records shared with the shaders are `crate::abi`'s.

mod buffers;
pub mod film;
mod gather_pass;
mod inspect;
pub mod progressive;
mod settings;
pub mod splat;
pub mod sppm;
mod stages;
mod stats;
pub mod water_sim;

use buffers::{ImageBuffers, MapBuffers, COUNTER_BYTES, PHOTON_COUNTERS};
use gather_pass::{GatherPass, GatherTargets, StageTimes};

use crate::abi::PIXEL_DONE;
pub use crate::limits::{
    MAX_GATHER_RADIUS_FRACTION, MAX_IMAGE_SIDE, MAX_TIME, MIN_GATHER_RADIUS_FRACTION,
};
pub use crate::modes::{
    DirectLight, Emission, Estimator, GatherMode, Kernel, ModeName, Output, Pass2, SortMode, Splat,
};
pub use crate::settings::{
    help_with_default, ImageSize, RenderOverrides, Seed, SettingValue, Settings,
};
pub use progressive::{Budget, Part, DEFAULT_ALPHA};
pub use settings::max_photon_map_side;
use settings::{check_scene_ranges, storage_limit, PHOTON_BYTES, WORKGROUP_SIDE};
pub use stats::{
    GatherStats, PhotonStats, ProgressiveStats, RadiusSpread, SettingsStats, Stats, Timings,
    TransferStats,
};

use progressive::{pass_seed, PassTotals};

use crate::abi::{
    AccumulateParams, GatherConstants, GatherParams, PhotonPassParams, SplatParams, LINEAR_GROUP,
};
use crate::error::{Error, Result};
use crate::gpu::{
    Access, Barrier, Binding, Buffer, BufferUsage, ComputePipeline, Context, MemoryKind, Recorder,
    TexelFormat, TimestampQueries,
};
use crate::photon::radix::{GpuSort, SortKey};
use crate::photon::{sort_photon_map, Grid, Photon};
use crate::scene::{GpuScene, Scene};
use crate::shaders;

/// A count constant's default: the shaders read the count from the scene.
const COUNT_FROM_SCENE: u32 = u32::MAX;

/// The probe loop's iteration count (`loop_probe` in both passes' push
/// constants): any count the compiler cannot see; 2 costs least.
const LOOP_PROBE: u32 = 2;
use std::sync::Arc;
use std::time::Instant;

/// The CPU grid sort's output, kept from pass to pass so that no pass
/// allocates (or page-faults) it anew, and the threads it runs on.
struct HostSort {
    sorted: Vec<Photon>,
    starts: Vec<u32>,
    threads: usize,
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
    /// The scene's water, whose waves `set_time` moves.
    water: Option<crate::scene::Water>,
    /// The simulated water, stepped by `set_time`.
    water_sim: Option<water_sim::WaterSim>,
    /// What the passes bind as the water grid without a simulation.
    no_water_grid: Buffer,
    /// The meshes' BVH nodes, triangles and normals, then the sky maps
    /// (`scene::assets::pack`; one zero texel without either), uploaded once.
    assets: Buffer,
    emitted_power: [f32; 3],
    gather_radius: f32,
    sort_axis: u32,
    /// The grid of the pass in progress (or the last one run), made for the
    /// pass's gather radius (`pass_gather_radius`) over `grid_bounds`, of
    /// at most `max_grid_cells` cells (what the cell table holds).
    grid: Grid,
    grid_bounds: (glam::Vec3, glam::Vec3),
    max_grid_cells: u64,
    /// sppm: the largest pixel radius after the last pass (0: none known),
    /// and the bound the pass in progress (or the last one run) took.
    largest_radius: f32,
    sppm_bound: f32,
    photon_pass: ComputePipeline,
    gather_pass: GatherPass,
    gather_constants: GatherConstants,
    gpu_sort: Option<GpuSort>,
    scene_buffer: Buffer,
    /// Aimed emission's cell table (a placeholder word when uniform).
    emit_cells: Vec<u32>,
    emit_buffer: Buffer,
    /// Host-visible staging for the scene and the table, made once: every
    /// `set_time` writes the moved scene through it.
    scene_staging: Buffer,
    map: MapBuffers,
    frame: ImageBuffers,
    /// Adds a pass into the frame's sums.
    accumulate: ComputePipeline,
    /// Light tracing's binning (glsl/splat.comp), with `Splat::Direct`.
    splat: Option<ComputePipeline>,
    /// The fixed point light tracing bins power in.
    quanta_per_watt: f32,
    /// The viewer's tone mapping (glsl/display.comp) and its light-tracing
    /// weights (glsl/splat_weights.comp), made on first use.
    display: Option<(ComputePipeline, ComputePipeline)>,
    /// The CPU sort's vectors, kept between passes, and its threads.
    host_sort: HostSort,
    /// Why the map is sorted where it is (the stats say it).
    sort_rule: &'static str,
    /// Passes added into the sums since `reset`, and what they add up to.
    passes: u32,
    /// The pass in progress, or the last one run.
    pass_index: u32,
    /// Which passes this render runs: offset + stride × i (`set_part`).
    part: Part,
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

impl Renderer {
    pub fn new(ctx: &Arc<Context>, scene: &Scene, settings: &Settings) -> Result<Self> {
        settings.validate_for(ctx)?;
        check_scene_ranges(scene)?;
        // The sort `auto` stands for on this device; from here on the
        // settings name cpu or gpu.
        let (sort, sort_rule) = match settings.gather {
            GatherMode::Naive => (SortMode::Cpu, "the naive gather sorts nothing"),
            _ => settings.sort.resolve(ctx.info().cpu_device),
        };
        let resolved = Settings {
            sort,
            ..settings.clone()
        };
        let settings = &resolved;
        let map_bytes = settings.photon_count() * PHOTON_BYTES;
        let (gpu_scene, emit_cells) = device_scene(scene, settings)?;
        let gather_radius = settings.gather_radius_fraction * scene.size();
        let (lo, hi) = scene.photon_bounds();
        let grid = Grid::for_radius(lo, hi, gather_radius);
        let max_grid_cells = max_grid_cells(ctx, settings, &grid)?;
        let map = MapBuffers::new(ctx, map_bytes, cell_table_bytes(settings, max_grid_cells))?;
        let gpu_sort = (settings.sort == SortMode::Gpu)
            .then(|| GpuSort::new(ctx, settings.photon_count() as u32))
            .transpose()?;
        let gather_constants = gather_constants(settings, &gpu_scene);
        let gather_pass = GatherPass::new(
            ctx,
            settings.pass2,
            (settings.size.width, settings.size.height),
            &gather_constants,
            storage_limit(ctx),
        )?;
        // Pass 1's three stamps, the upload's (or the sort's) one, pass 2's,
        // and the readback's.
        let timestamp_count = stages::timestamp_capacity(&gather_pass);
        let (water_sim, no_water_grid) = water_grids(ctx, scene, settings)?;
        let assets = asset_buffer(ctx, scene)?;
        let (emit_buffer, scene_staging) = emission_buffers(ctx, emit_cells.len())?;
        let mut renderer = Self {
            settings: settings.clone(),
            water: scene.water.clone(),
            water_sim,
            no_water_grid,
            assets,
            emitted_power: scene.emitted_power().into(),
            gather_radius,
            sort_axis: scene.sort_axis(),
            grid,
            grid_bounds: (lo, hi),
            max_grid_cells,
            largest_radius: 0.0,
            sppm_bound: gather_radius,
            photon_pass: ComputePipeline::new(
                ctx,
                "photon_trace",
                shaders::PHOTON_TRACE,
                gather_constants.words(),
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
                BufferUsage::UNIFORM | BufferUsage::TRANSFER_DST,
                TexelFormat::Rgba32Uint,
            )?,
            emit_buffer,
            scene_staging,
            gpu_scene,
            emit_cells,
            map,
            frame: ImageBuffers::new(
                ctx,
                settings.size.width,
                settings.size.height,
                settings.estimator == Estimator::Sppm,
                settings.splat == Splat::Direct,
            )?,
            accumulate: ComputePipeline::new(ctx, "accumulate", shaders::ACCUMULATE, &[])?,
            splat: (settings.splat == Splat::Direct)
                .then(|| ComputePipeline::new(ctx, "splat", shaders::SPLAT, &[]))
                .transpose()?,
            quanta_per_watt: splat::quanta_per_watt(scene.emitted_power(), settings.photon_count()),
            display: None,
            sort_rule,
            host_sort: HostSort {
                sorted: Vec::new(),
                starts: Vec::new(),
                threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
            },
            passes: 0,
            pass_index: 0,
            part: Part::WHOLE,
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

    /// Moves the scene to `time` (s) for the passes from the next on: the
    /// waves' phases, as `Renderer::new` at that time would set them. The
    /// seed stays, so every frame of an animation traces the same photon
    /// sequence and what does not move does not flicker.
    pub fn set_time(&mut self, time: f32) -> Result<()> {
        if !time.is_finite() || time.abs() > MAX_TIME {
            return Err(Error::InvalidSettings(format!(
                "time {time} is out of range; use a time within ±{MAX_TIME} s"
            )));
        }
        self.settings.time = time;
        if let Some(sim) = &mut self.water_sim {
            sim.advance_to(time)?;
        }
        if let Some(water) = &self.water {
            for (g, wave) in self.gpu_scene.waves.iter_mut().zip(&water.waves) {
                g.phase = wave.phase_at(time, water.rest_height);
            }
        }
        self.upload_scene()
    }

    /// Moves the lights to `scene`'s (the renderer's scene otherwise: the
    /// same surfaces, water and kinds of light) for the passes from the
    /// next on: their photons' shares and the aimed-emission table anew.
    /// Start a new image with `reset`.
    pub fn set_lights(&mut self, scene: &Scene) -> Result<()> {
        let (mut gpu_scene, emit_cells) = device_scene(scene, &self.settings)?;
        gpu_scene.camera = self.gpu_scene.camera;
        if (emit_cells.len().max(1) * 4) as u64 > self.emit_buffer.size() {
            (self.emit_buffer, self.scene_staging) = emission_buffers(&self.ctx, emit_cells.len())?;
        }
        self.gpu_scene = gpu_scene;
        self.emit_cells = emit_cells;
        self.upload_scene()
    }

    /// Moves the camera for the passes from the next on (start a new
    /// image with `reset`).
    pub fn set_camera(&mut self, camera: &crate::scene::Camera) -> Result<()> {
        let size = self.settings.size;
        self.gpu_scene.camera =
            crate::scene::layout::gpu_camera(camera, size.width as f32 / size.height as f32);
        self.upload_scene()
    }

    /// The grid the passes read as the water (a placeholder without a
    /// simulation).
    fn water_grid_buffer(&self) -> &Buffer {
        self.water_sim
            .as_ref()
            .map_or(&self.no_water_grid, |sim| sim.current())
    }

    /// The simulated water, if the scene has one.
    pub fn water_sim(&self) -> Option<&water_sim::WaterSim> {
        self.water_sim.as_ref()
    }

    /// The simulated water, to step it directly (tests, the bench).
    pub fn water_sim_mut(&mut self) -> Option<&mut water_sim::WaterSim> {
        self.water_sim.as_mut()
    }

    /// The seed of the passes from the next on.
    pub fn set_seed(&mut self, seed: u32) {
        self.settings.seed = seed;
    }

    /// The scene and the emission table, before the first frame and after
    /// each `set_time`, through the staging made with the renderer.
    fn upload_scene(&mut self) -> Result<()> {
        let scene_bytes = std::mem::size_of::<GpuScene>() as u64;
        let cells: Vec<u32> = if self.emit_cells.is_empty() {
            vec![0]
        } else {
            self.emit_cells.clone()
        };
        let cell_bytes = cells.len() as u64 * 4;
        let mut bytes = bytemuck::bytes_of(&self.gpu_scene).to_vec();
        bytes.extend_from_slice(bytemuck::cast_slice(&cells));
        self.scene_staging.write(&bytes)?;
        let staging = &self.scene_staging;
        self.ctx.submit_and_wait(|rec| {
            // The last frame's passes read the scene; then the copies.
            rec.barrier(&[Barrier::memory(
                Access::ComputeShaderRead,
                Access::TransferWrite,
            )]);
            rec.copy_buffer(staging, &self.scene_buffer, scene_bytes);
            rec.copy_buffer_region(staging, scene_bytes, &self.emit_buffer, 0, cell_bytes);
            rec.barrier(&[Barrier::memory(
                Access::TransferWrite,
                Access::ComputeShaderRead,
            )]);
            Ok(())
        })?;
        Ok(())
    }
}

/// The simulated water stepped to the settings' time, if the scene has one,
/// and the placeholder the passes bind as the grid without one.
fn water_grids(
    ctx: &Arc<Context>,
    scene: &Scene,
    settings: &Settings,
) -> Result<(Option<water_sim::WaterSim>, Buffer)> {
    let sim = scene
        .water
        .as_ref()
        .filter(|w| w.simulation.is_some())
        .map(|w| water_sim::WaterSim::new(ctx, w, settings.time))
        .transpose()?;
    let placeholder = Buffer::with_texel_view(
        ctx,
        "no water grid",
        16,
        BufferUsage::UNIFORM_TEXEL | BufferUsage::TRANSFER_DST,
        TexelFormat::R32Uint,
    )?;
    Ok((sim, placeholder))
}

/// The scene's meshes and sky maps on the device, through a staging buffer
/// made for the one upload; refused when the device cannot index them as
/// texels.
fn asset_buffer(ctx: &Arc<Context>, scene: &Scene) -> Result<Buffer> {
    let layout = crate::scene::assets::AssetLayout::of(scene);
    let nodes = layout.meshes.triangles_texel / 2;
    if nodes >= crate::abi::BVH_END {
        return Err(Error::InvalidSettings(format!(
            "the scene's meshes have {nodes} BVH nodes, more than the {} a link can name; use \
             meshes with fewer triangles",
            crate::abi::BVH_END
        )));
    }
    let texels = layout.texel_count;
    let limit = ctx.info().max_texel_buffer_elements;
    if texels > limit {
        return Err(Error::InvalidSettings(format!(
            "the scene's meshes and sky maps take {texels} texels, more than {} can index \
             ({limit}); use meshes with fewer triangles or smaller sky maps",
            ctx.info().name
        )));
    }
    let bytes = crate::scene::assets::pack(scene);
    let buffer = Buffer::with_texel_view(
        ctx,
        "assets",
        bytes.len() as u64,
        BufferUsage::TRANSFER_DST,
        TexelFormat::Rgba32Uint,
    )?;
    let mut staging = Buffer::new(
        ctx,
        "asset upload",
        bytes.len() as u64,
        BufferUsage::TRANSFER_SRC,
        MemoryKind::Upload,
    )?;
    staging.write(&bytes)?;
    ctx.submit_and_wait(|rec| {
        rec.copy_buffer(&staging, &buffer, bytes.len() as u64);
        rec.barrier(&[Barrier::memory(
            Access::TransferWrite,
            Access::ComputeShaderRead,
        )]);
        Ok(())
    })?;
    Ok(buffer)
}

/// The scene as the shaders read it, at the settings' time and aspect, and
/// aimed emission's cell table (empty: uniform).
fn device_scene(scene: &Scene, settings: &Settings) -> Result<(GpuScene, Vec<u32>)> {
    let mut gpu_scene = GpuScene::new(
        scene,
        settings.time,
        settings.size.width as f32 / settings.size.height as f32,
        settings.photon_count() as u32,
    )?;
    let emit_cells = match settings.emit {
        Emission::Aimed => gpu_scene.aim_emission(scene),
        Emission::Uniform => Vec::new(),
    };
    Ok((gpu_scene, emit_cells))
}

/// The emission table's device buffer and the staging the scene and the
/// table are uploaded through, for `cells` cells (one placeholder word
/// for none).
fn emission_buffers(ctx: &Arc<Context>, cells: usize) -> Result<(Buffer, Buffer)> {
    let cell_bytes = (cells.max(1) * 4) as u64;
    Ok((
        Buffer::new(
            ctx,
            "emission cells",
            cell_bytes,
            BufferUsage::STORAGE | BufferUsage::TRANSFER_DST,
            MemoryKind::DeviceLocal,
        )?,
        Buffer::new(
            ctx,
            "scene upload",
            std::mem::size_of::<GpuScene>() as u64 + cell_bytes,
            BufferUsage::TRANSFER_SRC,
            MemoryKind::Upload,
        )?,
    ))
}

/// The most cells a pass's grid may have: `MAX_CELLS`, or fewer where the
/// device's texel buffers cannot index that many. The first pass's grid
/// (the largest radius, so the fewest cells) is refused if even it does
/// not fit.
fn max_grid_cells(ctx: &Context, settings: &Settings, first: &Grid) -> Result<u64> {
    let cells = first.cell_count() as u64;
    let limit = ctx.info().max_texel_buffer_elements;
    if settings.gather == GatherMode::Grid && cells + 1 > limit {
        return Err(Error::InvalidSettings(format!(
            "the grid gather's {cells} cells are more than {} can index; use a larger --epsilon",
            ctx.info().name
        )));
    }
    Ok(crate::photon::max_cells_for(settings.photon_count()).min(limit - 1))
}

/// The cell table's bytes: one start a cell and the end (a placeholder
/// word without the grid gather).
fn cell_table_bytes(settings: &Settings, max_cells: u64) -> u64 {
    if settings.gather != GatherMode::Grid {
        return 16;
    }
    (max_cells + 1) * 4
}

/// The specialization constants both passes are built with.
fn gather_constants(settings: &Settings, gpu_scene: &GpuScene) -> GatherConstants {
    let scene_count = |count: u32| {
        if settings.specialize_scene_counts {
            count
        } else {
            COUNT_FROM_SCENE
        }
    };
    GatherConstants {
        scene_features: gpu_scene.features(),
        gather_mode: settings.gather as u32,
        kernel: settings.kernel as u32,
        output_kind: settings.output as u32,
        direct_from_photons: (settings.direct == DirectLight::Photons) as u32,
        trace_depth: settings.trace_depth,
        estimator: settings.estimator as u32,
        splat: (settings.splat == Splat::Direct) as u32,
        light_count: scene_count(gpu_scene.light_count),
        primitive_count: scene_count(gpu_scene.primitive_count),
        wave_count: scene_count(gpu_scene.wave_count),
    }
}

fn ms_since(start: Instant) -> f64 {
    start.elapsed().as_secs_f64() * 1e3
}
