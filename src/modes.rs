//! The modes a render is made with: how pass 2 finds photons, where they
//! are sent and sorted, how pass 2 runs, the kernel, the output and the
//! source of direct light. Each is one enum that the command line (clap),
//! the scene file and the stats (serde) share; those the shaders branch on
//! take their discriminants from `abi`.

use crate::abi;

/// A mode's name, as the command line, the scene file and the stats spell it
/// (its serde name, which its clap name equals: no table of names to keep).
pub trait ModeName {
    fn name(&self) -> String;
}

impl<T: Mode> ModeName for T {
    fn name(&self) -> String {
        serde_json::to_value(self)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default()
    }
}

/// The mode enums (a unit-variant enum that serde writes as its name).
pub trait Mode: serde::Serialize {}

/// How pass 2 finds the photons near a point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
#[repr(u32)]
pub enum GatherMode {
    /// The paper's simple approach: every slot of the unsorted map, no round trip.
    Naive = abi::GATHER_NAIVE,
    /// The paper's improvement: the map sorted on the CPU, binary search for
    /// the ε-slab, scan only that range.
    Sorted = abi::GATHER_SORTED,
    /// Beyond the paper: the map sorted by the cells of a grid whose rows
    /// are more than twice the gather's reach across; each photon filed in
    /// every row within reach, so a query reads one contiguous range
    /// (`photon::Grid`).
    #[default]
    Grid = abi::GATHER_GRID,
}

/// Where photons are sent.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Emission {
    /// The paper's: a point light over the whole sphere, a rectangle over its
    /// cosine-weighted hemisphere.
    Uniform,
    /// Only toward the bounds of the specular objects, each photon carrying
    /// the share of the emission it stands for (`scene::emission`).
    #[default]
    Aimed,
}

/// Where the map is sorted between the passes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum SortMode {
    /// The paper's: download through staging, sort on the CPU, upload.
    Cpu,
    /// A radix sort on the device: the frame never crosses the bus.
    Gpu,
    /// By the device: cpu on a CPU device (lavapipe, where the radix
    /// sort's passes cost more than the round trip and the host sort on
    /// every core), gpu on a GPU.
    #[default]
    Auto,
}

impl SortMode {
    /// The sort `Auto` stands for on a device of this kind, and why; the
    /// others as they are.
    pub fn resolve(self, cpu_device: bool) -> (SortMode, &'static str) {
        match (self, cpu_device) {
            (SortMode::Auto, true) => (
                SortMode::Cpu,
                "auto: a CPU device, whose radix sort costs more than the host's",
            ),
            (SortMode::Auto, false) => (SortMode::Gpu, "auto: a GPU sorts on the device"),
            (chosen, _) => (chosen, "as asked"),
        }
    }
}

/// How pass 2 is run (see `gather_pass`): the same image either way.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Pass2 {
    /// One kernel per pixel: walk, shade, write. The faster on lavapipe.
    #[default]
    Fused,
    /// Four stages over a queue of diffuse hits (walk, shadow rays, photon
    /// gather, resolve), each timed.
    Staged,
}

/// The density-estimation kernel of the gather.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
#[repr(u32)]
pub enum Kernel {
    /// The paper's count: every photon within ε weighs the same.
    #[default]
    Box = abi::KERNEL_BOX,
    /// Jensen's cone filter, weight 1 − d/ε, normalised.
    Cone = abi::KERNEL_CONE,
}

/// What pass 2 writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
#[repr(u32)]
pub enum Output {
    /// Radiance toward the camera, W/(m²·sr).
    #[default]
    Radiance = abi::OUTPUT_RADIANCE,
    /// Irradiance E, W/m², at the first diffuse surface each camera ray
    /// reaches (through dielectrics and mirrors).
    Irradiance = abi::OUTPUT_IRRADIANCE,
}

/// How the passes of a progressive render estimate the photons' share:
/// the gather radius one for the whole image, shrinking by a schedule, or
/// one for each pixel, shrinking as its photons arrive.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
#[repr(u32)]
pub enum Estimator {
    /// Progressive photon mapping (Knaus & Zwicker 2011): pass i gathers
    /// within r_i everywhere, r²_{i+1} = r²_i (i + α) / (i + 1), r_1 = ε;
    /// the image is the passes' mean, and each pass stands alone.
    Pppm = abi::ESTIMATOR_PPPM,
    /// Stochastic progressive photon mapping (Hachisuka & Jensen 2009):
    /// each pixel keeps its photon count, flux and radius across passes;
    /// the first radius holds a few photons (at most ε), and it shrinks
    /// where photons arrive: bright caustic lines sharpen fast, dim pixels
    /// keep their reach.
    #[default]
    Sppm = abi::ESTIMATOR_SPPM,
}

/// Whether the photons a camera sees directly are also binned into their
/// pixels (light tracing), beside SPPM's gather.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum Splat {
    /// The gather alone.
    Off,
    /// Where a pixel's camera ray meets a diffuse surface first, each
    /// photon landing in the pixel is binned there too (unbiased, no
    /// radius), and the pixel combines that with its gather by their
    /// estimated errors (`render::splat`).
    #[default]
    Direct,
}

/// Where direct light comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[cfg_attr(feature = "cli", derive(clap::ValueEnum))]
#[serde(rename_all = "lowercase")]
pub enum DirectLight {
    /// Shadow rays to the lights in pass 2; the photon map holds only
    /// caustic photons (the paper's split).
    #[default]
    #[cfg_attr(feature = "cli", value(name = "rays"))]
    #[serde(rename = "rays")]
    ShadowRays,
    /// Photons stored at direct hits too: the map holds all light that
    /// reaches a diffuse surface (and pass 2 casts no shadow rays).
    Photons,
}
macro_rules! modes {
    ($($mode:ty),*) => {$(
        impl Mode for $mode {}
        /// Its name, as the command line and the scene file spell it.
        impl std::fmt::Display for $mode {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(&self.name())
            }
        }
    )*};
}

modes!(
    GatherMode,
    Emission,
    SortMode,
    Pass2,
    Kernel,
    Output,
    DirectLight,
    Estimator,
    Splat
);
