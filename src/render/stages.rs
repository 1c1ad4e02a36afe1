//! One pass's stages as the method has them: pass 1 (trace photons), the
//! download into staging, the CPU sort, the upload, pass 2 (the gather) and
//! its sums; or, with the GPU sort, all of it in one submission. Each stage
//! records its commands and is timed by name (`stage`, `gpu::Timeline`).

use super::*;
use crate::gpu::{StageMillis, Timeline};

/// The names a pass's timeline gives its stages.
pub(super) mod stage {
    use crate::gpu::StageName;
    pub const PHOTON_PASS: StageName = "photon pass";
    pub const DOWNLOAD: StageName = "download";
    pub const UPLOAD: StageName = "upload";
    pub const GPU_SORT: StageName = "gpu sort";
    /// Pass 2 as one kernel.
    pub const GATHER: StageName = "gather";
    /// Pass 2's staged stages, band by band.
    pub const WALK: StageName = "gather walk";
    pub const DIRECT: StageName = "gather direct";
    pub const PHOTONS: StageName = "gather photons";
    pub const RESOLVE: StageName = "gather resolve";
    /// All of pass 2, in either form.
    pub const PASS_2: [StageName; 5] = [GATHER, WALK, DIRECT, PHOTONS, RESOLVE];
    /// Light tracing's binning (`Splat::Direct`).
    pub const SPLAT: StageName = "splat";
    pub const ACCUMULATE: StageName = "accumulate";
    /// The sums over passes copied to host-visible staging.
    pub const READBACK: StageName = "readback";
}

/// Timestamps a pass's timeline needs at most: the start, the photon pass,
/// the sort or upload, pass 2's stages, the splat and the sums.
pub(super) fn timestamp_capacity(gather_pass: &GatherPass) -> u32 {
    1 + 2 + gather_pass.timestamp_count() + 2
}

/// Pass 1's results as the host sees them.
pub(super) struct Traced {
    pub(super) counts: [u32; 4],
    pub(super) photon_pass_ms: f64,
    pub(super) download_ms: f64,
    pub(super) download_bytes: u64,
}

pub(super) struct Sorted {
    /// Slots pass 2 reads: the stored count (CPU sort) or the whole map
    /// (GPU sort, sentinels last).
    pub(super) count: u32,
    pub(super) sort_ms: f64,
    pub(super) host_copy_ms: f64,
    pub(super) gpu_sort_ms: f64,
}

pub(super) struct Gathered {
    pub(super) upload_ms: f64,
    pub(super) gather_ms: f64,
    pub(super) stages: StageTimes,
    pub(super) splat_ms: f64,
    pub(super) accumulate_ms: f64,
    pub(super) upload_bytes: u64,
}

impl Renderer {
    pub(super) fn sort_key(&self) -> SortKey {
        match self.settings.gather {
            GatherMode::Grid => SortKey::Cell(self.grid),
            _ => SortKey::Coordinate {
                axis: self.sort_axis,
            },
        }
    }

    /// Pass 1: clear the counters, trace, and make the map and the counters
    /// ready for transfer reads.
    pub(super) fn record_photon_pass(&self, rec: &mut Recorder<'_>) {
        let side = self.settings.photon_map_side;
        let params = self.photon_pass_params();
        rec.fill_buffer(&self.map.counters, 0);
        rec.barrier(&[
            Barrier::buffer(
                &self.map.counters,
                Access::TransferWrite,
                Access::ComputeShaderWrite,
            ),
            // The previous frame's reads of the map (its copy or its sort)
            // finish before this frame overwrites it.
            Barrier::buffer(
                &self.map.photons,
                Access::TransferRead,
                Access::ComputeShaderWrite,
            ),
            // ... and its light tracing's.
            Barrier::buffer(
                &self.map.photons,
                Access::ComputeShaderRead,
                Access::ComputeShaderWrite,
            ),
        ]);
        rec.bind(
            &self.photon_pass,
            &[
                ("SceneBuffer", Binding::Buffer(&self.scene_buffer)),
                ("PhotonMap", Binding::Buffer(&self.map.photons)),
                ("PhotonCounters", Binding::Buffer(&self.map.counters)),
                ("EmitCells", Binding::Buffer(&self.emit_buffer)),
                ("scene_texels", Binding::Texels(&self.scene_buffer)),
                ("water_grid", Binding::Texels(self.water_grid_buffer())),
                ("asset_texels", Binding::Texels(&self.assets)),
            ],
            bytemuck::bytes_of(&params),
        );
        let groups = side.div_ceil(WORKGROUP_SIDE);
        rec.dispatch(groups, groups, 1);
    }

    /// The counters (and, for the CPU sort, the map) into host-visible
    /// staging.
    pub(super) fn record_download(&self, rec: &mut Recorder<'_>, map: bool) {
        rec.barrier(&[
            Barrier::buffer(
                &self.map.photons,
                Access::ComputeShaderWrite,
                Access::TransferRead,
            ),
            Barrier::buffer(
                &self.map.counters,
                Access::ComputeShaderWrite,
                Access::TransferRead,
            ),
        ]);
        if map {
            rec.copy_buffer(
                &self.map.photons,
                &self.map.photon_download,
                self.map.photons.size(),
            );
        }
        rec.copy_buffer(
            &self.map.counters,
            &self.map.counters_readback,
            COUNTER_BYTES,
        );
        rec.barrier(&[Barrier::memory(Access::TransferWrite, Access::HostRead)]);
    }

    /// Pass 2 over `map`, the splat over the first `splat_count` slots of
    /// `splat_map` (every stored photon once), and the image and gather
    /// counts added into the sums over passes, each stage stamped by
    /// `timeline`.
    pub(super) fn record_gather(
        &self,
        rec: &mut Recorder<'_>,
        map: &Buffer,
        photon_count: u32,
        (splat_map, splat_count): (&Buffer, u32),
        timeline: &mut Timeline<'_>,
    ) {
        // The last pass's copy of the largest radius came before.
        rec.barrier(&[Barrier::buffer(
            &self.frame.largest_radius,
            Access::TransferRead,
            Access::TransferWrite,
        )]);
        // The last accumulate read the pass's splat sums.
        rec.barrier(&[Barrier::buffer(
            &self.frame.splat_pass,
            Access::ComputeShaderRead,
            Access::TransferWrite,
        )]);
        rec.fill_buffer(&self.frame.gather_counts, 0);
        rec.fill_buffer(&self.frame.largest_radius, 0);
        rec.fill_buffer(&self.frame.splat_pass, 0);
        rec.barrier(&[
            Barrier::buffer(
                &self.frame.largest_radius,
                Access::TransferWrite,
                Access::ComputeShaderWrite,
            ),
            // The last accumulate read them.
            Barrier::buffer(
                &self.frame.pixel_stats,
                Access::ComputeShaderRead,
                Access::ComputeShaderWrite,
            ),
            Barrier::image(
                &self.frame.image,
                Access::Nothing,
                Access::ComputeShaderWrite,
            ),
            Barrier::buffer(
                &self.frame.gather_counts,
                Access::TransferWrite,
                Access::ComputeShaderWrite,
            ),
            // The last pass's statistics, and a snapshot's copy of them.
            Barrier::buffer(
                &self.frame.pixel_stats,
                Access::ComputeShaderWrite,
                Access::ComputeShaderWrite,
            ),
            Barrier::buffer(
                &self.frame.pixel_stats,
                Access::TransferRead,
                Access::ComputeShaderWrite,
            ),
            // The last pass's splat and accumulate read the targets.
            Barrier::buffer(
                &self.frame.splat_targets,
                Access::ComputeShaderRead,
                Access::ComputeShaderWrite,
            ),
        ]);
        let targets = GatherTargets {
            scene: &self.scene_buffer,
            map,
            cell_starts: &self.map.cell_starts,
            image: &self.frame.image,
            water_grid: self.water_grid_buffer(),
            assets: &self.assets,
            gather_counts: &self.frame.gather_counts,
            pixel_stats: &self.frame.pixel_stats,
            splat_targets: &self.frame.splat_targets,
        };
        self.gather_pass
            .record(rec, &targets, &self.gather_params(photon_count), timeline);
        self.record_splat(rec, splat_map, splat_count, timeline);
        rec.barrier(&[
            Barrier::image(
                &self.frame.image,
                Access::ComputeShaderWrite,
                Access::ComputeShaderRead,
            ),
            Barrier::buffer(
                &self.frame.gather_counts,
                Access::ComputeShaderWrite,
                Access::ComputeShaderRead,
            ),
            Barrier::buffer(
                &self.frame.pixel_stats,
                Access::ComputeShaderWrite,
                Access::ComputeShaderRead,
            ),
            // The last pass's sums (or a snapshot's copy of them) first.
            Barrier::buffer(
                &self.frame.radiance_sum,
                Access::ComputeShaderWrite,
                Access::ComputeShaderWrite,
            ),
            Barrier::buffer(
                &self.frame.count_sum,
                Access::ComputeShaderWrite,
                Access::ComputeShaderWrite,
            ),
            Barrier::buffer(
                &self.frame.radiance_sum,
                Access::TransferRead,
                Access::ComputeShaderWrite,
            ),
            Barrier::buffer(
                &self.frame.count_sum,
                Access::TransferRead,
                Access::ComputeShaderWrite,
            ),
            Barrier::buffer(
                &self.frame.splat_sums,
                Access::ComputeShaderWrite,
                Access::ComputeShaderWrite,
            ),
            Barrier::buffer(
                &self.frame.splat_sums,
                Access::TransferRead,
                Access::ComputeShaderWrite,
            ),
            // The pass's splat sums (its binning's, or the fill's where
            // there is none) and the targets pass 2 wrote.
            Barrier::buffer(
                &self.frame.splat_pass,
                Access::ComputeShaderWrite,
                Access::ComputeShaderRead,
            ),
            Barrier::buffer(
                &self.frame.splat_pass,
                Access::TransferWrite,
                Access::ComputeShaderRead,
            ),
            Barrier::buffer(
                &self.frame.splat_targets,
                Access::ComputeShaderWrite,
                Access::ComputeShaderRead,
            ),
        ]);
        let (width, height) = (self.settings.size.width, self.settings.size.height);
        let params = AccumulateParams {
            width,
            height,
            first_pass: (self.passes == 0) as u32,
            track_radius: (self.settings.estimator == Estimator::Sppm) as u32,
            splat: self.splat.is_some() as u32,
            watts_per_quantum: 1.0 / self.quanta_per_watt,
            ..Default::default()
        };
        rec.bind(
            &self.accumulate,
            &[
                ("pass_image", Binding::Image(&self.frame.image)),
                (
                    "pass_count_texels",
                    Binding::Texels(&self.frame.gather_counts),
                ),
                (
                    "radiance_sum_texels",
                    Binding::Texels(&self.frame.radiance_sum),
                ),
                ("count_sum_texels", Binding::Texels(&self.frame.count_sum)),
                ("PixelStats", Binding::Buffer(&self.frame.pixel_stats)),
                ("LargestRadius", Binding::Buffer(&self.frame.largest_radius)),
                ("splat_pass_texels", Binding::Texels(&self.frame.splat_pass)),
                (
                    "splat_target_texels",
                    Binding::Texels(&self.frame.splat_targets),
                ),
                ("splat_sum_texels", Binding::Texels(&self.frame.splat_sums)),
            ],
            bytemuck::bytes_of(&params),
        );
        rec.dispatch(
            width.div_ceil(WORKGROUP_SIDE),
            height.div_ceil(WORKGROUP_SIDE),
            1,
        );
        rec.barrier(&[Barrier::buffer(
            &self.frame.largest_radius,
            Access::ComputeShaderWrite,
            Access::TransferRead,
        )]);
        rec.copy_buffer(
            &self.frame.largest_radius,
            &self.frame.largest_radius_readback,
            4,
        );
        rec.barrier(&[Barrier::memory(Access::TransferWrite, Access::HostRead)]);
        timeline.end(rec, stage::ACCUMULATE);
    }

    /// Light tracing: the pass's stored photons binned into the pixels
    /// whose targets pass 2 just wrote (`Splat::Direct`; nothing otherwise).
    fn record_splat(
        &self,
        rec: &mut Recorder<'_>,
        map: &Buffer,
        count: u32,
        timeline: &mut Timeline<'_>,
    ) {
        let Some(splat) = &self.splat else {
            return;
        };
        // The photon pass wrote the map (the sorted map's upload came
        // before pass 2, behind a barrier of its own).
        rec.barrier(&[
            Barrier::buffer(
                &self.map.photons,
                Access::ComputeShaderWrite,
                Access::ComputeShaderRead,
            ),
            Barrier::buffer(
                &self.frame.splat_targets,
                Access::ComputeShaderWrite,
                Access::ComputeShaderRead,
            ),
            Barrier::buffer(
                &self.frame.splat_pass,
                Access::TransferWrite,
                Access::ComputeShaderWrite,
            ),
        ]);
        let (groups_x, groups_y) = splat::dispatch_groups(count);
        let params = SplatParams {
            camera: self.gpu_scene.camera,
            width: self.settings.size.width,
            height: self.settings.size.height,
            photon_count: count,
            quanta_per_watt: self.quanta_per_watt,
            row_invocations: groups_x * LINEAR_GROUP,
            ..Default::default()
        };
        rec.bind(
            splat,
            &[
                ("photon_texels", Binding::Texels(map)),
                ("target_texels", Binding::Texels(&self.frame.splat_targets)),
                ("SplatPass", Binding::Buffer(&self.frame.splat_pass)),
            ],
            bytemuck::bytes_of(&params),
        );
        rec.dispatch(groups_x, groups_y, 1);
        timeline.end(rec, stage::SPLAT);
    }

    /// Pass 2's times: in all, by stage (staged), and the sums'.
    pub(super) fn gathered_times(times: &StageMillis) -> (f64, StageTimes, f64) {
        (
            times.sum(&stage::PASS_2),
            GatherPass::stage_times(times),
            times.ms(stage::ACCUMULATE),
        )
    }

    /// Pass 1, then the download of the counters (and of the map, for the
    /// CPU sort) into host-visible staging. One submission.
    pub(super) fn trace_photons(&self, download: bool) -> Result<Traced> {
        let mut timeline = Timeline::new(&self.timestamps);
        self.ctx.submit_and_wait(|rec| {
            timeline.start(rec);
            self.record_photon_pass(rec);
            timeline.end(rec, stage::PHOTON_PASS);
            self.record_download(rec, download);
            timeline.end(rec, stage::DOWNLOAD);
            Ok(())
        })?;
        let times = timeline.read()?;
        Ok(Traced {
            counts: self.read_counters()?,
            photon_pass_ms: times.ms(stage::PHOTON_PASS),
            download_ms: if download {
                times.ms(stage::DOWNLOAD)
            } else {
                0.0
            },
            download_bytes: if download { self.map.photons.size() } else { 0 },
        })
    }

    /// The photon fates [stored, escaped, direct, exhausted]; an error if
    /// the device's loop limit cut any photon's trace short.
    pub(super) fn read_counters(&self) -> Result<[u32; 4]> {
        let c = self.map.counters_readback.read_vec::<u32>()?;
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
    pub(super) fn check_loop_limit(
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
    pub(super) fn sort_on_cpu(&mut self) -> Result<Sorted> {
        if self.settings.gather == GatherMode::Grid {
            return self.sort_into_cells_on_cpu();
        }
        let start = Instant::now();
        let mut map: Vec<Photon> = self.map.photon_download.read_vec()?;
        let copied_out = start.elapsed();
        let start = Instant::now();
        let stored = sort_photon_map(&mut map, self.sort_axis as usize);
        let sort_ms = ms_since(start);
        let start = Instant::now();
        self.map.photon_upload.write(&map[..stored])?;
        let host_copy_ms = (copied_out + start.elapsed()).as_secs_f64() * 1e3;
        Ok(Sorted {
            count: stored as u32,
            sort_ms,
            host_copy_ms,
            gpu_sort_ms: 0.0,
        })
    }

    /// The grid's counting sort, on every core, read straight from the
    /// download staging (no copy out) into vectors kept between passes,
    /// then written into upload staging in one sequential copy each (which
    /// write-combined upload memory wants).
    fn sort_into_cells_on_cpu(&mut self) -> Result<Sorted> {
        let start = Instant::now();
        let bytes = self.map.photon_download.read_bytes()?;
        let whole = bytes.len() - bytes.len() % PHOTON_BYTES as usize;
        let owned;
        let map: &[Photon] = match bytemuck::try_cast_slice(&bytes[..whole]) {
            Ok(map) => map,
            Err(_) => {
                owned = bytemuck::pod_collect_to_vec(&bytes[..whole]);
                &owned
            }
        };
        let scratch = &mut self.host_sort;
        self.grid.sort_into_cells_on(
            map,
            &mut scratch.sorted,
            &mut scratch.starts,
            scratch.threads,
        );
        let sort_ms = ms_since(start);
        let start = Instant::now();
        self.map.photon_upload.write(&scratch.sorted)?;
        self.map.cell_upload.write(&scratch.starts)?;
        Ok(Sorted {
            count: scratch.sorted.len() as u32,
            sort_ms,
            host_copy_ms: ms_since(start),
            gpu_sort_ms: 0.0,
        })
    }

    /// Upload of the CPU-sorted map (if any), pass 2, and the readback of the
    /// image and the per-pixel gather counts. One submission.
    pub(super) fn gather(&mut self, sorted: Option<&Sorted>) -> Result<Gathered> {
        // Pass 2's pipeline may still be compiling (on its own thread).
        self.gather_pass.ready()?;
        let (map, photon_count) = match sorted {
            Some(s) => (&self.map.sorted_photons, s.count),
            None => (&self.map.photons, self.settings.photon_count() as u32),
        };
        let grid = self.settings.gather == GatherMode::Grid;
        let photon_bytes = sorted.map_or(0, |s| s.count as u64 * PHOTON_BYTES);
        let table_bytes = if grid && sorted.is_some() {
            (self.grid.cell_count() as u64 + 1) * 4
        } else {
            0
        };
        let mut timeline = Timeline::new(&self.timestamps);
        self.ctx.submit_and_wait(|rec| {
            timeline.start(rec);
            if sorted.is_some() {
                // The previous frame's gather read these; then the upload.
                rec.barrier(&[Barrier::memory(
                    Access::ComputeShaderRead,
                    Access::TransferWrite,
                )]);
                rec.copy_buffer(
                    &self.map.photon_upload,
                    &self.map.sorted_photons,
                    photon_bytes,
                );
                if table_bytes > 0 {
                    rec.copy_buffer(&self.map.cell_upload, &self.map.cell_starts, table_bytes);
                }
                rec.barrier(&[Barrier::memory(
                    Access::TransferWrite,
                    Access::ComputeShaderRead,
                )]);
            } else {
                rec.barrier(&[Barrier::buffer(
                    &self.map.photons,
                    Access::ComputeShaderWrite,
                    Access::ComputeShaderRead,
                )]);
            }
            timeline.end(rec, stage::UPLOAD);
            // The sorted map holds each stored photon once, in cell or
            // coordinate order: fewer slots than the map, and neighbouring
            // photons' pixels next to each other.
            self.record_gather(rec, map, photon_count, (map, photon_count), &mut timeline);
            Ok(())
        })?;
        let times = timeline.read()?;
        let (gather_ms, stages, accumulate_ms) = Self::gathered_times(&times);
        Ok(Gathered {
            upload_ms: times.ms(stage::UPLOAD),
            gather_ms,
            stages,
            splat_ms: times.ms(stage::SPLAT),
            accumulate_ms,
            upload_bytes: photon_bytes + table_bytes,
        })
    }

    /// The GPU-resident frame: photon pass → radix sort (→ cell table) →
    /// gather → readback of the image, in one submission; only the counters
    /// and the image come back.
    pub(super) fn frame_on_device(&mut self) -> Result<(Traced, Sorted, Gathered)> {
        self.gather_pass.ready()?;
        let sort = self.gpu_sort.as_ref().expect("GPU sort pipelines");
        let count = self.settings.photon_count() as u32;
        let key = self.sort_key();
        let mut timeline = Timeline::new(&self.timestamps);
        self.ctx.submit_and_wait(|rec| {
            timeline.start(rec);
            // The previous frame's gather read the sorted map and the table.
            rec.barrier(&[Barrier::memory(
                Access::ComputeShaderRead,
                Access::ComputeShaderWrite,
            )]);
            self.record_photon_pass(rec);
            timeline.end(rec, stage::PHOTON_PASS);
            sort.record(
                rec,
                &self.map.photons,
                count,
                &key,
                &self.map.sorted_photons,
                &self.map.cell_starts,
            );
            rec.barrier(&[Barrier::memory(
                Access::ComputeShaderWrite,
                Access::ComputeShaderRead,
            )]);
            timeline.end(rec, stage::GPU_SORT);
            // Every slot: sentinels sort last and are never within ε.
            // The splat reads the unsorted map: the GPU sort's count of
            // entries stays on the device.
            self.record_gather(
                rec,
                &self.map.sorted_photons,
                count,
                (&self.map.photons, count),
                &mut timeline,
            );
            self.record_download(rec, false);
            Ok(())
        })?;
        let times = timeline.read()?;
        let (gather_ms, stages, accumulate_ms) = Self::gathered_times(&times);
        Ok((
            Traced {
                counts: self.read_counters()?,
                photon_pass_ms: times.ms(stage::PHOTON_PASS),
                download_ms: 0.0,
                download_bytes: 0,
            },
            Sorted {
                count,
                sort_ms: 0.0,
                host_copy_ms: 0.0,
                gpu_sort_ms: times.ms(stage::GPU_SORT),
            },
            Gathered {
                upload_ms: 0.0,
                gather_ms,
                stages,
                splat_ms: times.ms(stage::SPLAT),
                accumulate_ms,
                upload_bytes: 0,
            },
        ))
    }
}
