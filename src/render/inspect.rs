//! What a renderer shows of itself, for tests and measurements: the maps and
//! tables of the last pass (each copied out through its own readback, apart
//! from the frame's staging), the scene as uploaded, and the passes' push
//! and specialization constants.

use super::*;

impl Renderer {
    /// The unsorted photon map as pass 1 of the last frame left it (for
    /// inspection and tests; a separate copy, not part of a frame).
    pub fn photon_map(&self) -> Result<Vec<Photon>> {
        self.copy_out(&self.map.photons)
    }

    /// The map pass 2 of the last frame read (sorted and grid modes): the
    /// sorted photons, as many slots as it read.
    pub fn sorted_map(&self) -> Result<Vec<Photon>> {
        self.copy_out(&self.map.sorted_photons)
    }

    /// SPPM's per-pixel statistics after the last pass (one placeholder
    /// record with the pppm estimator).
    pub fn pixel_statistics(&self) -> Result<Vec<crate::abi::PixelStatistics>> {
        self.copy_out(&self.frame.pixel_stats)
    }

    /// The last pass's own gather counts per pixel (photons tested, gather
    /// queries, photons within the radius, PIXEL_DONE), before they were
    /// added into the sums.
    pub fn pass_gather_counts(&self) -> Result<Vec<[u32; 4]>> {
        self.copy_out(&self.frame.gather_counts)
    }

    /// Light tracing's targets in the last pass (`SplatTarget`, one
    /// placeholder record without `Splat::Direct`).
    pub fn splat_targets(&self) -> Result<Vec<crate::abi::SplatTarget>> {
        self.copy_out(&self.frame.splat_targets)
    }

    /// The last pass's own light-tracing sums, `SPLAT_WORDS` a pixel.
    pub fn pass_splat_words(&self) -> Result<Vec<u32>> {
        self.copy_out(&self.frame.splat_pass)
    }

    /// The fixed point the binning's sums are in (`splat::quanta_per_watt`).
    pub fn splat_quanta_per_watt(&self) -> f32 {
        self.quanta_per_watt
    }

    /// The grid gather's cell table of the last frame: its grid's cells'
    /// starts and the end (the buffer holds room for finer grids).
    pub fn cell_starts(&self) -> Result<Vec<u32>> {
        let mut table: Vec<u32> = self.copy_out(&self.map.cell_starts)?;
        table.truncate(self.grid.cell_count() as usize + 1);
        Ok(table)
    }

    /// A device-local buffer copied out through its own readback buffer, so
    /// the frame's staging (which `downloaded_map` reads) is left as it was.
    pub(super) fn copy_out<T: bytemuck::Pod>(&self, buffer: &Buffer) -> Result<Vec<T>> {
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
        Ok(self.map.photon_download.read_vec()?)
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
            width: s.size.width,
            height: s.size.height,
            photon_count,
            sort_axis: self.sort_axis,
            gather_radius: self.pass_gather_radius(),
            loop_probe: LOOP_PROBE,
            band_first_row: 0,
            band_rows: s.size.height,
            grid_min: self.grid.min.into(),
            _pad0: 0,
            cell_size: self.grid.cell_size.into(),
            inv_cell_size: self.grid.inv_cell_size.into(),
            grid_dims: self.grid.dims.into(),
            pass_index: self.pass_index,
            pass_seed: pass_seed(s.seed, self.pass_index),
            seed: s.seed,
            alpha: s.alpha,
            first_pass: (self.passes == 0) as u32,
            _pad1: 0,
            _pad2: 0,
        }
    }

    /// Pass 2's specialization: the scene's features and the modes.
    pub fn gather_constants(&self) -> GatherConstants {
        self.gather_constants
    }

    /// The aimed-emission cell table the photon pass reads (empty: uniform).
    pub fn emit_cells(&self) -> &[u32] {
        &self.emit_cells
    }

    /// The simulated water's grid as the passes read it (header words, then
    /// the control points), if the scene has one.
    pub fn water_grid(&self) -> Result<Option<Vec<f32>>> {
        match self.water_sim() {
            Some(sim) => Ok(Some(self.copy_out(sim.current())?)),
            None => Ok(None),
        }
    }
}
