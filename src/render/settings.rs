//! What a render is asked for (`Settings`), and the checks that hold it to
//! the ranges that work: those that need no device, and those against the
//! device's limits.

use super::progressive::DEFAULT_ALPHA;
use crate::error::{Error, Result};
use crate::gpu::Context;
use crate::modes::{DirectLight, Emission, GatherMode, Kernel, Output, Pass2, SortMode};
use crate::photon::{Photon, MAX_ROWS_PER_PHOTON};
use crate::scene::Scene;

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
    /// The paper's settings: its map size, emitted everywhere, sorted on
    /// the CPU through staging, the ε-slab of the sorted range, its ε. The
    /// defaults differ only in what makes a progressive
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

/// The photon pass's workgroups are this many invocations a side.
pub(super) const WORKGROUP_SIDE: u32 = 8;
pub(super) const PHOTON_BYTES: u64 = std::mem::size_of::<Photon>() as u64;
pub use crate::limits::{
    MAX_GATHER_RADIUS_FRACTION, MAX_IMAGE_SIDE, MAX_TIME, MIN_GATHER_RADIUS_FRACTION,
};
/// Per pixel: photons visited, queries, photons contributing, and the mark
/// its pass writes when it finishes the pixel.
pub(super) const GATHER_COUNT_BYTES: u64 = 16;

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
                crate::limits::shown(self.gather_radius_fraction as f64)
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
                crate::limits::shown(self.time as f64)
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
pub(super) fn storage_limit(ctx: &Context) -> u64 {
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

/// What the renderer derives from a scene stays within f32: its extent,
/// and the power its lights emit.
pub(super) fn check_scene_ranges(scene: &Scene) -> Result<()> {
    let (lo, hi) = scene.bounds();
    let size = scene.size();
    if !(lo.is_finite() && hi.is_finite() && (1.0e-5..=1.0e6).contains(&size)) {
        return Err(Error::InvalidSettings(format!(
            "the scene spans {}; keep its objects within 0.00001 to 1000000 m (coordinates within ±100000)",
            crate::limits::shown(size as f64)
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
