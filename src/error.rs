//! The library's errors. `is_usage_error` tells the binary which ones are the
//! user's input (exit code 2) rather than the machine (exit code 1).

use crate::gpu::GpuError;
use std::path::PathBuf;

impl From<crate::settings::InvalidSettings> for Error {
    fn from(e: crate::settings::InvalidSettings) -> Self {
        Error::InvalidSettings(e.0)
    }
}

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Gpu(#[from] GpuError),
    #[error("{0}")]
    InvalidSettings(String),
    #[error(transparent)]
    Scene(#[from] crate::scene::file::SceneError),
    /// Not a `source`: its message is already in this one's.
    #[error("{0}; simplify the scene")]
    SceneTooLarge(crate::scene::layout::TooMany),
    #[error(
        "a photon map of {side}×{side} photons needs {bytes} bytes, more than {device} can hold in one \
         storage buffer ({limit} bytes); use --photons {max_side} or less"
    )]
    PhotonMapTooLarge {
        side: u32,
        bytes: u64,
        device: String,
        limit: u64,
        max_side: u32,
    },
    #[error(
        "{device} cut the {pass} pass's loops short in {invocations} invocation(s) (llvmpipe stops \
         a shader after 65535 loop iterations), so the image would be wrong; {fix}"
    )]
    LoopLimit {
        device: String,
        pass: &'static str,
        invocations: usize,
        fix: &'static str,
    },
    #[error("cannot write {}: {message}", path.display())]
    Output { path: PathBuf, message: String },
    #[error("cannot write {}: unsupported format; the output file must end in .png (tone-mapped) or .exr (linear float)", path.display())]
    OutputFormat { path: PathBuf },
    #[error("encoding {}: {message}", path.display())]
    Encode { path: PathBuf, message: String },
}

impl Error {
    /// Whether the error is in what the user asked for (bad settings, bad
    /// output path), as opposed to the device or the system.
    pub fn is_usage_error(&self) -> bool {
        matches!(
            self,
            Error::InvalidSettings(_)
                | Error::Scene(_)
                | Error::SceneTooLarge(_)
                | Error::PhotonMapTooLarge { .. }
                | Error::LoopLimit { .. }
                | Error::Output { .. }
                | Error::OutputFormat { .. }
        )
    }
}

impl From<crate::scene::layout::TooMany> for Error {
    fn from(e: crate::scene::layout::TooMany) -> Self {
        Error::SceneTooLarge(e)
    }
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
