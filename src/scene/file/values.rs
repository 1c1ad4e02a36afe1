//! The values a scene file holds, each checked where it is read: numbers in
//! their ranges, vectors, colours, sizes and the `kind` names.

use crate::limits::{shown, MAX_MAGNITUDE, MIN_POSITIVE};
use glam::{Vec2, Vec3};
use serde::de::{self, Deserializer};
use serde::Deserialize;
use std::fmt;

pub(super) use crate::limits::NumberVisitor;

macro_rules! checked_number {
    ($name:ident, $what:literal, $ok:expr) => {
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub(super) struct $name(pub(super) f32);
        impl<'de> Deserialize<'de> for $name {
            fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let wide = d.deserialize_any(NumberVisitor)?;
                let v = wide as f32;
                let ok: fn(f32) -> bool = $ok;
                if v.is_finite() && ok(v) {
                    Ok($name(v))
                } else {
                    Err(de::Error::custom(format!(
                        concat!("expected ", $what, ", got {}"),
                        shown(wide)
                    )))
                }
            }
        }
    };
}

checked_number!(Finite, "a number within ±100000", |v| v.abs()
    <= MAX_MAGNITUDE);
checked_number!(Positive, "a positive number from 0.00001 to 100000", |v| {
    (MIN_POSITIVE..=MAX_MAGNITUDE).contains(&v)
});
checked_number!(NonNegative, "a number from 0 to 100000", |v| (0.0
    ..=MAX_MAGNITUDE)
    .contains(&v));
checked_number!(
    IorNumber,
    "an index of refraction from 1 to 10 (water 1.33, glass 1.5)",
    |v| (1.0..=10.0).contains(&v)
);
checked_number!(
    Abbe,
    "an Abbe number from 5 to 200 (crown glass about 60, flint 30)",
    |v| { (5.0..=200.0).contains(&v) }
);

/// `ior`: a number (no dispersion) or the name of a measured material.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Ior {
    Number(IorNumber),
    Named(String),
}
impl<'de> Deserialize<'de> for Ior {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct IorVisitor;
        impl de::Visitor<'_> for IorVisitor {
            type Value = Ior;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                write!(f, "an index of refraction: a number, or a material's name")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Ior, E> {
                crate::spectrum::Ior::named(v).map_err(|e| E::custom(e.to_string()))?;
                Ok(Ior::Named(v.to_string()))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Ior, E> {
                IorNumber::deserialize(de::value::F64Deserializer::<E>::new(v)).map(Ior::Number)
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Ior, E> {
                self.visit_f64(v as f64)
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Ior, E> {
                self.visit_f64(v as f64)
            }
        }
        d.deserialize_any(IorVisitor)
    }
}
/// A count within `LO..=HI`, with the range in the message.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Count<const LO: u32, const HI: u32>(pub(super) u32);
impl<'de, const LO: u32, const HI: u32> Deserialize<'de> for Count<LO, HI> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = d.deserialize_any(NumberVisitor)?;
        if v.fract() == 0.0 && (LO as f64..=HI as f64).contains(&v) {
            Ok(Count(v as u32))
        } else {
            Err(de::Error::custom(format!(
                "expected a whole number from {LO} to {HI}, got {}",
                shown(v)
            )))
        }
    }
}

/// `[x, y, z]`, finite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct V3(pub(super) Vec3);
/// Exactly `N` values: an array with more or fewer is refused with both
/// lengths (serde's arrays would drop the extra ones).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Exactly<T, const N: usize>(pub(super) [T; N]);

impl<'de, T: Deserialize<'de>, const N: usize> Deserialize<'de> for Exactly<T, N> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct Visitor<T, const N: usize>(std::marker::PhantomData<T>);
        impl<'de, T: Deserialize<'de>, const N: usize> de::Visitor<'de> for Visitor<T, N> {
            type Value = Exactly<T, N>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                write!(f, "an array of {N}")
            }
            fn visit_seq<A: de::SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
                let mut values = Vec::with_capacity(N);
                while values.len() < N {
                    match seq.next_element::<T>()? {
                        Some(v) => values.push(v),
                        None => break,
                    }
                }
                let mut count = values.len();
                while seq.next_element::<de::IgnoredAny>()?.is_some() {
                    count += 1;
                }
                match <[T; N]>::try_from(values) {
                    Ok(array) if count == N => Ok(Exactly(array)),
                    _ => Err(de::Error::custom(format!(
                        "expected an array of exactly {N} values, got {count}"
                    ))),
                }
            }
        }
        d.deserialize_seq(Visitor::<T, N>(std::marker::PhantomData))
    }
}

impl<'de> Deserialize<'de> for V3 {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let Exactly([x, y, z]) = Exactly::<Finite, 3>::deserialize(d)?;
        Ok(V3(Vec3::new(x.0, y.0, z.0)))
    }
}

/// `[x, y]`, finite.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct V2(pub(super) Vec2);
impl<'de> Deserialize<'de> for V2 {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let Exactly([x, y]) = Exactly::<Finite, 2>::deserialize(d)?;
        Ok(V2(Vec2::new(x.0, y.0)))
    }
}

/// A colour, `[r, g, b]` or one number for grey, each ≥ 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Rgb(pub(super) Vec3);
impl<'de> Deserialize<'de> for Rgb {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Either {
            Grey(f64),
            Rgb([f64; 3]),
        }
        let v = match Either::deserialize(d)
            .map_err(|_| de::Error::custom("expected a colour: [r, g, b] or one number for grey"))?
        {
            Either::Grey(g) => Vec3::splat(g as f32),
            Either::Rgb([r, g, b]) => Vec3::new(r as f32, g as f32, b as f32),
        };
        if !v.is_finite() || v.min_element() < 0.0 || v.max_element() > MAX_MAGNITUDE {
            return Err(de::Error::custom(
                "expected colour channels from 0 to 100000",
            ));
        }
        Ok(Rgb(v))
    }
}

/// A reflectance or albedo: a colour within [0, 1] (no surface reflects more
/// than it receives).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Albedo(pub(super) Vec3);
impl<'de> Deserialize<'de> for Albedo {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let Rgb(v) = Rgb::deserialize(d)?;
        if v.max_element() > 1.0 {
            return Err(de::Error::custom(format!(
                "expected an albedo within 0 to 1 per channel, got {v}"
            )));
        }
        Ok(Albedo(v))
    }
}

/// A `kind = "..."` field: one of a fixed list of names.
macro_rules! kind_enum {
    ($name:ident { $($variant:ident = $text:literal),+ $(,)? }) => {
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub(super) enum $name { $($variant),+ }
        impl $name {
            pub(super) const NAMES: &'static [&'static str] = &[$($text),+];
            pub(super) fn name(self) -> &'static str {
                match self { $($name::$variant => $text),+ }
            }
        }
        impl<'de> Deserialize<'de> for $name {
            fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let s = String::deserialize(d)?;
                match s.as_str() {
                    $($text => Ok($name::$variant),)+
                    other => Err(de::Error::custom(format!(
                        "expected one of {}, got `{other}`",
                        Self::NAMES.join(", ")
                    ))),
                }
            }
        }
    };
}

kind_enum!(CameraKind { Pinhole = "pinhole", Orthographic = "orthographic" });
kind_enum!(LightKind { Point = "point", Rect = "rect", Sun = "sun", Sky = "sky" });
kind_enum!(MaterialKind { Diffuse = "diffuse", Mirror = "mirror", Dielectric = "dielectric" });
kind_enum!(ShapeKind {
    Rect = "rect",
    Plane = "plane",
    Box = "box",
    Sphere = "sphere",
    Convex = "convex",
    Prism = "prism",
    Mesh = "mesh",
});

/// A mesh's `scale`: one factor, or one per axis (a negative one mirrors).
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(untagged, expecting = "a scale: a positive number, or [x, y, z]")]
pub(super) enum Scale {
    Uniform(Positive),
    Axes(V3),
}

/// A mesh's `rotate`: Euler angles in degrees, or an axis and an angle.
#[derive(Clone, Copy, Debug, PartialEq, Deserialize)]
#[serde(
    untagged,
    expecting = "a rotation: [x, y, z] degrees about the fixed axes x, then y, then z, or { axis = [x, y, z], degrees = a }"
)]
pub(super) enum Rotate {
    Euler(V3),
    AxisAngle { axis: V3, degrees: Finite },
}
