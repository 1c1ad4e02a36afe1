//! The GPU-resident sort: photon pass → the stored photons' entries (one a
//! photon, keyed by its coordinate or, for the grid gather, its cell),
//! compacted → stable LSD radix sort of (key, slot) pairs, 4 bits a pass →
//! entries permuted into key order (and, for the grid gather, the cell
//! table: each non-empty cell's first slot, then a suffix minimum), all on
//! the device, so a frame never crosses the bus. Every step is a dispatch
//! behind an explicit barrier.
//!
//! Only stored photons are sorted (in the pool most slots are sentinels):
//! how many entries there are is known only on the device, so the entries'
//! scan writes a [`SortCount`] and the passes after it are dispatched
//! indirectly from it and read it: their work follows the entries, not the
//! map's size.
//!
//! The scatter is stable because each invocation walks one block of
//! consecutive elements in order (`glsl/radix_common.glsl`); nothing depends
//! on the subgroup size or on shared-memory capacity beyond the scans' 1 KiB.

use super::Grid;
use crate::abi::{SORT_KEY_CELL, SORT_KEY_COORD};
use crate::gpu::{
    Access, Barrier, Binding, Buffer, BufferUsage, ComputePipeline, Context, GpuError, MemoryKind,
    Recorder,
};
use crate::shaders;

use std::sync::Arc;

use crate::abi::{RADIX_BITS, RADIX_BLOCK};
const RADIX_BUCKETS: u64 = crate::abi::RADIX_BUCKETS as u64;

pub use crate::abi::SortParams;

pub use crate::abi::SortCount;

/// What photons are sorted by.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SortKey {
    /// `position[axis]` (the sorted gather).
    Coordinate { axis: u32 },
    /// The grid cell a photon is filed in (the grid gather).
    Cell(Grid),
}

pub struct GpuSort {
    count_pass: ComputePipeline,
    scan_pass: ComputePipeline,
    keys_pass: ComputePipeline,
    histogram_pass: ComputePipeline,
    scatter_pass: ComputePipeline,
    permute_pass: ComputePipeline,
    cell_scan_pass: ComputePipeline,
    keys: [Buffer; 2],
    values: [Buffer; 2],
    /// Per block of photon slots: its entries, then (scanned) its offset.
    block_entries: Buffer,
    histogram: Buffer,
    /// How many entries the sort holds (a `SortCount`, written on the
    /// device; indirect dispatch arguments).
    entry_count: Buffer,
    /// Where the histograms' scans put their totals (unused).
    scan_total: Buffer,
    capacity: u32,
    ctx: Arc<Context>,
}

/// A 1-D dispatch of `n` invocations as a 2-D grid of 64-wide groups, so
/// that more than 65535 groups fit (`groups_for` in glsl/radix_common.glsl).
fn groups_for(n: u32) -> (u32, u32) {
    let groups = n.div_ceil(crate::abi::LINEAR_GROUP).max(1);
    (groups.min(65535), groups.div_ceil(65535))
}

impl SortCount {
    /// What `entries` entries take (`sort_count_of` in
    /// glsl/radix_common.glsl).
    pub fn of(entries: u32) -> Self {
        let blocks = entries.div_ceil(RADIX_BLOCK);
        let (b, e) = (groups_for(blocks), groups_for(entries));
        Self {
            entries,
            blocks,
            block_groups_x: b.0,
            block_groups_y: b.1,
            block_groups_z: 1,
            entry_groups_x: e.0,
            entry_groups_y: e.1,
            entry_groups_z: 1,
        }
    }
}

/// Where the indirect dispatches' arguments lie in a `SortCount`.
const BLOCK_GROUPS: u64 = std::mem::offset_of!(SortCount, block_groups_x) as u64;
const ENTRY_GROUPS: u64 = std::mem::offset_of!(SortCount, entry_groups_x) as u64;
const SORT_COUNT_BYTES: u64 = std::mem::size_of::<SortCount>() as u64;

impl GpuSort {
    /// Pipelines and scratch for sorting up to `capacity` entries.
    pub fn new(ctx: &Arc<Context>, capacity: u32) -> Result<Self, GpuError> {
        let pipeline = |name: &str, spirv: &[u8]| ComputePipeline::new(ctx, name, spirv, &[]);
        let capacity = capacity.max(1);
        let usage = BufferUsage::STORAGE | BufferUsage::TRANSFER_SRC | BufferUsage::TRANSFER_DST;
        let scratch = |name: &str, words: u64| {
            Buffer::new(ctx, name, words * 4, usage, MemoryKind::DeviceLocal)
        };
        let blocks = capacity.div_ceil(RADIX_BLOCK) as u64;
        Ok(Self {
            count_pass: pipeline("radix count", shaders::RADIX_COUNT)?,
            scan_pass: pipeline("radix scan", shaders::RADIX_SCAN)?,
            keys_pass: pipeline("radix keys", shaders::RADIX_KEYS)?,
            histogram_pass: pipeline("radix histogram", shaders::RADIX_HISTOGRAM)?,
            scatter_pass: pipeline("radix scatter", shaders::RADIX_SCATTER)?,
            permute_pass: pipeline("photon permute", shaders::PHOTON_PERMUTE)?,
            cell_scan_pass: pipeline("cell table scan", shaders::CELL_TABLE_SCAN)?,
            keys: [
                scratch("sort keys A", capacity as u64)?,
                scratch("sort keys B", capacity as u64)?,
            ],
            values: [
                scratch("sort values A", capacity as u64)?,
                scratch("sort values B", capacity as u64)?,
            ],
            block_entries: scratch("sort block entries", blocks)?,
            histogram: scratch("sort histogram", blocks * RADIX_BUCKETS)?,
            entry_count: Buffer::new(
                ctx,
                "sort entry count",
                SORT_COUNT_BYTES,
                usage | BufferUsage::INDIRECT,
                MemoryKind::DeviceLocal,
            )?,
            scan_total: Buffer::new(
                ctx,
                "sort scan total",
                SORT_COUNT_BYTES,
                usage,
                MemoryKind::DeviceLocal,
            )?,
            capacity,
            ctx: ctx.clone(),
        })
    }

    /// Entries the sort can hold.
    pub fn capacity(&self) -> u32 {
        self.capacity
    }

    /// The push constants for sorting `photon_count` slots' entries by `key`.
    fn params(photon_count: u32, key: &SortKey) -> SortParams {
        let mut p = SortParams {
            photon_count,
            ..Default::default()
        };
        match key {
            SortKey::Coordinate { axis } => {
                p.key_kind = SORT_KEY_COORD;
                p.sort_axis = *axis;
            }
            SortKey::Cell(grid) => {
                p.key_kind = SORT_KEY_CELL;
                p.grid_min = grid.min.into();
                p.inv_cell_size = grid.inv_cell_size.into();
                p.grid_dims = grid.dims.into();
                p.cell_count = grid.cell_count();
            }
        }
        p
    }

    /// Bits the keys can have: all 32 for coordinates, enough for the last
    /// cell for cells.
    fn key_bits(key: &SortKey) -> u32 {
        match key {
            SortKey::Coordinate { .. } => 32,
            SortKey::Cell(grid) => 32 - (grid.cell_count() - 1).leading_zeros(),
        }
    }

    /// Records the scan of `words` into exclusive prefix sums in place, and
    /// of their total into `total` (a `SortCount`): the first `length`
    /// words, or with 0 a radix pass's histogram over `entry_count`'s blocks.
    fn record_scan(
        &self,
        rec: &mut Recorder<'_>,
        params: SortParams,
        words: &Buffer,
        length: u32,
        total: &Buffer,
    ) {
        let p = SortParams {
            scan_length: length,
            ..params
        };
        let entries = if length == 0 {
            &self.entry_count
        } else {
            &self.scan_total // not read
        };
        rec.bind(
            &self.scan_pass,
            &[
                ("Words", Binding::Buffer(words)),
                ("Total", Binding::Buffer(total)),
                ("Entries", Binding::Buffer(entries)),
            ],
            bytemuck::bytes_of(&p),
        );
        rec.dispatch(1, 1, 1);
    }

    /// Records the radix passes over `keys[0]`/`values[0]` (already
    /// written, as many as `entry_count` holds); returns which pair holds
    /// the result.
    fn record_passes(&self, rec: &mut Recorder<'_>, params: SortParams, bits: u32) -> usize {
        let passes = bits.div_ceil(RADIX_BITS).max(1);
        let mut src = 0;
        for pass in 0..passes {
            let p = SortParams {
                shift: pass * RADIX_BITS,
                ..params
            };
            let bytes = bytemuck::bytes_of(&p);
            let dst = 1 - src;
            rec.bind(
                &self.histogram_pass,
                &[
                    ("Keys", Binding::Buffer(&self.keys[src])),
                    ("Histogram", Binding::Buffer(&self.histogram)),
                    ("Count", Binding::Buffer(&self.entry_count)),
                ],
                bytes,
            );
            rec.dispatch_indirect(&self.entry_count, BLOCK_GROUPS);
            rec.barrier(&[Barrier::buffer(
                &self.histogram,
                Access::ComputeShaderWrite,
                Access::ComputeShaderWrite,
            )]);
            self.record_scan(rec, p, &self.histogram, 0, &self.scan_total);
            rec.barrier(&[Barrier::buffer(
                &self.histogram,
                Access::ComputeShaderWrite,
                Access::ComputeShaderRead,
            )]);
            rec.bind(
                &self.scatter_pass,
                &[
                    ("KeysIn", Binding::Buffer(&self.keys[src])),
                    ("ValuesIn", Binding::Buffer(&self.values[src])),
                    ("KeysOut", Binding::Buffer(&self.keys[dst])),
                    ("ValuesOut", Binding::Buffer(&self.values[dst])),
                    ("Histogram", Binding::Buffer(&self.histogram)),
                    ("Count", Binding::Buffer(&self.entry_count)),
                ],
                bytes,
            );
            rec.dispatch_indirect(&self.entry_count, BLOCK_GROUPS);
            // The next pass reads what this one wrote, and overwrites what
            // this one read (the histogram included).
            rec.barrier(&[Barrier::memory(
                Access::ComputeShaderWrite,
                Access::ComputeShaderWrite,
            )]);
            src = dst;
        }
        src
    }

    /// Records the whole sort of the entries of the first `photon_count`
    /// slots of `photons` (just written by a compute pass) into `sorted`,
    /// then (sorted gather) sentinels up to `photon_count`; for a cell key
    /// also the table `cell_starts` (cell_count + 1 entries).
    pub fn record(
        &self,
        rec: &mut Recorder<'_>,
        photons: &Buffer,
        photon_count: u32,
        key: &SortKey,
        sorted: &Buffer,
        cell_starts: &Buffer,
    ) {
        let params = Self::params(photon_count, key);
        assert!(
            photon_count <= self.capacity,
            "sort of {photon_count} photons' entries > capacity {}",
            self.capacity
        );
        let bytes = bytemuck::bytes_of(&params);
        let blocks = photon_count.div_ceil(RADIX_BLOCK);
        let photon_blocks = groups_for(blocks);
        let compute_to_compute =
            Barrier::memory(Access::ComputeShaderWrite, Access::ComputeShaderWrite);
        rec.barrier(&[compute_to_compute]);
        rec.bind(
            &self.count_pass,
            &[
                ("PhotonMap", Binding::Buffer(photons)),
                ("BlockEntries", Binding::Buffer(&self.block_entries)),
            ],
            bytes,
        );
        rec.dispatch(photon_blocks.0, photon_blocks.1, 1);
        rec.barrier(&[compute_to_compute]);
        self.record_scan(rec, params, &self.block_entries, blocks, &self.entry_count);
        rec.barrier(&[
            compute_to_compute,
            Barrier::buffer(
                &self.entry_count,
                Access::ComputeShaderWrite,
                Access::IndirectCommandRead,
            ),
        ]);
        rec.bind(
            &self.keys_pass,
            &[
                ("PhotonMap", Binding::Buffer(photons)),
                ("BlockOffsets", Binding::Buffer(&self.block_entries)),
                ("Keys", Binding::Buffer(&self.keys[0])),
                ("Values", Binding::Buffer(&self.values[0])),
            ],
            bytes,
        );
        rec.dispatch(photon_blocks.0, photon_blocks.1, 1);
        rec.barrier(&[compute_to_compute]);
        let result = self.record_passes(rec, params, Self::key_bits(key));
        let cells = matches!(key, SortKey::Cell(_));
        if cells {
            // Every cell starts as empty (~0; the scan makes that the end of
            // the entries); the permute pass writes the non-empty cells'
            // first slots over that. (The last frame's gather read the table.)
            rec.barrier(&[Barrier::buffer(
                cell_starts,
                Access::ComputeShaderRead,
                Access::TransferWrite,
            )]);
            rec.fill_buffer(cell_starts, u32::MAX);
            rec.barrier(&[Barrier::buffer(
                cell_starts,
                Access::TransferWrite,
                Access::ComputeShaderWrite,
            )]);
        }
        rec.bind(
            &self.permute_pass,
            &[
                ("PhotonMap", Binding::Buffer(photons)),
                ("Keys", Binding::Buffer(&self.keys[result])),
                ("Values", Binding::Buffer(&self.values[result])),
                ("Sorted", Binding::Buffer(sorted)),
                ("CellStarts", Binding::Buffer(cell_starts)),
                ("Count", Binding::Buffer(&self.entry_count)),
            ],
            bytes,
        );
        if cells {
            // The entries; then the table's suffix minimum.
            rec.dispatch_indirect(&self.entry_count, ENTRY_GROUPS);
            rec.barrier(&[Barrier::buffer(
                cell_starts,
                Access::ComputeShaderWrite,
                Access::ComputeShaderWrite,
            )]);
            rec.bind(
                &self.cell_scan_pass,
                &[
                    ("CellStarts", Binding::Buffer(cell_starts)),
                    ("Count", Binding::Buffer(&self.entry_count)),
                ],
                bytes,
            );
            rec.dispatch(1, 1, 1);
        } else {
            // Every slot: the entries, then sentinels.
            let g = groups_for(photon_count);
            rec.dispatch(g.0, g.1, 1);
        }
    }

    /// Sorts `keys` on the device (values are their indices) and returns the
    /// sorted (keys, values): the radix passes alone, for tests and benches.
    pub fn sort_keys(&self, keys: &[u32]) -> Result<(Vec<u32>, Vec<u32>), GpuError> {
        let count = keys.len() as u32;
        assert!(
            count <= self.capacity,
            "sort of {count} > capacity {}",
            self.capacity
        );
        let bytes = keys.len() as u64 * 4;
        let mut upload = Buffer::new(
            &self.ctx,
            "sort test upload",
            bytes * 2 + SORT_COUNT_BYTES,
            BufferUsage::TRANSFER_SRC,
            MemoryKind::Upload,
        )?;
        let indices: Vec<u32> = (0..count).collect();
        let mut staged = keys.to_vec();
        staged.extend_from_slice(&indices);
        staged.extend_from_slice(bytemuck::cast_slice(&[SortCount::of(count)]));
        upload.write(&staged)?;
        let download = |name: &str| {
            Buffer::new(
                &self.ctx,
                name,
                bytes.max(4),
                BufferUsage::TRANSFER_DST,
                MemoryKind::Readback,
            )
        };
        let (keys_out, values_out) = (download("sort test keys")?, download("sort test values")?);
        let params = SortParams::default();
        self.ctx.submit_and_wait(|rec| {
            rec.copy_buffer_region(&upload, 0, &self.keys[0], 0, bytes);
            rec.copy_buffer_region(&upload, bytes, &self.values[0], 0, bytes);
            rec.copy_buffer_region(&upload, 2 * bytes, &self.entry_count, 0, SORT_COUNT_BYTES);
            rec.barrier(&[
                Barrier::memory(Access::TransferWrite, Access::ComputeShaderWrite),
                Barrier::buffer(
                    &self.entry_count,
                    Access::TransferWrite,
                    Access::IndirectCommandRead,
                ),
            ]);
            let result = self.record_passes(rec, params, 32);
            rec.barrier(&[Barrier::memory(
                Access::ComputeShaderWrite,
                Access::TransferRead,
            )]);
            rec.copy_buffer(&self.keys[result], &keys_out, bytes);
            rec.copy_buffer(&self.values[result], &values_out, bytes);
            rec.barrier(&[Barrier::memory(Access::TransferWrite, Access::HostRead)]);
            Ok(())
        })?;
        let mut k: Vec<u32> = keys_out.read_vec()?;
        let mut v: Vec<u32> = values_out.read_vec()?;
        k.truncate(keys.len());
        v.truncate(keys.len());
        Ok((k, v))
    }
}
