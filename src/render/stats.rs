//! What a frame reports: photon fates, gather work, bytes moved, and the time
//! of each stage.

use super::*;
use serde::Serialize;

#[derive(Clone, Debug, Default, Serialize)]
pub struct Stats {
    pub device: String,
    pub driver: String,
    pub settings: SettingsStats,
    pub photons: PhotonStats,
    pub gather: GatherStats,
    pub transfer: TransferStats,
    pub progressive: ProgressiveStats,
    /// The mean over passes of each stage (the readback: once an image).
    pub timings_ms: Timings,
    /// Each stage summed over all passes.
    pub timings_total_ms: Timings,
}

/// The passes an image is the mean of.
#[derive(Clone, Debug, Default, Serialize)]
pub struct ProgressiveStats {
    pub passes: u32,
    /// Knaus and Zwicker's α: r_{i+1}² = r_i² (i + α) / (i + 1).
    pub alpha: f32,
    /// The gather radius of the last pass, scene units (the first: ε);
    /// sppm: the pixels' median radius.
    pub final_gather_radius: f32,
    /// sppm: the pixels' radii after the last pass (those a visible point
    /// has set), scene units.
    pub pixel_radius: Option<RadiusSpread>,
    /// Photons emitted over the passes' GPU and host time (the sum of the
    /// stages, setup excluded).
    pub photons_per_second: f64,
}

/// How a set of radii spreads: its least, median and largest.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct RadiusSpread {
    pub min: f32,
    pub median: f32,
    pub max: f32,
}

impl RadiusSpread {
    /// Of the positive radii among `radii` (None if there are none).
    pub fn of(radii: impl Iterator<Item = f32>) -> Option<Self> {
        let mut set: Vec<f32> = radii.filter(|&r| r > 0.0).collect();
        if set.is_empty() {
            return None;
        }
        set.sort_by(f32::total_cmp);
        Some(Self {
            min: set[0],
            median: set[set.len() / 2],
            max: set[set.len() - 1],
        })
    }
}

/// The settings and what the renderer derived from them.
#[derive(Clone, Debug, Default, Serialize)]
pub struct SettingsStats {
    #[serde(flatten)]
    pub settings: Settings,
    /// Why the map is sorted where `settings.sort` says (`auto` resolved by
    /// the device, or as asked).
    pub sort_rule: String,
    /// ε in scene units.
    pub gather_radius: f32,
    pub sort_axis: u32,
    /// The grid gather's cells per axis.
    pub grid_cells: [u32; 3],
}

#[derive(Clone, Debug, Default, Serialize)]
pub struct PhotonStats {
    pub emitted: u64,
    pub stored: u64,
    pub escaped: u64,
    /// Landed on a diffuse surface straight from the light (direct light,
    /// computed in pass 2 instead).
    pub direct: u64,
    /// Ran out of bounces.
    pub exhausted: u64,
    /// Total power of the lights, W per channel (Φ; each photon carries its
    /// light's Φ over the photons that light emitted).
    pub emitted_power: [f32; 3],
    /// stored / emitted.
    pub stored_fraction: f64,
}

#[derive(Clone, Debug, Default, Serialize)]
pub struct GatherStats {
    pub mode: String,
    /// Gather queries (diffuse hits of camera paths), counted on the GPU.
    pub queries: u64,
    /// Photons tested, counted on the GPU.
    pub visited: u64,
    /// Photons within ε that passed the normal test (what the estimate sums).
    pub contributing: u64,
    pub visited_per_query_mean: f64,
    pub contributing_per_query_mean: f64,
}

#[derive(Clone, Debug, Default, Serialize)]
pub struct TransferStats {
    pub download_bytes: u64,
    pub upload_bytes: u64,
    pub readback_bytes: u64,
}

#[derive(Clone, Debug, Default, Serialize)]
pub struct Timings {
    /// GPU timestamps.
    pub photon_pass: f64,
    /// GPU timestamps: device-local photon map → host-visible staging.
    pub download: f64,
    /// CPU clock: the sort alone.
    pub sort: f64,
    /// CPU clock: memcpy out of the mapped download buffer and into the
    /// mapped upload buffer.
    pub host_copy: f64,
    /// GPU timestamps: the radix sort on the device (`--sort gpu`).
    pub gpu_sort: f64,
    /// GPU timestamps: upload staging → device-local sorted map.
    pub upload: f64,
    /// GPU timestamps: pass 2, all its stages.
    pub gather: f64,
    /// GPU timestamps, pass 2's stages (staged pass 2 only; 0 when fused):
    /// the camera walk to the diffuse hits,
    pub gather_walk: f64,
    /// the shadow rays from them,
    pub gather_direct: f64,
    /// the photon estimate at them (the ε-gather: the part the gather modes
    /// differ in),
    pub gather_photons: f64,
    /// and each pixel's sum.
    pub gather_resolve: f64,
    /// GPU timestamps: light tracing's binning of the pass's photons
    /// (`--splat direct`).
    pub splat: f64,
    /// GPU timestamps: the pass's image and gather counts added into the
    /// sums over passes.
    pub accumulate: f64,
    /// GPU timestamps: the sums (image and gather counts) → readback
    /// staging, once an image.
    pub readback: f64,
    /// CPU clock: the whole frame, submits and waits included.
    pub total: f64,
}

/// Applies `f` to every field of `Timings`, named once here.
macro_rules! each_timing {
    ($f:ident, $($a:ident),+) => {
        Timings {
            photon_pass: $f($($a.photon_pass),+),
            download: $f($($a.download),+),
            sort: $f($($a.sort),+),
            host_copy: $f($($a.host_copy),+),
            gpu_sort: $f($($a.gpu_sort),+),
            upload: $f($($a.upload),+),
            gather: $f($($a.gather),+),
            gather_walk: $f($($a.gather_walk),+),
            gather_direct: $f($($a.gather_direct),+),
            gather_photons: $f($($a.gather_photons),+),
            gather_resolve: $f($($a.gather_resolve),+),
            splat: $f($($a.splat),+),
            accumulate: $f($($a.accumulate),+),
            readback: $f($($a.readback),+),
            total: $f($($a.total),+),
        }
    };
}

impl Timings {
    /// Stage by stage, `self + other`.
    pub fn plus(&self, other: &Timings) -> Timings {
        let add = |a: f64, b: f64| a + b;
        each_timing!(add, self, other)
    }

    /// Stage by stage, `self × k`.
    pub fn scaled(&self, k: f64) -> Timings {
        let scale = |a: f64| a * k;
        each_timing!(scale, self)
    }
}

impl std::fmt::Display for Stats {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let p = &self.photons;
        let t = &self.timings_ms;
        writeln!(f, "device: {} ({})", self.device, self.driver)?;
        if self.progressive.passes > 1 {
            writeln!(
                f,
                "passes: {} ({} radius {:.4} → {:.4}, α {:.3}), {:.0} ms a pass, {:.2} s in all",
                self.progressive.passes,
                match self.settings.settings.estimator {
                    Estimator::Sppm => "median",
                    Estimator::Pppm => "",
                },
                self.settings.gather_radius,
                self.progressive.final_gather_radius,
                self.progressive.alpha,
                t.total,
                self.timings_total_ms.total / 1e3
            )?;
        }
        writeln!(
            f,
            "photons: {} emitted, {} stored ({:.1} %), {} escaped, {} direct, {} out of bounces",
            p.emitted,
            p.stored,
            100.0 * p.stored as f64 / p.emitted.max(1) as f64,
            p.escaped,
            p.direct,
            p.exhausted
        )?;
        writeln!(
            f,
            "gather ({}, {} sort, {} emission): {} queries, {:.1} photons visited and {:.1} within ε per query",
            self.gather.mode,
            self.settings.settings.sort.name(),
            self.settings.settings.emit.name(),
            self.gather.queries,
            self.gather.visited_per_query_mean,
            self.gather.contributing_per_query_mean
        )?;
        if self.settings.settings.sort == SortMode::Gpu {
            write!(
                f,
                "ms: photon pass {:.2}, GPU sort {:.2}, gather {:.2}, splat {:.2}, readback {:.2}, \
                 total {:.2}",
                t.photon_pass, t.gpu_sort, t.gather, t.splat, t.readback, t.total
            )
        } else {
            write!(
                f,
                "ms: photon pass {:.2}, download {:.2}, sort {:.2} (+ host copy {:.2}), upload {:.2}, \
                 gather {:.2}, splat {:.2}, readback {:.2}, total {:.2}",
                t.photon_pass,
                t.download,
                t.sort,
                t.host_copy,
                t.upload,
                t.gather,
                t.splat,
                t.readback,
                t.total
            )
        }
    }
}

impl Renderer {
    /// What the passes so far report.
    pub(super) fn stats(
        &self,
        mean: Timings,
        total: Timings,
        gather: (u64, u64, u64),
        pixel_radius: Option<RadiusSpread>,
    ) -> Stats {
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
                settings: s.clone(),
                sort_rule: self.sort_rule.into(),
                gather_radius: self.gather_radius,
                sort_axis: self.sort_axis,
                grid_cells: self.grid.dims.into(),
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
                readback_bytes: self.frame.radiance_sum.size()
                    + self.frame.count_sum.size()
                    + self.frame.pixel_stats.size(),
            },
            progressive: ProgressiveStats {
                passes: self.passes,
                alpha: s.alpha,
                final_gather_radius: pixel_radius.map_or(self.pass_gather_radius(), |r| r.median),
                pixel_radius,
                photons_per_second: emitted as f64 / (total.total / 1e3).max(1e-9),
            },
            timings_ms: mean,
            timings_total_ms: total,
        }
    }
}
