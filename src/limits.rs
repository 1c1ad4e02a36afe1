//! The ranges that work, shared by the settings, the command line and the
//! scene files (docs/limits.md lists them with where each is enforced). A
//! render setting's range is a [`Limit`]: the flag's parser, the scene
//! file's `[render]` reader and `Settings::validate` all check it, and its
//! words are in each message.

use std::fmt;
use std::marker::PhantomData;
use std::str::FromStr;

/// The range of one setting, its name in messages and the range in words.
pub trait Limit: 'static + Send + Sync {
    type Value: Copy + PartialOrd + fmt::Display + FromStr + Number + Send + Sync;
    /// What the value is: "trace depth".
    const WHAT: &'static str;
    const MIN: Self::Value;
    const MAX: Self::Value;
    /// Whether the ends themselves are outside the range.
    const OPEN: bool = false;
    /// The range in words, with an example: "1 to 4, e.g. 2".
    const HINT: &'static str;

    fn contains(v: Self::Value) -> bool {
        if Self::OPEN {
            v > Self::MIN && v < Self::MAX
        } else {
            v >= Self::MIN && v <= Self::MAX
        }
    }

    /// "trace depth 5 is out of range; use 1 to 4, e.g. 2", or `Ok`.
    fn check(v: Self::Value) -> Result<Self::Value, String> {
        if Self::contains(v) {
            Ok(v)
        } else {
            Err(format!(
                "{} {} is out of range; use {}",
                Self::WHAT,
                v.shown(),
                Self::HINT
            ))
        }
    }
}

/// A setting's number type: read from a scene file's number, shown short.
pub trait Number: Sized {
    /// The value of a number the file holds, if it is one of this type.
    fn from_f64(v: f64) -> Option<Self>;
    fn shown(self) -> String;
}

impl Number for u32 {
    fn from_f64(v: f64) -> Option<Self> {
        (v.fract() == 0.0 && (0.0..=u32::MAX as f64).contains(&v)).then_some(v as u32)
    }
    fn shown(self) -> String {
        self.to_string()
    }
}

impl Number for f32 {
    fn from_f64(v: f64) -> Option<Self> {
        let narrow = v as f32;
        // A finite number beyond f32 is out of range, not infinite.
        (narrow.is_finite() || !v.is_finite()).then_some(narrow)
    }
    fn shown(self) -> String {
        shown(self as f64)
    }
}

macro_rules! limits {
    ($( $(#[doc = $doc:literal])* $name:ident: $ty:ty = $min:expr, $max:expr $(, open $open:literal)?;
        $what:literal, $hint:literal; )+) => {$(
        $(#[doc = $doc])*
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct $name;
        impl Limit for $name {
            type Value = $ty;
            const WHAT: &'static str = $what;
            const MIN: $ty = $min;
            const MAX: $ty = $max;
            $(const OPEN: bool = $open;)?
            const HINT: &'static str = $hint;
        }
    )+};
}

limits! {
    /// Specular bounces followed along a camera path.
    TraceDepth: u32 = 1, 4; "trace depth", "1 to 4, e.g. 2";
    /// The photon map's side: more than 65535 would not index a map row.
    PhotonMapSide: u32 = 1, 65535; "photon-map side", "1 to 65535, e.g. 1024";
    /// The gather radius ε as a fraction of the scene size: below the least,
    /// ε² and the grid's cells near f32's smallest normal numbers; above the
    /// most, a disc larger than the scene.
    GatherRadiusFraction: f32 = 1.0e-5, 1.0;
        "gather radius (epsilon)", "0.00001 to 1 (a fraction of the scene size, e.g. 0.008)";
    /// An image side.
    ImageSide: u32 = 1, 16384; "image side", "1 to 16384";
    /// The time of the water, s: the waves' phases ω t stay exact enough in
    /// f32 well below the largest.
    Time: f32 = -1.0e6, 1.0e6; "time", "-1000000 to 1000000 s";
    /// Progressive rendering's α (Knaus & Zwicker 2011).
    Alpha: f32 = 0.0, 1.0, open true;
        "alpha", "a number between 0 and 1 (exclusive), e.g. 0.667";
}

/// A value of `L`'s type known to lie in its range: what a flag or a scene
/// file's `[render]` key reads (`FromStr` for clap, `Deserialize` for the
/// file), refused with `L`'s words otherwise.
pub struct In<L: Limit>(pub L::Value, PhantomData<L>);

impl<L: Limit> In<L> {
    pub fn new(v: L::Value) -> Result<Self, String> {
        L::check(v).map(|v| Self(v, PhantomData))
    }
}

impl<L: Limit> Clone for In<L> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<L: Limit> Copy for In<L> {}
impl<L: Limit> PartialEq for In<L> {
    fn eq(&self, other: &Self) -> bool {
        self.0 == other.0
    }
}
impl<L: Limit> fmt::Debug for In<L> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.0)
    }
}

impl<L: Limit> FromStr for In<L> {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        s.trim()
            .parse::<L::Value>()
            .ok()
            .filter(|v| L::contains(*v))
            .map(|v| Self(v, PhantomData))
            .ok_or_else(|| format!("{} is not a valid {}; use {}", quoted(s), L::WHAT, L::HINT))
    }
}

impl<'de, L: Limit> serde::Deserialize<'de> for In<L> {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let wide = d.deserialize_any(NumberVisitor)?;
        L::Value::from_f64(wide)
            .filter(|v| L::contains(*v))
            .map(|v| Self(v, PhantomData))
            .ok_or_else(|| {
                serde::de::Error::custom(format!(
                    "expected a {} of {}, got {}",
                    L::WHAT,
                    L::HINT,
                    shown(wide)
                ))
            })
    }
}

/// Accepts integers and floats alike (TOML's `1` is an integer), so that a
/// type error reads "expected a number".
pub(crate) struct NumberVisitor;

impl serde::de::Visitor<'_> for NumberVisitor {
    type Value = f64;
    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a number")
    }
    fn visit_f64<E>(self, v: f64) -> Result<f64, E> {
        Ok(v)
    }
    fn visit_i64<E>(self, v: i64) -> Result<f64, E> {
        Ok(v as f64)
    }
    fn visit_u64<E>(self, v: u64) -> Result<f64, E> {
        Ok(v as f64)
    }
}

pub const MAX_IMAGE_SIDE: u32 = ImageSide::MAX;
pub const MIN_GATHER_RADIUS_FRACTION: f32 = GatherRadiusFraction::MIN;
pub const MAX_GATHER_RADIUS_FRACTION: f32 = GatherRadiusFraction::MAX;
pub const MAX_TIME: f32 = Time::MAX;

/// The largest magnitude of any number in a scene file (metres, W, …):
/// beyond it, the products the renderer forms (areas, powers, squared
/// distances) would leave f32's range.
pub const MAX_MAGNITUDE: f32 = 1.0e5;
/// The smallest positive length or value a scene file takes: below it,
/// squares and reciprocals would underflow or overflow.
pub const MIN_POSITIVE: f32 = 1.0e-5;

/// A value as an error message shows it: short, whatever its size.
pub fn shown(v: f64) -> String {
    if v.is_finite() && (v == 0.0 || (1e-4..1e6).contains(&v.abs())) {
        format!("{}", v as f32)
    } else {
        format!("{:.3e}", v)
    }
}

/// A flag's value as an error message quotes it: at most 24 characters.
pub fn quoted(s: &str) -> String {
    if s.chars().count() <= 24 {
        format!("{s:?}")
    } else {
        format!("{:?}…", s.chars().take(24).collect::<String>())
    }
}
