//! The render settings' checks against a device's limits, and the sizes
//! the renderer derives from them (`crate::settings` defines them).

use crate::abi::{PixelStatistics, SplatTarget, SPLAT_WORDS};
use crate::error::{Error, Result};
use crate::gpu::{Context, DeviceInfo};
use crate::modes::{Estimator, Pass2, Splat};
use crate::photon::Photon;
use crate::scene::Scene;
use crate::settings::Settings;

pub(super) use crate::abi::WORKGROUP_SIDE;
pub(super) const PHOTON_BYTES: u64 = std::mem::size_of::<Photon>() as u64;
/// Per pixel: photons visited, queries, photons contributing, and the mark
/// its pass writes when it finishes the pixel.
pub(super) const GATHER_COUNT_BYTES: u64 = 16;

impl Settings {
    /// Checks the sizes against what this device can hold.
    pub fn validate_for(&self, ctx: &Context) -> Result<()> {
        self.validate()?;
        let info = ctx.info();
        let limit = storage_limit(ctx);
        let max_side = max_photon_map_side(ctx);
        let side = self.photon_map_side;
        if side > max_side {
            return Err(Error::PhotonMapTooLarge {
                side,
                bytes: side as u64 * side as u64 * PHOTON_BYTES,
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
        self.check_image_fits(info, limit)
    }

    /// The image against the device's limits: the largest per-pixel
    /// record in one storage buffer of `limit` bytes, and the texels a
    /// pixel its views hold: a texel of counts or of radiance (accumulate's
    /// sums), with light tracing its sums' texels.
    fn check_image_fits(&self, info: &DeviceInfo, limit: u64) -> Result<()> {
        let sppm = self.estimator == Estimator::Sppm;
        let splat = self.splat == Splat::Direct;
        let record = [
            (true, GATHER_COUNT_BYTES, "counts"),
            (
                sppm,
                std::mem::size_of::<PixelStatistics>() as u64,
                "statistics",
            ),
            (splat, SPLAT_WORDS as u64 * 4, "light-tracing sums"),
        ];
        let (_, bytes, what) = record
            .into_iter()
            .filter(|r| r.0)
            .max_by_key(|r| r.1)
            .expect("the counts");
        let target_texels = std::mem::size_of::<SplatTarget>() as u64 / 16;
        let texels = if splat {
            (SPLAT_WORDS as u64 / 4).max(target_texels)
        } else {
            1
        };
        let by_bytes = limit / bytes;
        let by_texels = info.max_texel_buffer_elements / texels;
        let pixels = by_bytes.min(by_texels);
        if self.size.pixels() > pixels {
            let needs = if by_bytes <= by_texels {
                format!("{bytes} bytes a pixel of {what} in one storage buffer ({limit} bytes)")
            } else {
                format!(
                    "{texels} texel(s) a pixel of {} in one texel view ({} texels)",
                    if splat { "light-tracing sums" } else { "sums" },
                    info.max_texel_buffer_elements
                )
            };
            return Err(Error::InvalidSettings(format!(
                "image {}x{} keeps {needs}, more than {} holds; use at most {pixels} pixels, \
                 e.g. --size {}{}",
                self.size.width,
                self.size.height,
                info.name,
                (pixels as f64).sqrt() as u64,
                if splat { ", or --splat off" } else { "" },
            )));
        }
        Ok(())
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
    let info = ctx.info();
    let groups_limit = info.max_workgroup_count[0].min(info.max_workgroup_count[1]) as u64;
    let photons = (storage_limit(ctx) / PHOTON_BYTES).min(info.max_texel_buffer_elements / 2);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::ImageSize;

    fn device(storage_bytes: u64, texels: u64) -> DeviceInfo {
        DeviceInfo {
            name: "test device".into(),
            device_type: "cpu".into(),
            cpu_device: true,
            driver: String::new(),
            api_version: String::new(),
            max_storage_buffer_range: storage_bytes,
            max_texel_buffer_elements: texels,
            max_memory_allocation_size: storage_bytes,
            max_workgroup_invocations: 256,
            max_workgroup_count: [65535; 3],
            max_push_constants_size: 128,
            subgroup_size: 8,
            subgroup_arithmetic: true,
            timestamp_period_ns: 1.0,
            non_coherent_atom_size: 64,
            memory_types: Vec::new(),
            unsupported: None,
        }
    }

    fn settings(side: u32, estimator: Estimator, splat: Splat) -> Settings {
        Settings {
            size: ImageSize::square(side),
            estimator,
            splat,
            ..Settings::default()
        }
    }

    #[test]
    fn the_image_must_fit_each_texel_view_too() {
        // Bytes to spare: only the texel views limit the image.
        let info = device(1 << 40, 64 * 64);
        let fits = |s: &Settings| s.check_image_fits(&info, 1 << 40);
        // Without light tracing a pixel is one texel of sums...
        assert!(fits(&settings(64, Estimator::Pppm, Splat::Off)).is_ok());
        let err = fits(&settings(65, Estimator::Pppm, Splat::Off))
            .unwrap_err()
            .to_string();
        assert!(err.contains("1 texel(s) a pixel of sums"), "{err}");
        // ...with it, the largest of its records' texels (4).
        assert!(fits(&settings(32, Estimator::Sppm, Splat::Direct)).is_ok());
        let err = fits(&settings(33, Estimator::Sppm, Splat::Direct))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("4 texel(s) a pixel of light-tracing sums"),
            "{err}"
        );
        assert!(err.contains("or --splat off"), "{err}");
    }

    #[test]
    fn the_image_must_fit_one_storage_buffer() {
        let info = device(16 * 100, 1 << 30);
        let err = settings(11, Estimator::Pppm, Splat::Off)
            .check_image_fits(&info, 16 * 100)
            .unwrap_err()
            .to_string();
        assert!(err.contains("16 bytes a pixel of counts"), "{err}");
        assert!(settings(10, Estimator::Pppm, Splat::Off)
            .check_image_fits(&info, 16 * 100)
            .is_ok());
    }
}
