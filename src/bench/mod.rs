//! `caustics bench`: the paper's two tables, reproduced on this device, stage
//! by stage. A sweep renders every (photon-map size, trace depth, gather)
//! cell for warm-up frames and then K timed frames, and reports the median of
//! each stage's GPU timestamps and CPU clocks. Beside the frames' sort, the
//! same downloaded maps are sorted by C `qsort` (the paper's choice).
//!
//! [`transfer`] is the bus round trip in isolation.

pub mod animate;
pub mod converge;
#[cfg(feature = "cli")]
mod plot;
mod report;
pub mod transfer;

#[cfg(feature = "cli")]
pub use plot::{write_converge_plot, write_plot};

use crate::error::{Error, Result};
use crate::gpu::Context;
use crate::limits::{Limit, TraceDepth};
use crate::photon::{qsort_photon_map, sort_photon_map};
use crate::render::ModeName;
use crate::render::{Emission, GatherMode, Pass2, Renderer, Settings, SortMode};
use crate::scene::Scene;
use serde::Serialize;
use std::sync::Arc;
use std::time::Instant;

/// What to sweep.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepConfig {
    /// Photon-map sides N (N×N photons).
    pub sizes: Vec<u32>,
    pub depths: Vec<u32>,
    pub gathers: Vec<GatherMode>,
    /// Where the map is sorted (the naive gather does not sort: it runs once).
    pub sorts: Vec<SortMode>,
    pub emits: Vec<Emission>,
    /// Pass 2's form for every cell (staged: each stage timed).
    pub pass2: Pass2,
    /// Everything else (image size, ε, seed, …) as for `render`.
    #[serde(skip)]
    pub base: Settings,
    pub width: u32,
    pub height: u32,
    /// Timed frames per cell, after `warmup` frames.
    pub frames: u32,
    pub warmup: u32,
    /// A cell whose first frame takes longer is not repeated, and the larger
    /// sizes of its gather and depth are skipped.
    pub budget_s: f64,
    /// Repeats of the standalone sorts (ours and qsort) per size.
    pub sort_repeats: u32,
}

impl SweepConfig {
    pub fn validate(&self) -> Result<()> {
        let invalid = |s: &str| Err(Error::InvalidSettings(s.into()));
        if self.sizes.is_empty() {
            return invalid("the size list is empty; give photon-map sides, e.g. --sizes 64,128");
        }
        if self.sizes.contains(&0) {
            return invalid("a photon-map side of 0 holds no photons; use sides ≥ 1");
        }
        if self.depths.is_empty() {
            return invalid("the depth list is empty; give trace depths, e.g. --depths 1,2");
        }
        if let Some(message) = self.depths.iter().find_map(|d| TraceDepth::check(*d).err()) {
            return Err(Error::InvalidSettings(message));
        }
        if self.gathers.is_empty() {
            return invalid("the gather list is empty; use naive, sorted, grid");
        }
        if self.sorts.is_empty() {
            return invalid("the sort list is empty; use cpu, gpu or both");
        }
        if self.emits.is_empty() {
            return invalid("the emission list is empty; use uniform, aimed or both");
        }
        if variants(self).is_empty() {
            return invalid(
                "nothing to run: the naive gather does not sort, so --sorts gpu alone leaves it no \
                 cell; add --sorts cpu or another gather",
            );
        }
        if self.frames == 0 {
            return invalid("--frames must be at least 1");
        }
        if !(self.budget_s.is_finite() && self.budget_s > 0.0) {
            return invalid("--budget-s must be a positive number of seconds");
        }
        Ok(())
    }
}

/// The machine the figures come from: in every output, so figures from
/// different machines are never confused.
#[derive(Clone, Debug, Serialize)]
pub struct Machine {
    pub device: String,
    pub driver: String,
    pub device_type: String,
    pub cpu: String,
    pub cpu_cores: usize,
}

impl Machine {
    pub fn of(ctx: &Context) -> Self {
        let info = ctx.info();
        Self {
            device: info.name.clone(),
            driver: info.driver.clone(),
            device_type: info.device_type.clone(),
            cpu: cpu_name(),
            cpu_cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
        }
    }
}

impl std::fmt::Display for Machine {
    /// "device: D (type, driver); CPU: C (N cores)", as the reports begin.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "device: {} ({}, {}); CPU: {} ({} cores)",
            self.device, self.device_type, self.driver, self.cpu, self.cpu_cores
        )
    }
}

fn cpu_name() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| std::env::consts::ARCH.to_string())
}

/// How a cell ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CellStatus {
    /// Warm-up and `frames` timed frames.
    Measured,
    /// The first frame exceeded the budget: it is the only frame reported.
    OverBudget,
    /// Not run: a smaller size of the same gather and depth was over budget
    /// or past the device's loop limit.
    Skipped,
    /// Refused by the device: its limit on loop iterations cut a pass short
    /// (`Error::LoopLimit`; on lavapipe, a naive gather of a large map).
    LoopLimit,
}

/// One (size, depth, gather) cell: medians over its timed frames, ms.
#[derive(Clone, Debug, Serialize)]
pub struct Cell {
    pub size: u32,
    pub depth: u32,
    pub gather: GatherMode,
    pub sort: SortMode,
    pub emit: Emission,
    pub status: CellStatus,
    pub frames: u32,
    pub photon_pass_ms: f64,
    pub download_ms: f64,
    pub sort_ms: f64,
    /// qsort of the same downloaded map (sorted gather only).
    pub qsort_ms: f64,
    pub upload_ms: f64,
    /// The radix sort on the device (`--sort gpu`).
    pub gpu_sort_ms: f64,
    /// Pass 2, and its stages: camera walk, shadow rays, photon gather (the
    /// ε-gather proper, what the gather modes differ in), resolve.
    pub gather_ms: f64,
    pub walk_ms: f64,
    pub direct_ms: f64,
    pub photon_gather_ms: f64,
    pub resolve_ms: f64,
    pub readback_ms: f64,
    pub frame_ms: f64,
    pub fps: f64,
    pub visited_per_query: f64,
    pub contributing_per_query: f64,
    pub stored: u64,
    pub stored_fraction: f64,
    pub download_bytes: u64,
    pub upload_bytes: u64,
}

/// Table 1a: the round trip and the sort, per size.
#[derive(Clone, Debug, Serialize)]
pub struct TransferRow {
    pub size: u32,
    pub stored: u64,
    pub download_ms: f64,
    pub upload_ms: f64,
    pub bytes_moved: u64,
    /// bytes_moved / (download + upload).
    pub gb_per_s: f64,
    pub sort_ms: f64,
    pub qsort_ms: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct Report {
    pub machine: Machine,
    pub config: SweepConfig,
    pub cells: Vec<Cell>,
    pub transfer: Vec<TransferRow>,
}

/// Runs the sweep; `progress(done, total, label)` is called before each cell.
pub fn run_sweep(
    ctx: &Arc<Context>,
    scene: &Scene,
    config: &SweepConfig,
    progress: &mut dyn FnMut(usize, usize, &str),
) -> Result<Report> {
    config.validate()?;
    let mut sizes = config.sizes.clone();
    sizes.sort_unstable();
    sizes.dedup();
    let variants = variants(config);
    let total = sizes.len() * config.depths.len() * variants.len();
    let mut cells = Vec::with_capacity(total);
    let mut sorts: Vec<(u32, f64, f64)> = Vec::new();
    let mut done = 0;
    for &(gather, sort, emit) in &variants {
        for &depth in &config.depths {
            let mut over_budget = false;
            for &size in &sizes {
                let label = format!(
                    "{} {size}² depth {depth}, {} sort, {} emission",
                    gather.name(),
                    sort.name(),
                    emit.name()
                );
                progress(done, total, &label);
                done += 1;
                let settings = Settings {
                    photon_map_side: size,
                    size: crate::render::ImageSize {
                        width: config.width,
                        height: config.height,
                    },
                    trace_depth: depth,
                    gather,
                    sort,
                    emit,
                    pass2: config.pass2,
                    ..config.base.clone()
                };
                if over_budget {
                    cells.push(skipped(&settings));
                    continue;
                }
                let mut renderer = Renderer::new(ctx, scene, &settings)?;
                let (cell, map) = match measure_cell(&mut renderer, config) {
                    Err(Error::LoopLimit { .. }) => {
                        over_budget = true; // larger maps would be cut short too
                        cells.push(Cell {
                            status: CellStatus::LoopLimit,
                            ..skipped(&settings)
                        });
                        continue;
                    }
                    result => result?,
                };
                over_budget = cell.status == CellStatus::OverBudget;
                if let Some(map) = map {
                    if !sorts.iter().any(|s| s.0 == size) {
                        let axis = renderer.sort_axis() as usize;
                        let ours = median_sort_ms(&map, config.sort_repeats, |m| {
                            sort_photon_map(m, axis);
                        });
                        let theirs = median_sort_ms(&map, config.sort_repeats, |m| {
                            qsort_photon_map(m, axis);
                        });
                        sorts.push((size, ours, theirs));
                    }
                }
                cells.push(cell);
            }
        }
    }
    for cell in &mut cells {
        if let Some(s) = sorts.iter().find(|s| s.0 == cell.size) {
            if is_paper_sorted(cell) && cell.status != CellStatus::Skipped {
                cell.qsort_ms = s.2;
            }
        }
    }
    let transfer = transfer_rows(&cells, &sorts);
    Ok(Report {
        machine: Machine::of(ctx),
        config: config.clone(),
        cells,
        transfer,
    })
}

/// The (gather, sort, emission) combinations swept: the naive gather does
/// not sort, so it runs with the first sort only.
pub fn variants(config: &SweepConfig) -> Vec<(GatherMode, SortMode, Emission)> {
    let mut out = Vec::new();
    for &gather in &config.gathers {
        for (i, &sort) in config.sorts.iter().enumerate() {
            if gather == GatherMode::Naive && (i > 0 || sort == SortMode::Gpu) {
                continue;
            }
            for &emit in &config.emits {
                out.push((gather, sort, emit));
            }
        }
    }
    out
}

/// The paper's improved method: the sorted range, sorted on the CPU.
fn is_paper_sorted(cell: &Cell) -> bool {
    cell.gather == GatherMode::Sorted && cell.sort == SortMode::Cpu
}

fn skipped(s: &Settings) -> Cell {
    Cell {
        size: s.photon_map_side,
        depth: s.trace_depth,
        gather: s.gather,
        sort: s.sort,
        emit: s.emit,
        status: CellStatus::Skipped,
        frames: 0,
        photon_pass_ms: 0.0,
        download_ms: 0.0,
        sort_ms: 0.0,
        qsort_ms: 0.0,
        upload_ms: 0.0,
        gpu_sort_ms: 0.0,
        gather_ms: 0.0,
        walk_ms: 0.0,
        direct_ms: 0.0,
        photon_gather_ms: 0.0,
        resolve_ms: 0.0,
        readback_ms: 0.0,
        frame_ms: 0.0,
        fps: 0.0,
        visited_per_query: 0.0,
        contributing_per_query: 0.0,
        stored: 0,
        stored_fraction: 0.0,
        download_bytes: 0,
        upload_bytes: 0,
    }
}

/// Warm-up, timed frames, medians; for the sorted gather also the map as
/// downloaded, for the standalone sorts.
fn measure_cell(
    renderer: &mut Renderer,
    config: &SweepConfig,
) -> Result<(Cell, Option<Vec<crate::photon::Photon>>)> {
    let s = renderer.settings().clone();
    let first = renderer.render()?;
    let over_budget = first.stats.timings_ms.total > config.budget_s * 1e3;
    let mut frames = vec![first];
    if !over_budget {
        for _ in 1..config.warmup {
            renderer.render()?;
        }
        // The first frame was warm-up (it includes shader compilation).
        frames.clear();
        for _ in 0..config.frames {
            frames.push(renderer.render()?);
        }
    }
    let median_of = |f: fn(&crate::Stats) -> f64| median(frames.iter().map(|fr| f(&fr.stats)));
    let frame_ms = median_of(|s| s.timings_ms.total);
    let last = &frames[frames.len() - 1].stats;
    let cell = Cell {
        size: s.photon_map_side,
        depth: s.trace_depth,
        gather: s.gather,
        sort: s.sort,
        emit: s.emit,
        status: if over_budget {
            CellStatus::OverBudget
        } else {
            CellStatus::Measured
        },
        frames: frames.len() as u32,
        photon_pass_ms: median_of(|s| s.timings_ms.photon_pass),
        download_ms: median_of(|s| s.timings_ms.download),
        sort_ms: median_of(|s| s.timings_ms.sort),
        qsort_ms: 0.0,
        upload_ms: median_of(|s| s.timings_ms.upload),
        gpu_sort_ms: median_of(|s| s.timings_ms.gpu_sort),
        gather_ms: median_of(|s| s.timings_ms.gather),
        walk_ms: median_of(|s| s.timings_ms.gather_walk),
        direct_ms: median_of(|s| s.timings_ms.gather_direct),
        photon_gather_ms: median_of(|s| s.timings_ms.gather_photons),
        resolve_ms: median_of(|s| s.timings_ms.gather_resolve),
        readback_ms: median_of(|s| s.timings_ms.readback),
        frame_ms,
        fps: 1e3 / frame_ms,
        visited_per_query: last.gather.visited_per_query_mean,
        contributing_per_query: last.gather.contributing_per_query_mean,
        stored: last.photons.stored,
        stored_fraction: last.photons.stored_fraction,
        download_bytes: last.transfer.download_bytes,
        upload_bytes: last.transfer.upload_bytes,
    };
    let map = (s.gather == GatherMode::Sorted && s.sort == SortMode::Cpu)
        .then(|| renderer.downloaded_map())
        .transpose()?;
    Ok((cell, map))
}

fn median_sort_ms(
    map: &[crate::photon::Photon],
    repeats: u32,
    sort: impl Fn(&mut [crate::photon::Photon]),
) -> f64 {
    let times = (0..repeats.max(1)).map(|_| {
        let mut copy = map.to_vec();
        let start = Instant::now();
        sort(&mut copy);
        start.elapsed().as_secs_f64() * 1e3
    });
    median(times)
}

pub fn median(values: impl Iterator<Item = f64>) -> f64 {
    let mut v: Vec<f64> = values.collect();
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        0.5 * (v[n / 2 - 1] + v[n / 2])
    }
}

/// Table 1a from the sorted cells: the round trip does not depend on the
/// depth, so each size takes the median over its measured sorted cells.
fn transfer_rows(cells: &[Cell], sorts: &[(u32, f64, f64)]) -> Vec<TransferRow> {
    let mut rows = Vec::new();
    for &(size, sort_ms, qsort_ms) in sorts {
        let of_size: Vec<&Cell> = cells
            .iter()
            .filter(|c| c.size == size && is_paper_sorted(c) && c.status != CellStatus::Skipped)
            .collect();
        let download_ms = median(of_size.iter().map(|c| c.download_ms));
        let upload_ms = median(of_size.iter().map(|c| c.upload_ms));
        let c = of_size[0];
        let bytes_moved = c.download_bytes + c.upload_bytes;
        rows.push(TransferRow {
            size,
            stored: c.stored,
            download_ms,
            upload_ms,
            bytes_moved,
            gb_per_s: bytes_moved as f64 / ((download_ms + upload_ms) * 1e-3).max(1e-9) / 1e9,
            sort_ms,
            qsort_ms,
        });
    }
    rows.sort_by_key(|r| r.size);
    rows
}
