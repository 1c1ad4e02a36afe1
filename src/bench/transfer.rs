//! `caustics bench --transfer`: the bus round trip in isolation. For each
//! photon-map size, the median over many repeats (GPU timestamps for the
//! copies, the CPU clock for the host side) of
//! - download: device-local → host-visible staging copy, then invalidate and
//!   read it into host memory;
//! - upload: host write into staging and flush, then copy to device-local;
//! - the variants a discrete-GPU user asks about: staging in the other kind
//!   of host-visible memory (host-cached for upload, write-combined for
//!   download, where the device has both), the copy split into chunks, and a
//!   shader writing straight into host-visible memory (no copy);
//! - a plain memcpy of the same bytes, the floor on this machine;
//!
//! and the share of a frame (sorted gather, depth 2) that the round trip is.

use super::{median, Machine};
use crate::error::Result;
use crate::gpu::{
    Access, Barrier, Binding, Buffer, BufferUsage, ComputePipeline, Context, MemoryKind,
    TimestampQueries,
};
use crate::photon::Photon;
use crate::render::{GatherMode, Renderer, Settings};
use crate::scene::Scene;
use crate::shaders;
use serde::Serialize;
use std::fmt::Write;
use std::sync::Arc;
use std::time::Instant;

const PHOTON_BYTES: u64 = std::mem::size_of::<Photon>() as u64;

#[derive(Clone, Debug, Serialize)]
pub struct TransferConfig {
    /// Photon-map sides N: N×N photons of 32 bytes each.
    pub sizes: Vec<u32>,
    pub repeats: u32,
    /// Copies the chunked variant splits one transfer into.
    pub chunks: u64,
    /// The frame the round trip is a share of.
    pub width: u32,
    pub height: u32,
    pub depth: u32,
}

impl Default for TransferConfig {
    fn default() -> Self {
        Self {
            sizes: vec![64, 128, 256, 512, 1024],
            repeats: 20,
            chunks: 16,
            width: 512,
            height: 512,
            depth: 2,
        }
    }
}

/// One way of moving the map, medians in ms.
#[derive(Clone, Debug, Serialize)]
pub struct Variant {
    pub name: String,
    /// GPU timestamps: the copy or the dispatch.
    pub gpu_ms: f64,
    /// CPU clock: mapping-side work (write + flush, or invalidate + read).
    pub host_ms: f64,
    /// CPU clock: submit to the data in place, host work included.
    pub wall_ms: f64,
    /// bytes / wall.
    pub gb_per_s: f64,
    /// The memory type the host-visible side got.
    pub memory: String,
}

#[derive(Clone, Debug, Serialize)]
pub struct SizeRow {
    pub size: u32,
    pub bytes: u64,
    pub variants: Vec<Variant>,
    pub memcpy_ms: f64,
    pub memcpy_gb_per_s: f64,
    /// A full frame at this map size (sorted gather), and the share of it
    /// that download + upload took.
    pub frame_ms: f64,
    pub frame_round_trip_ms: f64,
    pub round_trip_share: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct TransferReport {
    pub machine: Machine,
    pub config: TransferConfig,
    pub rows: Vec<SizeRow>,
    /// What this device could not show (e.g. a single memory type).
    pub notes: Vec<String>,
}

/// One measured transfer, ms.
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    /// GPU timestamps around the copy or dispatch.
    pub gpu_ms: f64,
    /// CPU clock: the mapping-side work.
    pub host_ms: f64,
    /// CPU clock: the whole transfer.
    pub wall_ms: f64,
}

/// The buffers of one map size and a GPU timer: each call is one measured
/// transfer.
pub struct RoundTrip {
    ctx: Arc<Context>,
    bytes: u64,
    device_local: Buffer,
    readback: Buffer,
    upload: Buffer,
    queries: TimestampQueries,
    host: Vec<u8>,
}

impl RoundTrip {
    pub fn new(ctx: &Arc<Context>, bytes: u64) -> Result<Self> {
        let (src, dst, storage) = (
            BufferUsage::TRANSFER_SRC,
            BufferUsage::TRANSFER_DST,
            BufferUsage::STORAGE,
        );
        Ok(Self {
            ctx: ctx.clone(),
            bytes,
            device_local: Buffer::new(
                ctx,
                "transfer device-local",
                bytes,
                storage | src | dst,
                MemoryKind::DeviceLocal,
            )?,
            // Both staging buffers may be copied either way, so each can
            // stand in for the other kind of host memory.
            readback: Buffer::new(
                ctx,
                "transfer readback",
                bytes,
                storage | src | dst,
                MemoryKind::Readback,
            )?,
            upload: Buffer::new(ctx, "transfer upload", bytes, src | dst, MemoryKind::Upload)?,
            queries: TimestampQueries::new(ctx, 2)?,
            host: (0..bytes).map(|i| (i * 31 % 251) as u8).collect(),
        })
    }

    /// Times one submission of `record` between two timestamps.
    fn timed(&self, record: impl FnOnce(&mut crate::gpu::Recorder<'_>)) -> Result<f64> {
        let mut timeline = crate::gpu::Timeline::new(&self.queries);
        self.ctx.submit_and_wait(|rec| {
            timeline.start(rec);
            record(rec);
            timeline.end(rec, "transfer");
            Ok(())
        })?;
        Ok(timeline.read()?.ms("transfer"))
    }

    /// Device-local → `staging` in `chunks` copies, then the host reads it.
    pub fn download(&mut self, to_upload_memory: bool, chunks: u64) -> Result<Sample> {
        let start = Instant::now();
        let staging = if to_upload_memory {
            &self.upload
        } else {
            &self.readback
        };
        let (device_local, bytes) = (&self.device_local, self.bytes);
        let gpu = self.timed(|rec| {
            rec.barrier(&[Barrier::buffer(
                device_local,
                Access::TransferWrite,
                Access::TransferRead,
            )]);
            rec.copy_buffer_chunked(device_local, staging, bytes, chunks);
            rec.barrier(&[Barrier::memory(Access::TransferWrite, Access::HostRead)]);
        })?;
        let host_start = Instant::now();
        let mapped = staging.read_bytes()?;
        self.host.copy_from_slice(&mapped[..bytes as usize]);
        let host = host_start.elapsed().as_secs_f64() * 1e3;
        Ok(Sample {
            gpu_ms: gpu,
            host_ms: host,
            wall_ms: start.elapsed().as_secs_f64() * 1e3,
        })
    }

    /// The host writes `staging`, then it is copied to device-local.
    pub fn upload(&mut self, from_readback_memory: bool, chunks: u64) -> Result<Sample> {
        let start = Instant::now();
        let host = {
            let staging = if from_readback_memory {
                &mut self.readback
            } else {
                &mut self.upload
            };
            let host_start = Instant::now();
            staging.write(&self.host)?;
            host_start.elapsed().as_secs_f64() * 1e3
        };
        let staging = if from_readback_memory {
            &self.readback
        } else {
            &self.upload
        };
        let (device_local, bytes) = (&self.device_local, self.bytes);
        let gpu = self.timed(|rec| {
            rec.barrier(&[Barrier::memory(Access::HostWrite, Access::TransferRead)]);
            rec.copy_buffer_chunked(staging, device_local, bytes, chunks);
            rec.barrier(&[Barrier::buffer(
                device_local,
                Access::TransferWrite,
                Access::TransferWrite,
            )]);
        })?;
        Ok(Sample {
            gpu_ms: gpu,
            host_ms: host,
            wall_ms: start.elapsed().as_secs_f64() * 1e3,
        })
    }

    /// A shader writes the map's bytes into `target`; for a host-visible
    /// target the host then reads it in place (no copy).
    fn shader_write(&mut self, pipeline: &ComputePipeline, host_visible: bool) -> Result<Sample> {
        let start = Instant::now();
        let target = if host_visible {
            &self.readback
        } else {
            &self.device_local
        };
        let words = (self.bytes / 4) as u32;
        let groups = pipeline.groups_for([words, 1, 1])[0];
        let (gx, gy) = (groups.min(65535), groups.div_ceil(65535));
        let push = [words, 3u32];
        let gpu = self.timed(|rec| {
            rec.barrier(&[Barrier::buffer(
                target,
                Access::TransferRead,
                Access::ComputeShaderWrite,
            )]);
            rec.bind(
                pipeline,
                &[("Values", Binding::Buffer(target))],
                bytemuck::cast_slice(&push),
            );
            rec.dispatch(gx, gy, 1);
            rec.barrier(&[Barrier::memory(
                Access::ComputeShaderWrite,
                Access::HostRead,
            )]);
        })?;
        let host_start = Instant::now();
        if host_visible {
            let mapped = self.readback.read_bytes()?;
            self.host.copy_from_slice(&mapped[..self.bytes as usize]);
        }
        let host = host_start.elapsed().as_secs_f64() * 1e3;
        Ok(Sample {
            gpu_ms: gpu,
            host_ms: host,
            wall_ms: start.elapsed().as_secs_f64() * 1e3,
        })
    }
}

/// Runs the study; `progress(done, total, label)` before each size.
pub fn run_transfer(
    ctx: &Arc<Context>,
    scene: &Scene,
    config: &TransferConfig,
    base: &Settings,
    progress: &mut dyn FnMut(usize, usize, &str),
) -> Result<TransferReport> {
    check_sizes(ctx, &config.sizes)?;
    let fill = ComputePipeline::new(ctx, "transfer fill", shaders::TEST_FILL, &[])?;
    let mut rows = Vec::new();
    let mut notes = Vec::new();
    for (i, &size) in config.sizes.iter().enumerate() {
        progress(i, config.sizes.len(), &format!("transfer {size}²"));
        let bytes = size as u64 * size as u64 * PHOTON_BYTES;
        let mut bench = RoundTrip::new(ctx, bytes)?;
        if i == 0 && bench.readback.memory_properties() == bench.upload.memory_properties() {
            notes.push(format!(
                "this device gives readback and upload staging the same memory type ({}), \
                 so the cached / write-combined variants measure the same memory",
                bench.readback.memory_properties()
            ));
        }
        let variants = measure_variants(&mut bench, config, &fill)?;
        drop(bench);
        let memcpy_ms = memcpy_ms(bytes, config.repeats);
        let settings = Settings {
            photon_map_side: size,
            size: crate::render::ImageSize {
                width: config.width,
                height: config.height,
            },
            trace_depth: config.depth,
            gather: GatherMode::Sorted,
            ..base.clone()
        };
        let (frame_ms, round_trip_ms) = match Renderer::new(ctx, scene, &settings) {
            Ok(mut renderer) => {
                renderer.render()?; // warm-up
                let t = renderer.render()?.stats.timings_ms;
                (t.total, t.download + t.upload)
            }
            Err(crate::Error::PhotonMapTooLarge { .. }) => {
                notes.push(format!(
                    "{size}²: no frame, the map is larger than the device allows"
                ));
                (0.0, 0.0)
            }
            Err(e) => return Err(e),
        };
        rows.push(SizeRow {
            size,
            bytes,
            variants,
            memcpy_ms,
            memcpy_gb_per_s: bytes as f64 / (memcpy_ms * 1e-3).max(1e-12) / 1e9,
            frame_ms,
            frame_round_trip_ms: round_trip_ms,
            round_trip_share: if frame_ms > 0.0 {
                round_trip_ms / frame_ms
            } else {
                0.0
            },
        });
    }
    Ok(TransferReport {
        machine: Machine::of(ctx),
        config: config.clone(),
        rows,
        notes,
    })
}

/// Every size up front: one the device cannot hold is the request's fault
/// (exit 2, with the limit), not a device failure halfway through.
fn check_sizes(ctx: &Context, sizes: &[u32]) -> Result<()> {
    if sizes.is_empty() || sizes.contains(&0) {
        return Err(crate::Error::InvalidSettings(
            "the size list must hold photon-map sides ≥ 1, e.g. --sizes 64,256".into(),
        ));
    }
    let max_side = crate::render::max_photon_map_side(ctx);
    if let Some(&side) = sizes.iter().find(|&&side| side > max_side) {
        return Err(crate::Error::InvalidSettings(format!(
            "a {side}×{side} photon map is more than {} holds in one buffer; use --sizes up to {max_side}",
            ctx.info().name
        )));
    }
    Ok(())
}

/// Every way of moving the map across, each a median of `config.repeats`
/// after one untimed run (first touch of fresh pages is not the steady state).
fn measure_variants(
    bench: &mut RoundTrip,
    config: &TransferConfig,
    fill: &ComputePipeline,
) -> Result<Vec<Variant>> {
    let bytes = bench.bytes;
    let (rb, up) = (
        bench.readback.memory_properties(),
        bench.upload.memory_properties(),
    );
    let mut variants = Vec::new();
    let mut run = |name: &str,
                   memory: String,
                   f: &mut dyn FnMut(&mut RoundTrip) -> Result<Sample>|
     -> Result<()> {
        f(bench)?;
        let samples = (0..config.repeats.max(1))
            .map(|_| f(bench))
            .collect::<Result<Vec<_>>>()?;
        let wall = median(samples.iter().map(|s| s.wall_ms));
        variants.push(Variant {
            name: name.into(),
            gpu_ms: median(samples.iter().map(|s| s.gpu_ms)),
            host_ms: median(samples.iter().map(|s| s.host_ms)),
            wall_ms: wall,
            gb_per_s: bytes as f64 / (wall * 1e-3).max(1e-12) / 1e9,
            memory,
        });
        Ok(())
    };
    let chunks = config.chunks;
    run("download", rb.clone(), &mut |b| b.download(false, 1))?;
    run("upload", up.clone(), &mut |b| b.upload(false, 1))?;
    run(
        "download via upload-kind (write-combined) memory",
        up.clone(),
        &mut |b| b.download(true, 1),
    )?;
    run(
        "upload via readback-kind (host-cached) memory",
        rb.clone(),
        &mut |b| b.upload(true, 1),
    )?;
    run(
        &format!("download in {chunks} chunks"),
        rb.clone(),
        &mut |b| b.download(false, chunks),
    )?;
    run(
        &format!("upload in {chunks} chunks"),
        up.clone(),
        &mut |b| b.upload(false, chunks),
    )?;
    run(
        "shader writes device-local (dispatch only; a download follows)",
        "device-local".into(),
        &mut |b| b.shader_write(fill, false),
    )?;
    run(
        "shader writes host-visible, host reads in place (no copy)",
        rb.clone(),
        &mut |b| b.shader_write(fill, true),
    )?;
    Ok(variants)
}

/// The same bytes copied by this CPU: the floor a staged round trip pays.
fn memcpy_ms(bytes: u64, repeats: u32) -> f64 {
    let src = vec![7u8; bytes as usize];
    let mut dst = vec![0u8; bytes as usize];
    dst.copy_from_slice(&src);
    median((0..repeats.max(1)).map(|_| {
        let start = Instant::now();
        dst.copy_from_slice(std::hint::black_box(&src));
        std::hint::black_box(&dst);
        start.elapsed().as_secs_f64() * 1e3
    }))
}

impl TransferReport {
    pub fn markdown(&self) -> String {
        let mut out = format!(
            "{}; medians of {} repeats\n\n",
            self.machine, self.config.repeats
        );
        let _ = writeln!(
            out,
            "| photon map | bytes | variant | GPU ms | host ms | wall ms | GB/s (wall) |"
        );
        let _ = writeln!(out, "|---|---|---|---|---|---|---|");
        for r in &self.rows {
            for v in &r.variants {
                let _ = writeln!(
                    out,
                    "| {0}×{0} | {1} | {2} | {3:.3} | {4:.3} | {5:.3} | {6:.2} |",
                    r.size, r.bytes, v.name, v.gpu_ms, v.host_ms, v.wall_ms, v.gb_per_s
                );
            }
            let _ = writeln!(
                out,
                "| {0}×{0} | {1} | memcpy on this CPU | — | {2:.3} | {2:.3} | {3:.2} |",
                r.size, r.bytes, r.memcpy_ms, r.memcpy_gb_per_s
            );
        }
        let _ = writeln!(
            out,
            "\n| photon map | frame ms (sorted, depth {}, {}×{}) | download + upload ms | share of the frame |",
            self.config.depth, self.config.width, self.config.height
        );
        let _ = writeln!(out, "|---|---|---|---|");
        for r in &self.rows {
            let _ = writeln!(
                out,
                "| {0}×{0} | {1:.1} | {2:.3} | {3:.2} % |",
                r.size,
                r.frame_ms,
                r.frame_round_trip_ms,
                100.0 * r.round_trip_share
            );
        }
        for n in &self.notes {
            let _ = writeln!(out, "\nNote: {n}");
        }
        out
    }
}
