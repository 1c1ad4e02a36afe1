//! A film: the running sums of a progressive render (the image's and the
//! gather counts' sums, SPPM's per-pixel statistics and light tracing's
//! sums), the passes they
//! hold and the photon fates, with a fingerprint of everything that must
//! match to add passes to them. `Renderer::frame_and_film` reads one out;
//! `Renderer::resume` puts one back, so the passes after it are those an
//! uninterrupted render would have run, and the sums the same bit for bit.
//!
//! The file is our own (`film::FILM_MAGIC`, a JSON header line, then the raw
//! little-endian arrays), not an EXR: the counts are u32 and the statistics'
//! bits must come back exactly, and a film is state to resume, not a picture
//! to view (the render's output is that).

use super::*;
use crate::abi::{PixelStatistics, SplatSum};
use serde::{Deserialize, Serialize};

/// The first line of every film file.
pub const FILM_MAGIC: &str = "caustics film 2";

/// The first line of the films of versions before light tracing.
const OLDER_FILM_MAGIC: &str = "caustics film 1";

/// What a film's header says.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct FilmHeader {
    /// `Renderer::fingerprint`, hex.
    pub fingerprint: String,
    pub width: u32,
    pub height: u32,
    pub estimator: Estimator,
    pub splat: Splat,
    /// The passes the sums hold: the part's first `passes` (`Part::pass`).
    pub passes: u32,
    pub part: Part,
    pub photons_per_pass: u64,
    /// [stored, escaped, direct, exhausted] over the passes.
    pub fates: [u64; 4],
    /// Bytes after the header line, and their FNV-1a hash (hex).
    pub payload_bytes: u64,
    pub payload_hash: String,
}

/// A film in memory.
#[derive(Clone, Debug, PartialEq)]
pub struct Film {
    pub header: FilmHeader,
    pub radiance_sum: Vec<[f32; 4]>,
    pub count_sum: Vec<[u32; 4]>,
    pub pixel_stats: Vec<PixelStatistics>,
    /// `Splat::Direct`'s sums (one placeholder record otherwise).
    pub splat_sums: Vec<SplatSum>,
}

pub use crate::hash::fnv1a;

fn invalid(why: String) -> Error {
    Error::InvalidSettings(why)
}

impl Film {
    /// The file's bytes.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut payload = Vec::new();
        payload.extend_from_slice(bytemuck::cast_slice(&self.radiance_sum));
        payload.extend_from_slice(bytemuck::cast_slice(&self.count_sum));
        payload.extend_from_slice(bytemuck::cast_slice(&self.pixel_stats));
        payload.extend_from_slice(bytemuck::cast_slice(&self.splat_sums));
        let header = FilmHeader {
            payload_bytes: payload.len() as u64,
            payload_hash: format!("{:016x}", fnv1a(&payload)),
            ..self.header.clone()
        };
        let mut out = format!(
            "{FILM_MAGIC}\n{}\n",
            serde_json::to_string(&header).expect("a header serializes")
        )
        .into_bytes();
        out.extend_from_slice(&payload);
        out
    }

    /// A film from a file's bytes; `name` names it in messages. Refuses a
    /// file that is not a film, is truncated or altered.
    pub fn from_bytes(bytes: &[u8], name: &str) -> Result<Self> {
        let refuse = |why: &str| {
            invalid(format!(
                "{name} {why}; give a film written by `caustics render --film`"
            ))
        };
        let mut lines = bytes.splitn(3, |&b| b == b'\n');
        match lines.next() {
            Some(magic) if magic == FILM_MAGIC.as_bytes() => {}
            Some(magic) if magic == OLDER_FILM_MAGIC.as_bytes() => {
                return Err(refuse(
                    "was written by an older version (without light tracing's sums)",
                ))
            }
            _ => return Err(refuse("is not a caustics film")),
        }
        let header_line = lines.next().ok_or_else(|| refuse("has no header"))?;
        let header: FilmHeader = serde_json::from_slice(header_line)
            .map_err(|_| refuse("has a header that cannot be read"))?;
        let payload = lines.next().unwrap_or_default();
        if payload.len() as u64 != header.payload_bytes {
            return Err(refuse("is truncated or has bytes past its end"));
        }
        if format!("{:016x}", fnv1a(payload)) != header.payload_hash {
            return Err(refuse("is corrupt (its checksum does not match)"));
        }
        let pixels = header.width as usize * header.height as usize;
        let stats_records = match header.estimator {
            Estimator::Sppm => pixels,
            Estimator::Pppm => 1,
        };
        let splat_records = match header.splat {
            Splat::Direct => pixels,
            Splat::Off => 1,
        };
        let sizes = [
            pixels * 16,
            pixels * 16,
            stats_records * size_of::<PixelStatistics>(),
            splat_records * size_of::<SplatSum>(),
        ];
        if sizes.iter().sum::<usize>() != payload.len() {
            return Err(refuse("holds sums of another size than its header says"));
        }
        let (radiance, rest) = payload.split_at(sizes[0]);
        let (counts, rest) = rest.split_at(sizes[1]);
        let (stats, splats) = rest.split_at(sizes[2]);
        Ok(Self {
            header,
            radiance_sum: bytemuck::pod_collect_to_vec(radiance),
            count_sum: bytemuck::pod_collect_to_vec(counts),
            pixel_stats: bytemuck::pod_collect_to_vec(stats),
            splat_sums: bytemuck::pod_collect_to_vec(splats),
        })
    }
}

impl Renderer {
    /// What must match for passes to be added to a film: the code's
    /// version, the scene, and every setting that changes the image (not
    /// where the map is sorted, nor how pass 2 is run: the same image).
    pub fn fingerprint(&self, scene: &Scene) -> String {
        let settings = Settings {
            sort: SortMode::Auto,
            pass2: Pass2::Fused,
            ..self.settings.clone()
        };
        let text = format!(
            "{}\n{scene:?}\n{}",
            env!("CARGO_PKG_VERSION"),
            serde_json::to_string(&settings).unwrap_or_default()
        );
        format!("{:016x}", fnv1a(text.as_bytes()))
    }

    /// The frame and the film of the passes so far, from one readback (an
    /// error before the first pass, as `frame`).
    pub fn frame_and_film(&self, scene: &Scene) -> Result<(Frame, Film)> {
        let frame = self.frame()?;
        Ok((frame, self.film_from_readback(scene)?))
    }

    /// The film of the sums the last readback left in staging.
    fn film_from_readback(&self, scene: &Scene) -> Result<Film> {
        Ok(Film {
            header: FilmHeader {
                fingerprint: self.fingerprint(scene),
                width: self.settings.size.width,
                height: self.settings.size.height,
                estimator: self.settings.estimator,
                splat: self.settings.splat,
                passes: self.passes,
                part: self.part,
                photons_per_pass: self.settings.photon_count(),
                fates: self.totals.fates,
                payload_bytes: 0,
                payload_hash: String::new(),
            },
            radiance_sum: self.frame.image_readback.read_vec()?,
            count_sum: self.frame.gather_counts_readback.read_vec()?,
            pixel_stats: self.frame.pixel_stats_readback.read_vec()?,
            splat_sums: self.frame.splat_sums_readback.read_vec()?,
        })
    }

    /// Puts `film`'s sums back on the device: the next pass is its
    /// `passes`-th, as if the render had never stopped. Refuses a film of
    /// another scene or settings.
    pub fn resume(&mut self, scene: &Scene, film: &Film) -> Result<()> {
        let h = &film.header;
        if h.fingerprint != self.fingerprint(scene) {
            return Err(invalid(
                "the film was rendered from another scene, other settings or another version \
                 (its fingerprint differs); resume it with the scene file and flags it was \
                 made with"
                    .into(),
            ));
        }
        let f = &self.frame;
        let buffers = [
            (
                bytemuck::cast_slice::<_, u8>(&film.radiance_sum),
                &f.radiance_sum,
            ),
            (bytemuck::cast_slice(&film.count_sum), &f.count_sum),
            (bytemuck::cast_slice(&film.pixel_stats), &f.pixel_stats),
            (bytemuck::cast_slice(&film.splat_sums), &f.splat_sums),
        ];
        for (bytes, buffer) in &buffers {
            if bytes.len() as u64 != buffer.size() {
                return Err(invalid(
                    "the film's sums do not fit this render's image".into(),
                ));
            }
        }
        let total: u64 = buffers.iter().map(|(b, _)| b.len() as u64).sum();
        let mut staging = Buffer::new(
            &self.ctx,
            "film upload",
            total,
            BufferUsage::TRANSFER_SRC,
            MemoryKind::Upload,
        )?;
        let mut all = Vec::with_capacity(total as usize);
        for (bytes, _) in &buffers {
            all.extend_from_slice(bytes);
        }
        staging.write(&all)?;
        self.ctx.submit_and_wait(|rec| {
            rec.barrier(&[Barrier::memory(
                Access::ComputeShaderWrite,
                Access::TransferWrite,
            )]);
            let mut offset = 0;
            for (bytes, buffer) in &buffers {
                rec.copy_buffer_region(&staging, offset, buffer, 0, bytes.len() as u64);
                offset += bytes.len() as u64;
            }
            rec.barrier(&[Barrier::memory(
                Access::TransferWrite,
                Access::ComputeShaderWrite,
            )]);
            Ok(())
        })?;
        self.part = h.part;
        self.passes = h.passes;
        self.pass_index = h.part.pass(h.passes.saturating_sub(1));
        // What the last pass's accumulate would have taken: the next grid
        // is the uninterrupted render's.
        self.largest_radius = film
            .pixel_stats
            .iter()
            .map(|s| s.radius)
            .fold(0.0, f32::max);
        self.totals = PassTotals {
            fates: h.fates,
            ..PassTotals::default()
        };
        Ok(())
    }
}

/// What `merge` makes of parts' films.
pub struct Merged {
    pub width: u32,
    pub height: u32,
    /// The mean of all the parts' passes (rgba32f, row-major).
    pub radiance: Vec<[f32; 4]>,
    /// pppm, every part there with as many passes: the union is the whole
    /// render's first passes, a film `--resume` continues.
    pub film: Option<Film>,
    /// Parts of the N that no film holds.
    pub missing: Vec<u32>,
    pub passes: u64,
    /// The N of the parts' `--part K/N`.
    pub part_count: u32,
}

/// Adds parts of one render, one film at a time (so a merge of many holds
/// one film and the sums): films of one fingerprint, size and estimator,
/// each a different part of the same N. pppm's passes are independent, so
/// the merged sums are one render's of all the passes (up to the sums'
/// order); sppm's parts are independent chains of per-pixel statistics,
/// each converging on its own, and their photon estimates are averaged,
/// weighted by their passes (as many independent renders would be).
pub struct Merger {
    first: Option<(FilmHeader, String, Vec<PixelStatistics>)>,
    /// The film that holds each part, by name.
    seen: Vec<Option<String>>,
    sums: Vec<[f64; 4]>,
    counts: Vec<[u32; 4]>,
    passes: u64,
    fates: [u64; 4],
    equal_passes: bool,
}

impl Default for Merger {
    fn default() -> Self {
        Self::new()
    }
}

impl Merger {
    pub fn new() -> Self {
        Self {
            first: None,
            seen: Vec::new(),
            sums: Vec::new(),
            counts: Vec::new(),
            passes: 0,
            fates: [0; 4],
            equal_passes: true,
        }
    }

    /// Adds `film`, named `name` in messages.
    pub fn add(&mut self, film: Film, name: &str) -> Result<()> {
        let h = &film.header;
        if self.first.is_none() {
            let pixels = h.width as usize * h.height as usize;
            self.seen = vec![None; h.part.count as usize];
            self.sums = vec![[0.0; 4]; pixels];
            self.counts = vec![[0; 4]; pixels];
            self.first = Some((h.clone(), name.to_string(), film.pixel_stats.clone()));
        }
        let (h0, name0, _) = self.first.as_ref().expect("set above");
        let differs = |field: &str| {
            invalid(format!(
                "{name0} and {name} differ in their {field}; merge only parts of one render"
            ))
        };
        if h.fingerprint != h0.fingerprint {
            return Err(differs("fingerprint (scene, settings or version)"));
        }
        if h.part.count != h0.part.count {
            return Err(differs("number of parts (--part K/N's N)"));
        }
        if let Some(other) = &self.seen[h.part.index as usize] {
            return Err(invalid(format!(
                "{other} and {name} are both part {}/{}: their passes overlap; merge each part once",
                h.part.index + 1,
                h.part.count
            )));
        }
        self.seen[h.part.index as usize] = Some(name.to_string());
        self.equal_passes &= h.passes == h0.passes;
        // sppm: the part's photon estimate (combined with its light
        // tracing's, as `Renderer::frame` does), times its passes.
        let photons = (h0.estimator == Estimator::Sppm).then(|| {
            super::splat::photon_shares(
                h.splat,
                (h.width, h.height),
                h.passes,
                &film.pixel_stats,
                &film.splat_sums,
            )
        });
        for (i, (s, v)) in self.sums.iter_mut().zip(&film.radiance_sum).enumerate() {
            for c in 0..4 {
                s[c] += v[c] as f64;
            }
            if let Some(photons) = &photons {
                for c in 0..3 {
                    s[c] += photons[i][c] as f64 * h.passes as f64;
                }
            }
        }
        for (s, v) in self.counts.iter_mut().zip(&film.count_sum) {
            for c in 0..4 {
                s[c] = s[c].wrapping_add(v[c]);
            }
        }
        self.passes += h.passes as u64;
        for c in 0..4 {
            self.fates[c] += h.fates[c];
        }
        Ok(())
    }

    /// The merge of the films added.
    pub fn finish(self) -> Result<Merged> {
        let (h0, _, stats) = self
            .first
            .ok_or_else(|| invalid("no film to merge; give one or more".into()))?;
        let passes = self.passes;
        let radiance = self
            .sums
            .iter()
            .map(|s| {
                let m = s.map(|c| (c / passes as f64) as f32);
                [m[0], m[1], m[2], 1.0]
            })
            .collect();
        let missing: Vec<u32> = (0..h0.part.count)
            .filter(|&k| self.seen[k as usize].is_none())
            .collect();
        let whole = missing.is_empty() && h0.estimator == Estimator::Pppm && self.equal_passes;
        let film = whole.then(|| Film {
            header: FilmHeader {
                passes: passes as u32,
                part: Part::WHOLE,
                fates: self.fates,
                ..h0.clone()
            },
            radiance_sum: self.sums.iter().map(|s| s.map(|c| c as f32)).collect(),
            count_sum: self.counts,
            pixel_stats: stats,
            splat_sums: vec![SplatSum::default()],
        });
        Ok(Merged {
            width: h0.width,
            height: h0.height,
            radiance,
            film,
            missing,
            passes,
            part_count: h0.part.count,
        })
    }
}
