//! What a render is asked for: every render setting defined once
//! (`render_settings!`), the values flags and scene files give
//! (`RenderOverrides`), the one merge, and the checks that need no device
//! (those against a device's limits are in `render::settings`). It depends
//! on the modes and the ranges only, so the scene files and the renderer
//! both use it without depending on each other.

use crate::limits::{
    Alpha, GatherRadiusFraction, ImageSide, In, Limit, PhotonMapSide, Time, TraceDepth,
};
use crate::modes::{
    DirectLight, Emission, Estimator, GatherMode, Kernel, Mode, ModeName, Output, Pass2, SortMode,
    Splat,
};
use std::fmt;
use std::str::FromStr;

/// Settings that cannot work together or lie outside their ranges: the
/// message says which and what to use (`Error::InvalidSettings` for the
/// rest of the crate).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct InvalidSettings(pub String);

/// Knaus and Zwicker's α: how much of the radius each pass keeps; 2/3 is
/// their recommendation (the asymptotically optimal trade of noise and
/// bias for a smooth density).
pub const DEFAULT_ALPHA: f32 = 2.0 / 3.0;

/// What a flag or a `[render]` key reads, and the value `Settings` keeps.
pub trait SettingValue: Clone + Send + Sync + 'static {
    type Value: Copy;
    fn value(self) -> Self::Value;
    /// The value as a flag would take it: help's "[default: …]".
    fn shown(value: &Self::Value) -> String;
}

impl<L: Limit> SettingValue for In<L> {
    type Value = L::Value;
    fn value(self) -> L::Value {
        self.0
    }
    fn shown(value: &L::Value) -> String {
        value.to_string()
    }
}

impl<T: Mode + Copy + Send + Sync + 'static> SettingValue for T {
    type Value = T;
    fn value(self) -> T {
        self
    }
    fn shown(value: &T) -> String {
        value.name()
    }
}

/// A seed: any u32.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize)]
pub struct Seed(pub u32);

impl FromStr for Seed {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        s.trim().parse().map(Seed).map_err(|_| {
            format!(
                "{} is not a valid seed; use a whole number from 0 to {}",
                crate::limits::quoted(s),
                u32::MAX
            )
        })
    }
}

impl SettingValue for Seed {
    type Value = u32;
    fn value(self) -> u32 {
        self.0
    }
    fn shown(value: &u32) -> String {
        value.to_string()
    }
}

/// An image's size in pixels, each side within [`ImageSide`]: `512` or
/// `640x480` as a flag, `512` or `[640, 480]` in a scene file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub struct ImageSize {
    pub width: u32,
    pub height: u32,
}

impl ImageSize {
    pub const fn square(side: u32) -> Self {
        Self {
            width: side,
            height: side,
        }
    }

    pub fn pixels(&self) -> u64 {
        self.width as u64 * self.height as u64
    }

    fn checked(width: u32, height: u32) -> Option<Self> {
        (ImageSide::contains(width) && ImageSide::contains(height))
            .then_some(Self { width, height })
    }
}

impl fmt::Display for ImageSize {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.width == self.height {
            write!(f, "{}", self.width)
        } else {
            write!(f, "{}x{}", self.width, self.height)
        }
    }
}

impl FromStr for ImageSize {
    type Err = String;
    fn from_str(s: &str) -> std::result::Result<Self, String> {
        let side = |v: &str| v.trim().parse::<u32>().ok();
        let size = match s.split_once(['x', 'X']) {
            Some((w, h)) => side(w).zip(side(h)),
            None => side(s).map(|w| (w, w)),
        };
        size.and_then(|(w, h)| Self::checked(w, h)).ok_or_else(|| {
            format!(
                "{} is not a size; use W or WxH, {} a side, e.g. 512 or 640x480",
                crate::limits::quoted(s),
                ImageSide::HINT
            )
        })
    }
}

impl<'de> serde::Deserialize<'de> for ImageSize {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        #[derive(serde::Deserialize)]
        #[serde(untagged)]
        enum Either {
            Square(u32),
            Pair([u32; 2]),
        }
        let err = || {
            serde::de::Error::custom(format!(
                "expected a size of {} a side: 512 or [640, 480]",
                ImageSide::HINT
            ))
        };
        let (w, h) = match Either::deserialize(d).map_err(|_| err())? {
            Either::Square(s) => (s, s),
            Either::Pair([w, h]) => (w, h),
        };
        Self::checked(w, h).ok_or_else(err)
    }
}

impl SettingValue for ImageSize {
    type Value = ImageSize;
    fn value(self) -> ImageSize {
        self
    }
    fn shown(value: &ImageSize) -> String {
        value.to_string()
    }
}

/// A flag's help: its doc and the default the one definition gives.
pub fn help_with_default(doc: &str, default: String) -> String {
    let doc = doc.split_whitespace().collect::<Vec<_>>().join(" ");
    format!("{} [default: {default}]", doc.trim_end_matches('.'))
}

/// Every render setting, once: its flag and `[render]` key, the field it
/// sets in [`Settings`], what reads it (and so its range), its default, and
/// its doc (the flag's help). From this list come `Settings`, its
/// `Default`, [`RenderOverrides`] (the flags and the file's `[render]`
/// section, every field optional) and the one merge, [`Settings::with`].
/// The `internal` settings have no flag or key.
macro_rules! render_settings {
    (
        $( $(#[doc = $doc:literal])+ $key:ident => $field:ident: $read:ty = $default:expr; )+
        internal { $( $(#[doc = $idoc:literal])+ $ifield:ident: $ity:ty = $idefault:expr; )+ }
    ) => {
        #[derive(Clone, Debug, PartialEq, serde::Serialize)]
        pub struct Settings {
            $( $(#[doc = $doc])+ pub $field: <$read as SettingValue>::Value, )+
            $( $(#[doc = $idoc])+ pub $ifield: $ity, )+
        }

        impl Default for Settings {
            fn default() -> Self {
                Self {
                    $( $field: $default, )+
                    $( $ifield: $idefault, )+
                }
            }
        }

        /// Settings a user gives: flags (`clap::Args`) or a scene file's
        /// `[render]` section (serde), each value checked as it is read.
        #[derive(Clone, Debug, Default, PartialEq, serde::Deserialize)]
        #[cfg_attr(feature = "cli", derive(clap::Args))]
        #[serde(deny_unknown_fields)]
        pub struct RenderOverrides {
            $(
                #[cfg_attr(feature = "cli", arg(long, allow_negative_numbers = true, help = help_with_default(
                    concat!($($doc, " "),+),
                    <$read as SettingValue>::shown(&Settings::default().$field),
                )))]
                pub $key: Option<$read>,
            )+
        }

        impl RenderOverrides {
            /// These values where given, else `under`'s.
            pub fn over(&self, under: &Self) -> Self {
                Self { $( $key: self.$key.clone().or_else(|| under.$key.clone()), )+ }
            }
        }

        impl Settings {
            /// These settings with `overrides`' values where it has them.
            fn with_given(mut self, overrides: &RenderOverrides) -> Self {
                $(
                    if let Some(v) = &overrides.$key {
                        self.$field = v.clone().value();
                    }
                )+
                self
            }
        }
    };
}

render_settings! {
    /// Photon-map side N: N×N photons are emitted a pass.
    photons => photon_map_side: In<PhotonMapSide> = 1024;
    /// Image size, W (square) or WxH.
    size => size: ImageSize = ImageSize::square(512);
    /// Trace depth: specular bounces followed along a camera path, 1 to 4.
    depth => trace_depth: In<TraceDepth> = 2;
    /// Gather radius ε as a fraction of the scene size: the first pass's
    /// radius (pppm), or the most a pixel's first radius may be (sppm).
    epsilon => gather_radius_fraction: In<GatherRadiusFraction> = 0.008;
    /// sppm: a radius, photon count and flux per pixel, kept across passes
    /// (the radius shrinks where photons arrive); pppm: one radius a pass
    /// for the whole image by the schedule of --alpha, passes independent.
    estimator => estimator: Estimator = Estimator::Sppm;
    /// sppm: where a pixel sees a diffuse surface directly, also bin the
    /// photons landing in it (light tracing: unbiased, no radius) and
    /// combine the two estimates by their errors; off: the gather alone
    /// (pppm: off unless given).
    splat => splat: Splat = Splat::Direct;
    /// naive: scan every photon; sorted: binary-search the sorted map for
    /// the ε-slab (the paper's); grid: visit the grid cells the ε-ball
    /// overlaps.
    gather => gather: GatherMode = GatherMode::Grid;
    /// Where the map is sorted: cpu (download, sort on every core, upload:
    /// the paper's), gpu (a radix sort on the device, no bus round trip), or
    /// auto (cpu on a CPU device such as lavapipe, gpu on a GPU; the stats
    /// say which and why); with the naive gather, cpu unless given.
    sort => sort: SortMode = SortMode::Auto;
    /// uniform: the lights emit everywhere (the paper's); aimed: only toward
    /// the specular objects, photons weighted by the share they stand for;
    /// with --direct photons, uniform unless given.
    emit => emit: Emission = Emission::Aimed;
    /// Density-estimation kernel.
    kernel => kernel: Kernel = Kernel::Box;
    /// What to write: radiance, or the irradiance E (W/m²) at the first
    /// diffuse surface each camera ray reaches.
    aov => output: Output = Output::Radiance;
    /// Direct light by shadow rays, or by photons stored at direct hits.
    direct => direct: DirectLight = DirectLight::ShadowRays;
    /// Pass 2 as one kernel (fused, the faster here), or as four timed
    /// stages over a queue of diffuse hits (staged); the same image.
    pass2 => pass2: Pass2 = Pass2::Fused;
    /// Seed of every random number.
    seed => seed: Seed = 1;
    /// Progressive rendering's α in (0, 1): the share of a pass's photons
    /// a pixel keeps (sppm: N' = N + αM, R'² = R² N' / (N + M)), or pass
    /// i + 1 gathers with r² = r_i² (i + α) / (i + 1) (pppm).
    alpha => alpha: In<Alpha> = DEFAULT_ALPHA;
    /// Time of the water simulation, s.
    time => time: In<Time> = 0.0;
    internal {
        /// Specular events after which a photon is dropped.
        max_bounces: u32 = 8;
        /// Compile the scene's counts of lights, primitives and waves into the
        /// pipelines (glsl/scene.glsl): the loops over them get constant bounds
        /// and the waves and primitives are copied into private memory once per
        /// invocation, which is what a SIMD CPU device wants. Off, the shaders
        /// read the counts and the arrays from the scene as they go (a GPU, whose
        /// uniform loads are cheap, may prefer that to the registers the copies
        /// take). The same image either way.
        specialize_scene_counts: bool = true;
    }
}

impl Settings {
    /// The defaults under `overrides` (a scene file's `[render]` under the
    /// flags: `flags.over(&file)`), the one merge of render, animate and
    /// bench. Defaults that the chosen modes leave without meaning give way
    /// unless given: the naive gather sorts nothing, and a map holding
    /// direct light needs photons everywhere.
    pub fn with(overrides: &RenderOverrides) -> Self {
        let mut settings = Self::default().with_given(overrides);
        if overrides.sort.is_none() && settings.gather == GatherMode::Naive {
            settings.sort = SortMode::Cpu;
        }
        if overrides.emit.is_none() && settings.direct == DirectLight::Photons {
            settings.emit = Emission::Uniform;
        }
        if overrides.splat.is_none() && settings.estimator == Estimator::Pppm {
            settings.splat = Splat::Off;
        }
        settings
    }

    /// The paper's settings: its map size, emitted everywhere, sorted on
    /// the CPU through staging, the ε-slab of the sorted range, its ε, one
    /// radius for the whole image. The defaults differ only in what makes
    /// a progressive render converge faster here (more photons a pass,
    /// aimed emission, the grid gather, the sort by device, a smaller ε,
    /// a radius per pixel).
    pub fn paper() -> Self {
        Self {
            photon_map_side: 256,
            gather_radius_fraction: 0.015,
            gather: GatherMode::Sorted,
            sort: SortMode::Cpu,
            emit: Emission::Uniform,
            // One radius for every pixel, ε in the first pass.
            estimator: Estimator::Pppm,
            splat: Splat::Off,
            ..Self::default()
        }
    }
}

impl Settings {
    /// Checks what needs no device.
    pub fn validate(&self) -> Result<(), InvalidSettings> {
        let invalid = |s: String| Err(InvalidSettings(s));
        let ranges = [
            TraceDepth::check(self.trace_depth).err(),
            GatherRadiusFraction::check(self.gather_radius_fraction).err(),
            PhotonMapSide::check(self.photon_map_side).err(),
            ImageSide::check(self.size.width).err(),
            ImageSide::check(self.size.height).err(),
            Alpha::check(self.alpha).err(),
            Time::check(self.time).err(),
        ];
        if let Some(message) = ranges.into_iter().flatten().next() {
            return invalid(message);
        }
        if self.max_bounces == 0 {
            return invalid("max bounces must be at least 1".into());
        }
        if self.gather == GatherMode::Naive && self.sort == SortMode::Gpu {
            return invalid(
                "the naive gather does not sort; use --sort gpu with --gather sorted or grid"
                    .into(),
            );
        }
        if self.splat == Splat::Direct && self.estimator == Estimator::Pppm {
            return invalid(
                "--splat direct combines light tracing with SPPM's per-pixel statistics; use \
                 --estimator sppm with it, or --splat off with --estimator pppm"
                    .into(),
            );
        }
        if self.emit == Emission::Aimed && self.direct == DirectLight::Photons {
            return invalid(
                "aimed emission sends photons only toward specular objects, so the map cannot \
                 hold direct light; use --direct rays with --emit aimed"
                    .into(),
            );
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(text: &str) -> RenderOverrides {
        toml::from_str(text).unwrap()
    }

    #[test]
    fn flags_override_the_file_which_overrides_the_defaults() {
        let from_file = file("depth = 3\nepsilon = 0.01\nsize = [64, 32]");
        let flags = RenderOverrides {
            depth: Some(In::new(4).unwrap()),
            ..Default::default()
        };
        let s = Settings::with(&flags.over(&from_file));
        assert_eq!(s.trace_depth, 4);
        assert_eq!(s.gather_radius_fraction, 0.01);
        assert_eq!(
            s.size,
            ImageSize {
                width: 64,
                height: 32
            }
        );
        assert_eq!(s.photon_map_side, Settings::default().photon_map_side);
        assert_eq!(
            Settings::with(&RenderOverrides::default()),
            Settings::default()
        );
    }

    #[test]
    fn modes_without_meaning_give_way_unless_given() {
        let naive = file("gather = \"naive\"");
        assert_eq!(Settings::with(&naive).sort, SortMode::Cpu);
        let photons = file("direct = \"photons\"");
        assert_eq!(Settings::with(&photons).emit, Emission::Uniform);
        let pppm = file("estimator = \"pppm\"");
        assert_eq!(Settings::with(&pppm).splat, Splat::Off);
        let pppm_splat = file("estimator = \"pppm\"\nsplat = \"direct\"");
        assert!(Settings::with(&pppm_splat).validate().is_err());
        let both = file("gather = \"naive\"\nsort = \"gpu\"");
        assert_eq!(Settings::with(&both).sort, SortMode::Gpu);
        assert!(Settings::with(&both).validate().is_err());
    }

    #[test]
    fn ranges_are_checked_where_a_value_is_read_and_in_validate() {
        for text in [
            "depth = 5",
            "depth = 0",
            "depth = 1.5",
            "epsilon = 0",
            "alpha = 1",
            "size = 0",
        ] {
            assert!(toml::from_str::<RenderOverrides>(text).is_err(), "{text}");
        }
        assert!("5".parse::<In<TraceDepth>>().is_err());
        assert_eq!("4".parse::<In<TraceDepth>>().unwrap().0, 4);
        assert_eq!("640x480".parse::<ImageSize>().unwrap().pixels(), 640 * 480);
        assert!("0x4".parse::<ImageSize>().is_err());
        let deep = Settings {
            trace_depth: 5,
            ..Settings::default()
        };
        let message = deep.validate().unwrap_err().to_string();
        assert!(message.contains(TraceDepth::HINT), "{message}");
    }

    #[test]
    fn every_key_is_a_field_of_the_file_section() {
        let err = toml::from_str::<RenderOverrides>("bogus = 1")
            .unwrap_err()
            .to_string();
        for key in [
            "photons", "size", "depth", "epsilon", "alpha", "aov", "pass2", "seed",
        ] {
            assert!(err.contains(key), "{key} missing from: {err}");
        }
    }
}
