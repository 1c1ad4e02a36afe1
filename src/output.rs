//! Tone mapping and image files, written atomically: a temporary file in the
//! same folder, renamed over the target only once it is complete.

use crate::error::{Error, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Linear radiance → display: exposure, a soft shoulder (1 − e^−x) so that
/// caustic peaks roll off instead of clipping, then the sRGB transfer curve.
pub fn tone_map(radiance: &[[f32; 4]], exposure: f32) -> Vec<u8> {
    radiance
        .iter()
        .flat_map(|texel| {
            let mut rgb = [0u8; 3];
            for (out, &value) in rgb.iter_mut().zip(&texel[..3]) {
                let shoulder = 1.0 - (-(value * exposure).max(0.0)).exp();
                *out = (srgb_encode(shoulder) * 255.0 + 0.5) as u8;
            }
            rgb
        })
        .collect()
}

fn srgb_encode(linear: f32) -> f32 {
    let c = linear.clamp(0.0, 1.0);
    if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// The image formats written, chosen by the output's extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageFormat {
    /// Tone-mapped 8-bit sRGB.
    Png,
    /// Linear 32-bit float RGB: radiance or irradiance as computed.
    Exr,
}

impl ImageFormat {
    pub fn from_path(path: &Path) -> Result<Self> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("png") => Ok(ImageFormat::Png),
            Some("exr") => Ok(ImageFormat::Exr),
            _ => Err(Error::OutputFormat {
                path: path.to_path_buf(),
            }),
        }
    }
}

/// An output file claimed before the work that produces it: the temporary
/// file is created up front (so an unwritable path fails before minutes of
/// rendering) and removed again unless `commit` renames it into place.
pub struct PendingOutput {
    target: PathBuf,
    temporary: PathBuf,
    file: Option<std::fs::File>,
}

impl PendingOutput {
    /// Claims an image output; its format follows the extension.
    pub fn image(target: &Path) -> Result<(Self, ImageFormat)> {
        let format = ImageFormat::from_path(target)?;
        Ok((Self::new(target)?, format))
    }

    pub fn png(target: &Path) -> Result<Self> {
        match Self::image(target)? {
            (pending, ImageFormat::Png) => Ok(pending),
            _ => Err(Error::OutputFormat {
                path: target.to_path_buf(),
            }),
        }
    }

    pub fn new(target: &Path) -> Result<Self> {
        let name = target
            .file_name()
            .ok_or_else(|| Error::Output {
                path: target.to_path_buf(),
                source: std::io::Error::new(std::io::ErrorKind::InvalidInput, "not a file name"),
            })?
            .to_string_lossy();
        let temporary = target.with_file_name(format!(".{name}.{}.tmp", std::process::id()));
        let file = std::fs::File::create(&temporary).map_err(|source| Error::Output {
            path: target.to_path_buf(),
            source,
        })?;
        Ok(Self {
            target: target.to_path_buf(),
            temporary,
            file: Some(file),
        })
    }

    pub fn path(&self) -> &Path {
        &self.target
    }

    /// The temporary file the output is written to before it is renamed
    /// over the target.
    pub fn temporary_path(&self) -> &Path {
        &self.temporary
    }

    /// Writes `bytes`, syncs, and renames over the target.
    pub fn commit(mut self, bytes: &[u8]) -> Result<()> {
        let io_error = |source| Error::Output {
            path: self.target.clone(),
            source,
        };
        let mut file = self.file.take().expect("committed once");
        file.write_all(bytes).map_err(io_error)?;
        file.sync_all().map_err(io_error)?;
        drop(file);
        std::fs::rename(&self.temporary, &self.target).map_err(io_error)?;
        Ok(())
    }

    /// Encodes an 8-bit RGB image as PNG and commits it.
    pub fn commit_png(self, width: u32, height: u32, rgb: &[u8]) -> Result<()> {
        self.encode_and_commit(
            width,
            height,
            rgb,
            image::ExtendedColorType::Rgb8,
            image::ImageFormat::Png,
        )
    }

    /// Writes linear float RGB (the alpha channel dropped) as OpenEXR.
    pub fn commit_exr(self, width: u32, height: u32, rgba: &[[f32; 4]]) -> Result<()> {
        let rgb: Vec<f32> = rgba.iter().flat_map(|p| [p[0], p[1], p[2]]).collect();
        self.encode_and_commit(
            width,
            height,
            bytemuck::cast_slice(&rgb),
            image::ExtendedColorType::Rgb32F,
            image::ImageFormat::OpenExr,
        )
    }

    /// Writes `values` in `format`: PNG tone-mapped with `exposure`, EXR as
    /// linear floats.
    pub fn commit_image(
        self,
        format: ImageFormat,
        width: u32,
        height: u32,
        values: &[[f32; 4]],
        exposure: f32,
    ) -> Result<()> {
        match format {
            ImageFormat::Png => self.commit_png(width, height, &tone_map(values, exposure)),
            ImageFormat::Exr => self.commit_exr(width, height, values),
        }
    }

    fn encode_and_commit(
        self,
        width: u32,
        height: u32,
        bytes: &[u8],
        color: image::ExtendedColorType,
        format: image::ImageFormat,
    ) -> Result<()> {
        let mut encoded = Vec::new();
        image::write_buffer_with_format(
            &mut std::io::Cursor::new(&mut encoded),
            bytes,
            width,
            height,
            color,
            format,
        )
        .map_err(|source| Error::Encode {
            path: self.target.clone(),
            source,
        })?;
        self.commit(&encoded)
    }
}

impl Drop for PendingOutput {
    fn drop(&mut self) {
        if self.file.take().is_some() || self.temporary.exists() {
            let _ = std::fs::remove_file(&self.temporary);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tone_map_is_monotonic_and_bounded() {
        let values: Vec<[f32; 4]> = (0..100).map(|i| [i as f32 * 0.1, 0.0, -1.0, 1.0]).collect();
        let rgb = tone_map(&values, 1.0);
        assert!(rgb
            .chunks(3)
            .map(|c| c[0])
            .collect::<Vec<_>>()
            .windows(2)
            .all(|w| w[0] <= w[1]));
        assert_eq!(rgb[0], 0);
        assert_eq!(rgb[2], 0, "negative clamps to black");
    }

    #[test]
    fn uncommitted_output_leaves_nothing() {
        let dir = std::env::temp_dir().join(format!("caustics-out-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let target = dir.join("never.png");
        drop(PendingOutput::png(&target).unwrap());
        assert!(std::fs::read_dir(&dir).unwrap().next().is_none());
        let pending = PendingOutput::png(&target).unwrap();
        pending.commit_png(2, 1, &[255, 0, 0, 0, 255, 0]).unwrap();
        assert!(target.exists());
        let exr = dir.join("linear.exr");
        let (pending, format) = PendingOutput::image(&exr).unwrap();
        assert_eq!(format, ImageFormat::Exr);
        let values = [[0.25, 2.0, 1.0e3, 1.0], [0.0, 0.5, 7.0, 1.0]];
        pending.commit_image(format, 2, 1, &values, 1.0).unwrap();
        let back = image::open(&exr).unwrap().into_rgb32f();
        assert_eq!(back.as_raw().as_slice(), &[0.25, 2.0, 1.0e3, 0.0, 0.5, 7.0]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
