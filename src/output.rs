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

/// Who is told of each temporary: `created` just before the file is made
/// (a signal handler that removes temporaries must know a path before it
/// exists, or a signal between the two leaves it behind), `gone` once it is
/// renamed into place or removed.
#[derive(Clone, Copy)]
pub struct TemporaryWatch {
    pub created: fn(&Path),
    pub gone: fn(&Path),
}

static WATCH: std::sync::OnceLock<TemporaryWatch> = std::sync::OnceLock::new();

/// Tells `watch` of every temporary from now on (set once, by the binary's
/// signal handling).
pub fn watch_temporaries(watch: TemporaryWatch) {
    let _ = WATCH.set(watch);
}

fn announce(path: &Path, created: bool) {
    if let Some(w) = WATCH.get() {
        if created {
            (w.created)(path)
        } else {
            (w.gone)(path)
        }
    }
}

/// Distinguishes the temporaries of one process's outputs.
static TEMPORARY_COUNT: std::sync::atomic::AtomicU32 = std::sync::atomic::AtomicU32::new(0);

/// An output file claimed before the work that produces it: the target is
/// resolved (`files::landing`: its symbolic links followed to the file they
/// name; never a folder, device, FIFO or socket), and a temporary file of
/// its own is created beside it up front (so an unwritable path fails
/// before minutes of rendering).
/// The bytes go to the temporary (`write`), which `commit` renames over the
/// target; dropped uncommitted, the temporary is removed and the target is
/// left as it was.
pub struct PendingOutput {
    /// As the user named it (for messages).
    target: PathBuf,
    /// Where it lands (`files::landing`): canonical folder, links followed.
    resolved: PathBuf,
    temporary: PathBuf,
    file: Option<std::fs::File>,
    written: bool,
}

impl PendingOutput {
    /// Claims an image output; its format follows the extension.
    pub fn image(target: &Path) -> Result<(Self, ImageFormat)> {
        let format = ImageFormat::from_path(target)?;
        Ok((Self::new(target)?, format))
    }

    /// Claims an output that must be a GIF (an animation).
    pub fn gif(target: &Path) -> Result<Self> {
        let is_gif = target
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("gif"));
        if !is_gif {
            return Err(Error::InvalidSettings(format!(
                "{} must end in .gif (the animation is a GIF)",
                target.display()
            )));
        }
        Self::new(target)
    }

    /// Claims an output that must be a PNG (a plot).
    pub fn png(target: &Path) -> Result<Self> {
        match ImageFormat::from_path(target) {
            Ok(ImageFormat::Png) => Self::new(target),
            _ => Err(Error::InvalidSettings(format!(
                "{} must end in .png (the plot is a PNG)",
                target.display()
            ))),
        }
    }

    pub fn new(target: &Path) -> Result<Self> {
        let fail = |message: String| Error::Output {
            path: target.to_path_buf(),
            message,
        };
        let resolved = crate::files::landing(target).map_err(fail)?;
        let folder = resolved.parent().unwrap_or(Path::new(".")).to_path_buf();
        let n = TEMPORARY_COUNT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let temporary = folder.join(format!(".caustics-{}-{n}.tmp", std::process::id()));
        announce(&temporary, true);
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&temporary)
            .map_err(|e| {
                announce(&temporary, false);
                fail(format!("{e}; check that the folder is writable"))
            })?;
        Ok(Self {
            target: target.to_path_buf(),
            resolved,
            temporary,
            file: Some(file),
            written: false,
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

    /// Fails unless every output names a file of its own (after links
    /// are followed): two outputs on one path would overwrite each other.
    pub fn check_distinct(outputs: &[&PendingOutput]) -> Result<()> {
        for (i, a) in outputs.iter().enumerate() {
            if let Some(b) = outputs[..i].iter().find(|b| b.resolved == a.resolved) {
                return Err(Error::InvalidSettings(format!(
                    "{} and {} are the same file; give each output its own name",
                    b.target.display(),
                    a.target.display()
                )));
            }
        }
        Ok(())
    }

    /// Writes `bytes` into the temporary and syncs it; the target is
    /// untouched until `commit`.
    pub fn write(&mut self, bytes: &[u8]) -> Result<()> {
        let fail = |e: std::io::Error| Error::Output {
            path: self.target.clone(),
            message: format!("{e}; check the free space and the folder's permissions"),
        };
        let file = self.file.as_mut().expect("written once");
        file.write_all(bytes).map_err(fail)?;
        file.sync_all().map_err(fail)?;
        self.file = None;
        self.written = true;
        Ok(())
    }

    /// Renames the written temporary over the target.
    pub fn commit(mut self) -> Result<()> {
        assert!(self.written, "PendingOutput::commit before write");
        std::fs::rename(&self.temporary, &self.resolved).map_err(|e| Error::Output {
            path: self.target.clone(),
            message: e.to_string(),
        })?;
        announce(&self.temporary, false);
        self.written = false;
        Ok(())
    }

    /// Encodes an 8-bit RGB image as PNG into the temporary.
    pub fn write_png(&mut self, width: u32, height: u32, rgb: &[u8]) -> Result<()> {
        self.encode(
            width,
            height,
            rgb,
            image::ExtendedColorType::Rgb8,
            image::ImageFormat::Png,
        )
    }

    /// Writes an animated GIF of tone-mapped RGB frames (`width × height`
    /// each), `delay_ms` apart, looping, into the temporary.
    pub fn write_gif(
        &mut self,
        width: u32,
        height: u32,
        frames: &[Vec<u8>],
        delay_ms: u32,
    ) -> Result<()> {
        use image::codecs::gif::{GifEncoder, Repeat};
        let mut bytes = Vec::new();
        {
            let mut encoder = GifEncoder::new_with_speed(&mut bytes, 10);
            let fail = |e: image::ImageError| Error::Output {
                path: self.target.clone(),
                message: format!("cannot encode the GIF: {e}"),
            };
            encoder.set_repeat(Repeat::Infinite).map_err(fail)?;
            for rgb in frames {
                let rgba: Vec<u8> = rgb
                    .chunks(3)
                    .flat_map(|c| [c[0], c[1], c[2], 255])
                    .collect();
                let buffer = image::RgbaImage::from_raw(width, height, rgba)
                    .expect("a frame of width × height pixels");
                let delay = image::Delay::from_numer_denom_ms(delay_ms, 1);
                encoder
                    .encode_frame(image::Frame::from_parts(buffer, 0, 0, delay))
                    .map_err(fail)?;
            }
        }
        self.write(&bytes)
    }

    /// Writes linear float RGB (the alpha channel dropped) as OpenEXR into
    /// the temporary.
    pub fn write_exr(&mut self, width: u32, height: u32, rgba: &[[f32; 4]]) -> Result<()> {
        let rgb: Vec<f32> = rgba.iter().flat_map(|p| [p[0], p[1], p[2]]).collect();
        self.encode(
            width,
            height,
            bytemuck::cast_slice(&rgb),
            image::ExtendedColorType::Rgb32F,
            image::ImageFormat::OpenExr,
        )
    }

    /// Writes `values` in `format` into the temporary: PNG tone-mapped with
    /// `exposure`, EXR as linear floats.
    pub fn write_image(
        &mut self,
        format: ImageFormat,
        width: u32,
        height: u32,
        values: &[[f32; 4]],
        exposure: f32,
    ) -> Result<()> {
        match format {
            ImageFormat::Png => self.write_png(width, height, &tone_map(values, exposure)),
            ImageFormat::Exr => self.write_exr(width, height, values),
        }
    }

    /// `write_image` and `commit` in one.
    pub fn commit_image(
        mut self,
        format: ImageFormat,
        width: u32,
        height: u32,
        values: &[[f32; 4]],
        exposure: f32,
    ) -> Result<()> {
        self.write_image(format, width, height, values, exposure)?;
        self.commit()
    }

    /// `write_png` and `commit` in one.
    pub fn commit_png(mut self, width: u32, height: u32, rgb: &[u8]) -> Result<()> {
        self.write_png(width, height, rgb)?;
        self.commit()
    }

    fn encode(
        &mut self,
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
        .map_err(|e| Error::Encode {
            path: self.target.clone(),
            message: e.to_string(),
        })?;
        self.write(&encoded)
    }
}

impl Drop for PendingOutput {
    fn drop(&mut self) {
        self.file = None;
        if self.temporary.exists() {
            let _ = std::fs::remove_file(&self.temporary);
        }
        announce(&self.temporary, false);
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
