//! Progressive rendering: pass i traces a fresh photon map and a fresh
//! camera sample in every pixel. With `Estimator::Pppm` (Knaus & Zwicker
//! 2011) it gathers with radius r_i, where r_{i+1}² = r_i² (i + α) / (i + 1)
//! and r_1 = ε; the image is the mean of the passes, summed on the device.
//! Each pass's estimate has a bias that shrinks with r_i and a variance that
//! grows more slowly than its weight in the mean falls, so the mean
//! converges to the exact answer with no limit on the photons traced in all.
//! With `Estimator::Sppm` each pixel keeps its own radius (`sppm`): the
//! passes' mean holds what is not photons (sky, shadow rays, ambient), and
//! the photons' share is each pixel's τ / (passes π R²).

use super::stats::Timings;
use super::*;
use crate::abi::{PixelStatistics, SplatSum};
use crate::sampling::pcg_hash;

pub use crate::settings::DEFAULT_ALPHA;

/// The seed of every random number of pass `pass` (photons, camera
/// samples, shadow rays): the render's own in pass 0, so a one-pass render
/// is the ordinary frame, and a hash of (seed, pass) after it.
pub fn pass_seed(seed: u32, pass: u32) -> u32 {
    if pass == 0 {
        seed
    } else {
        pcg_hash(seed ^ pcg_hash(pass))
    }
}

/// The gather radius of pass `pass` (from 0) for a first radius ε.
pub fn pass_radius(epsilon: f32, alpha: f32, pass: u32) -> f32 {
    // r_{i+1}² / r_i² = (i + α) / (i + 1), i from 1; in f64 so that ten
    // thousand passes lose nothing to rounding.
    let mut r2 = epsilon as f64 * epsilon as f64;
    for i in 1..=pass {
        r2 *= (i as f64 + alpha as f64) / (i as f64 + 1.0);
    }
    r2.sqrt() as f32
}

/// Which passes of one pass sequence a render runs: the `index`-th of
/// `count` interleaved subsets, passes index, index + count, index + 2
/// count, … (`--part K/N` is index K − 1 of N). Every part converges like
/// the whole, and with pppm the parts' sums add up to the whole's.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Part {
    pub index: u32,
    pub count: u32,
}

impl Part {
    pub const WHOLE: Part = Part { index: 0, count: 1 };

    /// The pass index of this part's `i`-th pass.
    pub fn pass(&self, i: u32) -> u32 {
        self.index + self.count * i
    }
}

/// When a progressive render stops: after `passes`, or once another pass
/// would end past `seconds`, whichever comes first (at least one pass).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Budget {
    pub passes: Option<u32>,
    pub seconds: Option<f64>,
}

impl Budget {
    pub fn passes(passes: u32) -> Self {
        Self {
            passes: Some(passes),
            seconds: None,
        }
    }

    /// Whether a pass after `done` passes in `elapsed_s` seconds (the next
    /// expected to take `pass_s`) still fits.
    pub fn allows_another(&self, done: u32, elapsed_s: f64, pass_s: f64) -> bool {
        if done == 0 {
            return true;
        }
        if self.passes.is_some_and(|n| done >= n) {
            return false;
        }
        match self.seconds {
            Some(s) => elapsed_s + pass_s <= s,
            None => self.passes.is_some(),
        }
    }
}

/// What the passes so far add up to, on the host.
#[derive(Clone, Debug, Default)]
pub(super) struct PassTotals {
    /// [stored, escaped, direct, exhausted] over all passes.
    pub fates: [u64; 4],
    pub timings: Timings,
    pub download_bytes: u64,
    pub upload_bytes: u64,
    /// Passes `timings` add up (this process's: a resumed film's earlier
    /// passes were timed elsewhere).
    pub timed_passes: u32,
    /// The first of them's wall time, ms.
    pub first_pass_ms: f64,
}

/// How many later passes the first is taken to cost while it is the only
/// one timed. It waits for pass 2's pipeline, SPPM's first scan picks every
/// pixel's radius, and it touches every buffer first: on the reference
/// scenes it takes three to four later passes' time, so half of it errs
/// long. Taking all of it stopped 3 s renders whose first pass ran past
/// 1.5 s after that one pass.
const FIRST_PASS_COST: f64 = 2.0;

impl PassTotals {
    /// What the next pass is expected to take, ms (0 before any): the mean
    /// of this process's passes after its first, which is no guide to
    /// them; while the first is alone, its share `1 / FIRST_PASS_COST`.
    pub fn next_pass_ms(&self) -> f64 {
        match self.timed_passes {
            0 => 0.0,
            1 => self.first_pass_ms / FIRST_PASS_COST,
            n => (self.timings.total - self.first_pass_ms) / (n - 1) as f64,
        }
    }
}

impl Renderer {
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
            if !budget.allows_another(self.passes, elapsed_s, self.next_pass_seconds()) {
                break;
            }
            let report = self.add_pass()?;
            if !on_pass(&report) {
                break;
            }
        }
        self.frame()
    }

    /// Renders only `part`'s passes from the next `reset` on.
    pub fn set_part(&mut self, part: Part) {
        self.part = part;
    }

    /// Which passes the render runs.
    pub fn part(&self) -> Part {
        self.part
    }

    /// Starts a new progressive image: the next pass is the part's first
    /// (pass 0 of a whole render).
    pub fn reset(&mut self) {
        self.passes = 0;
        self.pass_index = self.part.pass(0);
        self.totals = PassTotals::default();
    }

    /// The image as it stands, tone-mapped on the device into `pixels` (one
    /// 32-bit word a pixel, red or with `blue_first` blue in its low byte)
    /// for a window: `frame`'s resolve and `output::tone_map` at `exposure`,
    /// with no readback. The first call makes its pipeline.
    pub fn display(&mut self, pixels: &Buffer, exposure: f32, blue_first: bool) -> Result<()> {
        self.require_a_pass()?;
        if self.display.is_none() {
            let pipeline =
                |name: &str, spirv: &[u8]| ComputePipeline::new(&self.ctx, name, spirv, &[]);
            self.display = Some((
                pipeline("display", crate::shaders::DISPLAY)?,
                pipeline("splat_weights", crate::shaders::SPLAT_WEIGHTS)?,
            ));
        }
        let (display, weights) = self.display.as_ref().expect("made above");
        let (width, height) = (self.settings.size.width, self.settings.size.height);
        let params = crate::abi::DisplayParams {
            width,
            height,
            passes: self.passes,
            sppm: (self.settings.estimator == Estimator::Sppm) as u32,
            exposure,
            blue_first: blue_first as u32,
            splat: self.splat.is_some() as u32,
            ..Default::default()
        };
        let frame = &self.frame;
        let groups = (
            width.div_ceil(crate::abi::WORKGROUP_SIDE),
            height.div_ceil(crate::abi::WORKGROUP_SIDE),
        );
        self.ctx.submit_and_wait(|rec| {
            rec.barrier(&[
                Barrier::buffer(
                    &frame.radiance_sum,
                    Access::ComputeShaderWrite,
                    Access::ComputeShaderRead,
                ),
                Barrier::buffer(
                    &frame.pixel_stats,
                    Access::ComputeShaderWrite,
                    Access::ComputeShaderRead,
                ),
                Barrier::buffer(
                    &frame.splat_sums,
                    Access::ComputeShaderWrite,
                    Access::ComputeShaderRead,
                ),
                // The last frame's display read the weights.
                Barrier::buffer(
                    &frame.splat_weights,
                    Access::ComputeShaderRead,
                    Access::ComputeShaderWrite,
                ),
                // The last frame's copy into the window read it.
                Barrier::buffer(pixels, Access::TransferRead, Access::ComputeShaderWrite),
            ]);
            if self.splat.is_some() {
                rec.bind(
                    weights,
                    &[
                        ("PixelStats", Binding::Buffer(&frame.pixel_stats)),
                        ("SplatSums", Binding::Buffer(&frame.splat_sums)),
                        ("SplatWeights", Binding::Buffer(&frame.splat_weights)),
                    ],
                    bytemuck::bytes_of(&params),
                );
                rec.dispatch(groups.0, groups.1, 1);
                rec.barrier(&[Barrier::buffer(
                    &frame.splat_weights,
                    Access::ComputeShaderWrite,
                    Access::ComputeShaderRead,
                )]);
            }
            rec.bind(
                display,
                &[
                    ("RadianceSum", Binding::Buffer(&frame.radiance_sum)),
                    ("PixelStats", Binding::Buffer(&frame.pixel_stats)),
                    ("Pixels", Binding::Buffer(pixels)),
                    ("SplatSums", Binding::Buffer(&frame.splat_sums)),
                    ("SplatWeights", Binding::Buffer(&frame.splat_weights)),
                ],
                bytemuck::bytes_of(&params),
            );
            rec.dispatch(groups.0, groups.1, 1);
            Ok(())
        })?;
        Ok(())
    }

    /// The image needs a pass to stand on.
    fn require_a_pass(&self) -> Result<()> {
        if self.passes == 0 {
            return Err(Error::InvalidSettings(
                "no pass has been rendered yet; call add_pass (or render) first".into(),
            ));
        }
        Ok(())
    }

    /// Passes added since `reset`.
    pub fn passes(&self) -> u32 {
        self.passes
    }

    /// What the next pass is expected to take, s (0 before any; see
    /// `PassTotals::next_pass_ms`).
    pub fn next_pass_seconds(&self) -> f64 {
        self.totals.next_pass_ms() / 1e3
    }

    /// Runs the next pass (a fresh photon map, a fresh camera sample in
    /// every pixel, the next radius) and adds it into the sums on the
    /// device; nothing is read back but the photon counters.
    pub fn add_pass(&mut self) -> Result<PassReport> {
        let pass_start = Instant::now();
        self.pass_index = self.part.pass(self.passes);
        self.grid_for_pass();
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
            (_, SortMode::Gpu | SortMode::Auto) => {
                // `Renderer::new` resolved auto; gpu is what it is not cpu.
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
            splat: gathered.splat_ms,
            accumulate: gathered.accumulate_ms,
            readback: 0.0,
            total: ms_since(pass_start),
        };
        if s.estimator == Estimator::Sppm {
            self.largest_radius = self.frame.largest_radius_readback.read_vec::<f32>()?[0];
        }
        let t = &mut self.totals;
        for (total, &n) in t.fates.iter_mut().zip(&traced.counts) {
            *total += n as u64;
        }
        t.timings = t.timings.plus(&timings);
        if t.timed_passes == 0 {
            t.first_pass_ms = timings.total;
        }
        t.timed_passes += 1;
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

    /// The mean of the passes so far, read back from the sums on the
    /// device, with what they cost; an error before the first pass.
    pub fn frame(&self) -> Result<Frame> {
        self.require_a_pass()?;
        let start = Instant::now();
        let readback_ms = self.read_back_sums()?;
        let sums = self.frame.image_readback.read_vec::<[f32; 4]>()?;
        let counts = self.frame.gather_counts_readback.read_vec::<[u32; 4]>()?;
        let passes = self.passes;
        let inverse = 1.0 / passes as f32;
        let mut radiance = if passes == 1 {
            sums
        } else {
            sums.iter().map(|p| p.map(|c| c * inverse)).collect()
        };
        let mut pixel_radius = None;
        if self.settings.estimator == Estimator::Sppm {
            let pixels = self
                .frame
                .pixel_stats_readback
                .read_vec::<PixelStatistics>()?;
            let splats = self.frame.splat_sums_readback.read_vec::<SplatSum>()?;
            let size = (self.settings.size.width, self.settings.size.height);
            let photons =
                super::splat::photon_shares(self.settings.splat, size, passes, &pixels, &splats);
            for (value, p) in radiance.iter_mut().zip(photons) {
                for (c, p) in value.iter_mut().zip(p) {
                    *c += p;
                }
            }
            pixel_radius = super::stats::RadiusSpread::of(pixels.iter().map(|s| s.radius));
        }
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
            match self.settings.gather {
                GatherMode::Naive => {
                    "use a smaller photon map, a lower --depth, or --gather sorted/grid \
                     instead of naive"
                }
                GatherMode::Sorted => {
                    "use a smaller photon map, a lower --depth, a smaller --epsilon, or \
                     --gather grid"
                }
                GatherMode::Grid => {
                    "use a smaller photon map, a lower --depth or a smaller --epsilon"
                }
            },
        )?;
        let mut total = self.totals.timings.clone();
        total.readback = readback_ms;
        total.total += ms_since(start);
        let mut mean = total.scaled(1.0 / self.totals.timed_passes.max(1) as f64);
        mean.readback = readback_ms;
        Ok(Frame {
            width: self.settings.size.width,
            height: self.settings.size.height,
            radiance,
            stats: self.stats(mean, total, (visited, queries, contributing), pixel_radius),
        })
    }

    /// The gather radius of the pass in progress (or the last one run):
    /// pppm's schedule; sppm's bound on every pixel's radius: ε in the
    /// first pass, then the largest radius the pass before left (radii only
    /// shrink; a pixel first seen later starts within it). The pass's grid
    /// is made for it, so that rows follow the radii down.
    pub fn pass_gather_radius(&self) -> f32 {
        match self.settings.estimator {
            Estimator::Pppm => {
                pass_radius(self.gather_radius, self.settings.alpha, self.pass_index)
            }
            Estimator::Sppm => self.sppm_bound,
        }
    }

    /// The pass's radius bound and grid, at its start.
    fn grid_for_pass(&mut self) {
        self.sppm_bound = if self.passes > 0 && self.largest_radius > 0.0 {
            self.largest_radius.min(self.gather_radius)
        } else {
            self.gather_radius
        };
        if self.settings.gather == GatherMode::Grid {
            let (lo, hi) = self.grid_bounds;
            self.grid =
                Grid::for_radius_within(lo, hi, self.pass_gather_radius(), self.max_grid_cells);
        }
    }

    /// The sums over passes into readback staging; returns its GPU time.
    pub(super) fn read_back_sums(&self) -> Result<f64> {
        let mut timeline = crate::gpu::Timeline::new(&self.timestamps);
        self.ctx.submit_and_wait(|rec| {
            timeline.start(rec);
            rec.barrier(&[
                Barrier::buffer(
                    &self.frame.radiance_sum,
                    Access::ComputeShaderWrite,
                    Access::TransferRead,
                ),
                Barrier::buffer(
                    &self.frame.count_sum,
                    Access::ComputeShaderWrite,
                    Access::TransferRead,
                ),
                Barrier::buffer(
                    &self.frame.pixel_stats,
                    Access::ComputeShaderWrite,
                    Access::TransferRead,
                ),
                Barrier::buffer(
                    &self.frame.splat_sums,
                    Access::ComputeShaderWrite,
                    Access::TransferRead,
                ),
            ]);
            rec.copy_buffer(
                &self.frame.splat_sums,
                &self.frame.splat_sums_readback,
                self.frame.splat_sums.size(),
            );
            rec.copy_buffer(
                &self.frame.radiance_sum,
                &self.frame.image_readback,
                self.frame.radiance_sum.size(),
            );
            rec.copy_buffer(
                &self.frame.count_sum,
                &self.frame.gather_counts_readback,
                self.frame.count_sum.size(),
            );
            rec.copy_buffer(
                &self.frame.pixel_stats,
                &self.frame.pixel_stats_readback,
                self.frame.pixel_stats.size(),
            );
            rec.barrier(&[Barrier::memory(Access::TransferWrite, Access::HostRead)]);
            timeline.end(rec, super::stages::stage::READBACK);
            Ok(())
        })?;
        Ok(timeline.read()?.ms(super::stages::stage::READBACK))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn after(passes_ms: &[f64]) -> PassTotals {
        let mut t = PassTotals::default();
        for &ms in passes_ms {
            if t.timed_passes == 0 {
                t.first_pass_ms = ms;
            }
            t.timings.total += ms;
            t.timed_passes += 1;
        }
        t
    }

    /// The first pass (dearer) predicts only the second.
    #[test]
    fn the_next_pass_is_the_mean_of_those_after_the_first() {
        assert_eq!(after(&[]).next_pass_ms(), 0.0);
        assert_eq!(after(&[900.0]).next_pass_ms(), 450.0);
        assert_eq!(after(&[900.0, 300.0]).next_pass_ms(), 300.0);
        assert_eq!(after(&[900.0, 300.0, 200.0]).next_pass_ms(), 250.0);
    }
}
