//! Scene files: TOML, described in `scenes/README.md`. Every field is
//! checked where it is read, so an error names the file, the line and the
//! field ("light[1].kind: expected one of point, rect, got `spot`");
//! unknown fields are errors.

use super::{pool, Camera, Light, Material, Scene, Shape, Surface, Tiles, Water, Wave};
use glam::{Vec2, Vec3};
use serde::de::{self, Deserializer};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::f32::consts::PI;
use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// A scene file's `[render]` section: defaults for the render settings,
/// which command-line flags override.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RenderDefaults {
    pub size: Option<(u32, u32)>,
    pub photons: Option<u32>,
    pub epsilon: Option<f32>,
    pub depth: Option<u32>,
    pub seed: Option<u32>,
    pub time: Option<f32>,
    pub kernel: Option<crate::modes::Kernel>,
    pub gather: Option<crate::modes::GatherMode>,
    pub sort: Option<crate::modes::SortMode>,
    pub emit: Option<crate::modes::Emission>,
}

#[derive(Clone, Debug, PartialEq)]
pub struct SceneFile {
    pub scene: Scene,
    pub render: RenderDefaults,
}

/// What is wrong with a scene file, and where.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub struct SceneError {
    pub file: PathBuf,
    /// 1-based line and column, when known.
    pub location: Option<(usize, usize)>,
    /// The field, e.g. `light[1].kind`; empty for the whole file.
    pub field: String,
    pub message: String,
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some((line, column)) = self.location {
            write!(f, ":{line}:{column}")?;
        }
        if !self.field.is_empty() {
            write!(f, ": {}", self.field)?;
        }
        write!(f, ": {}", self.message)
    }
}

/// Reads and checks a scene file.
pub fn load(path: &Path) -> Result<SceneFile, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|e| SceneError {
        file: path.to_path_buf(),
        location: None,
        field: String::new(),
        message: format!("cannot read the scene file ({e}); check the path"),
    })?;
    parse(&text, path)
}

/// Parses scene-file text; `file` only names it in errors.
pub fn parse(text: &str, file: &Path) -> Result<SceneFile, SceneError> {
    let located = |span: Option<Range<usize>>, field: String, message: String| SceneError {
        file: file.to_path_buf(),
        location: span.map(|s| line_column(text, s.start)),
        field,
        message,
    };
    let spec: SceneSpec =
        serde_path_to_error::deserialize(toml::Deserializer::new(text)).map_err(|e| {
            let field = field_path(e.path());
            let inner = e.into_inner();
            // One line: toml's syntax messages span several.
            let message = inner
                .message()
                .trim()
                .lines()
                .collect::<Vec<_>>()
                .join("; ");
            located(inner.span(), field, message)
        })?;
    build(spec).map_err(|e| located(Some(e.span), e.field, e.message))
}

fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, column)
}

/// `light[1].kind`, leaving out the segments `toml::Spanned` adds.
fn field_path(path: &serde_path_to_error::Path) -> String {
    let mut out = String::new();
    for segment in path.iter() {
        match segment {
            serde_path_to_error::Segment::Seq { index } => out.push_str(&format!("[{index}]")),
            serde_path_to_error::Segment::Map { key }
            | serde_path_to_error::Segment::Enum { variant: key } => {
                if key.starts_with("$__") {
                    continue;
                }
                if !out.is_empty() {
                    out.push('.');
                }
                out.push_str(key);
            }
            serde_path_to_error::Segment::Unknown => {}
        }
    }
    out
}

// ---- Checked values: each rejects what makes no sense where it is read ----

/// Accepts integers and floats alike (TOML's `1` is an integer), so that a
/// type error reads "expected a number".
struct NumberVisitor;

impl de::Visitor<'_> for NumberVisitor {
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

use crate::limits::{shown, MAX_MAGNITUDE, MIN_POSITIVE};

macro_rules! checked_number {
    ($name:ident, $what:literal, $ok:expr) => {
        #[derive(Clone, Copy, Debug, PartialEq)]
        struct $name(f32);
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
    Ior,
    "an index of refraction from 1 to 10 (water 1.33, glass 1.5)",
    |v| (1.0..=10.0).contains(&v)
);
checked_number!(
    Epsilon,
    "a gather radius from 0.00001 to 1 (a fraction of the scene size, e.g. 0.008)",
    |v| (crate::limits::MIN_GATHER_RADIUS_FRACTION..=crate::limits::MAX_GATHER_RADIUS_FRACTION)
        .contains(&v)
);
checked_number!(Time, "a time from -1000000 to 1000000 s", |v| v.abs()
    <= crate::limits::MAX_TIME);

/// A count within `LO..=HI`, with the range in the message.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Count<const LO: u32, const HI: u32>(u32);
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
struct V3(Vec3);
impl<'de> Deserialize<'de> for V3 {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let [x, y, z] = <[Finite; 3]>::deserialize(d)?;
        Ok(V3(Vec3::new(x.0, y.0, z.0)))
    }
}

/// `[x, y]`, finite.
#[derive(Clone, Copy, Debug, PartialEq)]
struct V2(Vec2);
impl<'de> Deserialize<'de> for V2 {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let [x, y] = <[Finite; 2]>::deserialize(d)?;
        Ok(V2(Vec2::new(x.0, y.0)))
    }
}

/// A colour, `[r, g, b]` or one number for grey, each ≥ 0.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Rgb(Vec3);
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
struct Albedo(Vec3);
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

/// An image size: `512` or `[640, 480]`.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Size(u32, u32);
impl<'de> Deserialize<'de> for Size {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        #[derive(Deserialize)]
        #[serde(untagged)]
        enum Either {
            Square(u32),
            Pair([u32; 2]),
        }
        let err = || {
            de::Error::custom(format!(
                "expected a size of 1 to {} a side: 512 or [640, 480]",
                crate::limits::MAX_IMAGE_SIDE
            ))
        };
        let (w, h) = match Either::deserialize(d).map_err(|_| err())? {
            Either::Square(s) => (s, s),
            Either::Pair([w, h]) => (w, h),
        };
        let side = 1..=crate::limits::MAX_IMAGE_SIDE;
        if !side.contains(&w) || !side.contains(&h) {
            return Err(err());
        }
        Ok(Size(w, h))
    }
}

/// A `kind = "..."` field: one of a fixed list of names.
macro_rules! kind_enum {
    ($name:ident { $($variant:ident = $text:literal),+ $(,)? }) => {
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        enum $name { $($variant),+ }
        impl $name {
            const NAMES: &'static [&'static str] = &[$($text),+];
            fn name(self) -> &'static str {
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
kind_enum!(LightKind { Point = "point", Rect = "rect" });
kind_enum!(MaterialKind { Diffuse = "diffuse", Mirror = "mirror", Dielectric = "dielectric" });
kind_enum!(ShapeKind { Rect = "rect", Plane = "plane", Box = "box", Sphere = "sphere" });

// ---- The file's structure --------------------------------------------------

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SceneSpec {
    #[serde(default)]
    render: RenderSpec,
    camera: Spanned<CameraSpec>,
    #[serde(default)]
    light: Vec<Spanned<LightSpec>>,
    #[serde(default)]
    materials: BTreeMap<String, Spanned<MaterialSpec>>,
    floor: Option<Spanned<FloorSpec>>,
    walls: Option<Spanned<WallsSpec>>,
    #[serde(default)]
    surface: Vec<Spanned<SurfaceSpec>>,
    water: Option<Spanned<WaterSpec>>,
    ambient: Option<NonNegative>,
    sky: Option<Rgb>,
}

#[derive(Deserialize, Default)]
#[serde(deny_unknown_fields)]
struct RenderSpec {
    size: Option<Size>,
    photons: Option<Count<1, 65535>>,
    epsilon: Option<Epsilon>,
    depth: Option<Count<1, 4>>,
    seed: Option<u32>,
    time: Option<Time>,
    kernel: Option<crate::modes::Kernel>,
    gather: Option<crate::modes::GatherMode>,
    sort: Option<crate::modes::SortMode>,
    emit: Option<crate::modes::Emission>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraSpec {
    kind: CameraKind,
    origin: V3,
    target: Option<V3>,
    up: Option<V3>,
    fov: Option<Positive>,
    direction: Option<V3>,
    width: Option<Positive>,
    height: Option<Positive>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct LightSpec {
    kind: LightKind,
    position: Option<V3>,
    intensity: Option<NonNegative>,
    centre: Option<V3>,
    normal: Option<V3>,
    edge_u: Option<V3>,
    edge_v: Option<V3>,
    size: Option<[Positive; 2]>,
    radiance: Option<NonNegative>,
    power: Option<NonNegative>,
    color: Option<Rgb>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MaterialSpec {
    kind: MaterialKind,
    albedo: Option<Albedo>,
    tiles: Option<TilesSpec>,
    reflectance: Option<Albedo>,
    ior: Option<Ior>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TilesSpec {
    size: Positive,
    albedo_b: Albedo,
    grout: Option<NonNegative>,
    grout_albedo: Option<Albedo>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FloorSpec {
    min: V2,
    max: V2,
    height: Option<Finite>,
    material: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct WallsSpec {
    height: Positive,
    material: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct SurfaceSpec {
    kind: ShapeKind,
    material: String,
    centre: Option<V3>,
    edge_u: Option<V3>,
    edge_v: Option<V3>,
    point: Option<V3>,
    normal: Option<V3>,
    min: Option<V3>,
    max: Option<V3>,
    radius: Option<Positive>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct WaterSpec {
    min: Option<V2>,
    max: Option<V2>,
    rest_height: Finite,
    ior: Option<Ior>,
    #[serde(default)]
    waves: Vec<WaveSpec>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct WaveSpec {
    amplitude: Finite,
    k: V2,
    phase: Option<Finite>,
}

// ---- From the file's structure to a Scene ---------------------------------

/// An error found after parsing: in the table at `span`.
struct Invalid {
    span: Range<usize>,
    field: String,
    message: String,
}

type Built<T> = Result<T, Invalid>;

/// Checks a table's kind-specific fields: those the kind needs are present,
/// and none belongs to another kind.
struct Fields<'a> {
    span: Range<usize>,
    field: String,
    kind: &'a str,
    what: &'a str,
}

impl Fields<'_> {
    fn invalid(&self, message: String) -> Invalid {
        Invalid {
            span: self.span.clone(),
            field: self.field.clone(),
            message,
        }
    }

    fn require<T: Copy>(&self, name: &str, value: Option<T>) -> Built<T> {
        value.ok_or_else(|| self.invalid(format!("a {} {} needs `{name}`", self.kind, self.what)))
    }

    /// `present`: (name, given?) of the fields the kind does not use.
    fn reject(&self, present: &[(&str, bool)]) -> Built<()> {
        match present.iter().find(|(_, given)| *given) {
            Some((name, _)) => Err(self.invalid(format!(
                "`{name}` is not a field of a {} {}",
                self.kind, self.what
            ))),
            None => Ok(()),
        }
    }
}

fn build(spec: SceneSpec) -> Built<SceneFile> {
    let render = RenderDefaults {
        size: spec.render.size.map(|s| (s.0, s.1)),
        photons: spec.render.photons.map(|n| n.0),
        epsilon: spec.render.epsilon.map(|e| e.0),
        depth: spec.render.depth.map(|n| n.0),
        seed: spec.render.seed,
        time: spec.render.time.map(|t| t.0),
        kernel: spec.render.kernel,
        gather: spec.render.gather,
        sort: spec.render.sort,
        emit: spec.render.emit,
    };
    let camera = build_camera(&spec.camera)?;

    let names: Vec<&String> = spec.materials.keys().collect();
    let materials = spec
        .materials
        .iter()
        .map(|(name, m)| build_material(name, m))
        .collect::<Result<Vec<_>, _>>()?;
    let material_index = |name: &str, span: Range<usize>, field: String| -> Built<usize> {
        names
            .iter()
            .position(|n| *n == name)
            .ok_or_else(|| Invalid {
                span,
                field,
                message: if names.is_empty() {
                    format!("no material named `{name}`: the file defines no [materials]")
                } else {
                    format!(
                        "no material named `{name}`; defined: {}",
                        names
                            .iter()
                            .map(|s| s.as_str())
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                },
            })
    };

    // The floor and the walls are open rectangles: a dielectric needs a
    // closed surface to enclose its medium.
    let open_surface_material = |name: &str, span: Range<usize>, field: String| {
        let index = material_index(name, span.clone(), field.clone())?;
        if spec.materials[names[index]].get_ref().kind == MaterialKind::Dielectric {
            let part = field.split('.').next().unwrap_or("surface").to_string();
            return Err(Invalid {
                span,
                field,
                message: format!(
                    "material `{name}` is a dielectric, which needs a closed surface (a box or \
                     sphere [[surface]]) to enclose its medium; give the {part} a diffuse or \
                     mirror material"
                ),
            });
        }
        Ok(index)
    };
    let mut surfaces = Vec::new();
    let mut floor_extent = None;
    if let Some(floor) = &spec.floor {
        let f = floor.get_ref();
        let (min, max) = (f.min.0, f.max.0);
        if min.cmpge(max).any() {
            return Err(Invalid {
                span: floor.span(),
                field: "floor".into(),
                message: format!("min {min} must be below max {max} on both axes"),
            });
        }
        let z = f.height.map_or(0.0, |h| h.0);
        let material = open_surface_material(&f.material, floor.span(), "floor.material".into())?;
        surfaces.push(Surface {
            shape: pool::floor(min, max, z),
            material,
        });
        floor_extent = Some((min, max, z));
    }
    if let Some(walls) = &spec.walls {
        let w = walls.get_ref();
        let Some((min, max, z)) = floor_extent else {
            return Err(Invalid {
                span: walls.span(),
                field: "walls".into(),
                message: "walls stand on the floor's edges: add a [floor]".into(),
            });
        };
        let material = open_surface_material(&w.material, walls.span(), "walls.material".into())?;
        surfaces.extend(
            pool::walls(min, max, z, w.height.0)
                .into_iter()
                .map(|shape| Surface { shape, material }),
        );
    }
    for (i, s) in spec.surface.iter().enumerate() {
        let field = format!("surface[{i}]");
        let material =
            material_index(&s.get_ref().material, s.span(), format!("{field}.material"))?;
        let shape = build_shape(s, &field, spec.materials[names[material]].get_ref())?;
        surfaces.push(Surface { shape, material });
    }

    let lights = spec
        .light
        .iter()
        .enumerate()
        .map(|(i, l)| build_light(l, format!("light[{i}]")))
        .collect::<Result<Vec<_>, _>>()?;
    if lights.is_empty() {
        return Err(Invalid {
            span: 0..0,
            field: "light".into(),
            message: "the scene has no light; add a [[light]] table".into(),
        });
    }

    let water = spec
        .water
        .as_ref()
        .map(|w| build_water(w, floor_extent.map(|(min, max, _)| (min, max))))
        .transpose()?;

    Ok(SceneFile {
        scene: Scene {
            camera,
            lights,
            materials,
            surfaces,
            water,
            ambient_irradiance: spec.ambient.map_or(0.0, |a| a.0),
            sky_radiance: spec.sky.map_or(Vec3::ZERO, |s| s.0),
        },
        render,
    })
}

fn build_camera(camera: &Spanned<CameraSpec>) -> Built<Camera> {
    let c = camera.get_ref();
    let fields = Fields {
        span: camera.span(),
        field: "camera".into(),
        kind: c.kind.name(),
        what: "camera",
    };
    let up = c.up.map_or(Vec3::Z, |u| u.0);
    let check_frame = |forward: Vec3| -> Built<()> {
        if forward.length_squared() == 0.0 {
            return Err(fields.invalid("the view direction is zero".into()));
        }
        if forward.normalize().cross(up.normalize_or_zero()).length() < 1e-4 {
            return Err(fields.invalid(format!(
                "`up` {up} is parallel to the view direction; give an `up` across it"
            )));
        }
        Ok(())
    };
    match c.kind {
        CameraKind::Pinhole => {
            fields.reject(&[
                ("direction", c.direction.is_some()),
                ("width", c.width.is_some()),
                ("height", c.height.is_some()),
            ])?;
            let target = fields.require("target", c.target)?.0;
            let fov = c.fov.map_or(45.0, |f| f.0);
            if fov >= 180.0 {
                return Err(fields.invalid(format!("fov {fov} must be below 180 degrees")));
            }
            check_frame(target - c.origin.0)?;
            Ok(Camera::Pinhole {
                origin: c.origin.0,
                target,
                up,
                fov_y_degrees: fov,
            })
        }
        CameraKind::Orthographic => {
            fields.reject(&[("target", c.target.is_some()), ("fov", c.fov.is_some())])?;
            let direction = fields.require("direction", c.direction)?.0;
            check_frame(direction)?;
            Ok(Camera::Orthographic {
                origin: c.origin.0,
                direction,
                up,
                width: fields.require("width", c.width)?.0,
                height: fields.require("height", c.height)?.0,
            })
        }
    }
}

fn build_light(light: &Spanned<LightSpec>, field: String) -> Built<Light> {
    let l = light.get_ref();
    let fields = Fields {
        span: light.span(),
        field,
        kind: l.kind.name(),
        what: "light",
    };
    let color = l.color.map_or(Vec3::ONE, |c| c.0);
    let light = match l.kind {
        LightKind::Point => {
            fields.reject(&[
                ("centre", l.centre.is_some()),
                ("normal", l.normal.is_some()),
                ("edge_u", l.edge_u.is_some()),
                ("edge_v", l.edge_v.is_some()),
                ("size", l.size.is_some()),
                ("radiance", l.radiance.is_some()),
            ])?;
            let intensity = match (l.intensity, l.power) {
                (Some(i), None) => i.0,
                (None, Some(p)) => p.0 / (4.0 * PI),
                _ => {
                    return Err(fields
                        .invalid("give exactly one of `intensity` (W/sr) and `power` (W)".into()))
                }
            };
            Light::Point {
                position: fields.require("position", l.position)?.0,
                intensity,
                color,
            }
        }
        LightKind::Rect => {
            fields.reject(&[
                ("position", l.position.is_some()),
                ("intensity", l.intensity.is_some()),
            ])?;
            let centre = fields.require("centre", l.centre)?.0;
            let (edge_u, edge_v) =
                match (l.edge_u, l.edge_v, l.size) {
                    (Some(u), Some(v), None) => {
                        let (u, v) = (u.0, v.0);
                        match l.normal {
                            None => (u, v),
                            Some(n) => {
                                let n = n.0;
                                let c = u.cross(v);
                                if n.length_squared() == 0.0
                                    || c.length_squared() == 0.0
                                    || c.normalize().dot(n.normalize()).abs() < 0.999
                                {
                                    return Err(fields.invalid(
                                        "`normal` must be perpendicular to both edges".into(),
                                    ));
                                }
                                // Emit on the normal's side.
                                if c.dot(n) > 0.0 {
                                    (u, v)
                                } else {
                                    (v, u)
                                }
                            }
                        }
                    }
                    (None, None, Some([w, h])) => {
                        let n = fields.require("normal", l.normal)?.0.normalize_or_zero();
                        if n == Vec3::ZERO {
                            return Err(fields.invalid("`normal` is zero".into()));
                        }
                        let helper = if n.x.abs() < 0.9 { Vec3::X } else { Vec3::Y };
                        let t = n.cross(helper).normalize();
                        (t * w.0, n.cross(t) * h.0)
                    }
                    _ => return Err(fields.invalid(
                        "give the rectangle as `edge_u` and `edge_v`, or as `normal` and `size`"
                            .into(),
                    )),
                };
            let area = edge_u.cross(edge_v).length();
            if area <= 1e-12 {
                return Err(fields.invalid(format!(
                    "the rectangle has zero size (edge_u {edge_u} × edge_v {edge_v} = 0); \
                     give two non-parallel, non-zero edges"
                )));
            }
            let radiance = match (l.radiance, l.power) {
                (Some(r), None) => r.0,
                (None, Some(p)) => p.0 / (PI * area),
                _ => {
                    return Err(fields.invalid(
                        "give exactly one of `radiance` (W/(m²·sr)) and `power` (W)".into(),
                    ))
                }
            };
            Light::Rect {
                centre,
                edge_u,
                edge_v,
                radiance,
                color,
            }
        }
    };
    if light.power().max_element() <= 0.0 {
        return Err(fields.invalid("the light emits no power; give it a positive power".into()));
    }
    Ok(light)
}

fn build_material(name: &str, material: &Spanned<MaterialSpec>) -> Built<Material> {
    let m = material.get_ref();
    let fields = Fields {
        span: material.span(),
        field: format!("materials.{name}"),
        kind: m.kind.name(),
        what: "material",
    };
    match m.kind {
        MaterialKind::Diffuse => {
            fields.reject(&[
                ("reflectance", m.reflectance.is_some()),
                ("ior", m.ior.is_some()),
            ])?;
            Ok(Material::Diffuse {
                albedo: m.albedo.map_or(Vec3::splat(0.8), |a| a.0),
                tiles: m.tiles.as_ref().map(|t| Tiles {
                    size: t.size.0,
                    grout_width: t.grout.map_or(0.0, |g| g.0),
                    albedo_b: t.albedo_b.0,
                    grout_albedo: t.grout_albedo.map_or(Vec3::splat(0.15), |g| g.0),
                }),
            })
        }
        MaterialKind::Mirror => {
            fields.reject(&[
                ("albedo", m.albedo.is_some()),
                ("tiles", m.tiles.is_some()),
                ("ior", m.ior.is_some()),
            ])?;
            Ok(Material::Mirror {
                reflectance: m.reflectance.map_or(Vec3::ONE, |r| r.0),
            })
        }
        MaterialKind::Dielectric => {
            fields.reject(&[
                ("albedo", m.albedo.is_some()),
                ("tiles", m.tiles.is_some()),
                ("reflectance", m.reflectance.is_some()),
            ])?;
            Ok(Material::Dielectric {
                ior: m.ior.map_or(1.5, |i| i.0),
            })
        }
    }
}

fn build_shape(
    surface: &Spanned<SurfaceSpec>,
    field: &str,
    material: &MaterialSpec,
) -> Built<Shape> {
    let s = surface.get_ref();
    let fields = Fields {
        span: surface.span(),
        field: field.to_string(),
        kind: s.kind.name(),
        what: "surface",
    };
    let closed = matches!(s.kind, ShapeKind::Box | ShapeKind::Sphere);
    if material.kind == MaterialKind::Dielectric && !closed {
        return Err(fields.invalid(format!(
            "material `{}` is a dielectric, which needs a closed surface (box or sphere) to \
             enclose its medium",
            s.material
        )));
    }
    let shape = match s.kind {
        ShapeKind::Rect => {
            fields.reject(&[
                ("point", s.point.is_some()),
                ("normal", s.normal.is_some()),
                ("min", s.min.is_some()),
                ("max", s.max.is_some()),
                ("radius", s.radius.is_some()),
            ])?;
            let (edge_u, edge_v) = (
                fields.require("edge_u", s.edge_u)?.0,
                fields.require("edge_v", s.edge_v)?.0,
            );
            if edge_u.cross(edge_v).length() <= 1e-12 {
                return Err(fields.invalid(
                    "the rectangle has zero size: give two non-parallel, non-zero edges".into(),
                ));
            }
            Shape::Rect {
                centre: fields.require("centre", s.centre)?.0,
                edge_u,
                edge_v,
            }
        }
        ShapeKind::Plane => {
            fields.reject(&[
                ("centre", s.centre.is_some()),
                ("edge_u", s.edge_u.is_some()),
                ("edge_v", s.edge_v.is_some()),
                ("min", s.min.is_some()),
                ("max", s.max.is_some()),
                ("radius", s.radius.is_some()),
            ])?;
            let normal = fields.require("normal", s.normal)?.0;
            if normal.length_squared() == 0.0 {
                return Err(fields.invalid("`normal` is zero".into()));
            }
            Shape::Plane {
                point: fields.require("point", s.point)?.0,
                normal: normal.normalize(),
            }
        }
        ShapeKind::Box => {
            fields.reject(&[
                ("centre", s.centre.is_some()),
                ("edge_u", s.edge_u.is_some()),
                ("edge_v", s.edge_v.is_some()),
                ("point", s.point.is_some()),
                ("normal", s.normal.is_some()),
                ("radius", s.radius.is_some()),
            ])?;
            let (min, max) = (
                fields.require("min", s.min)?.0,
                fields.require("max", s.max)?.0,
            );
            if min.cmpge(max).any() {
                return Err(
                    fields.invalid(format!("min {min} must be below max {max} on every axis"))
                );
            }
            Shape::Box { min, max }
        }
        ShapeKind::Sphere => {
            fields.reject(&[
                ("edge_u", s.edge_u.is_some()),
                ("edge_v", s.edge_v.is_some()),
                ("point", s.point.is_some()),
                ("normal", s.normal.is_some()),
                ("min", s.min.is_some()),
                ("max", s.max.is_some()),
            ])?;
            Shape::Sphere {
                centre: fields.require("centre", s.centre)?.0,
                radius: fields.require("radius", s.radius)?.0,
            }
        }
    };
    Ok(shape)
}

fn build_water(water: &Spanned<WaterSpec>, floor: Option<(Vec2, Vec2)>) -> Built<Water> {
    let w = water.get_ref();
    let invalid = |message: String| Invalid {
        span: water.span(),
        field: "water".into(),
        message,
    };
    let (min, max) = match (w.min, w.max, floor) {
        (Some(min), Some(max), _) => (min.0, max.0),
        (None, None, Some(extent)) => extent,
        _ => {
            return Err(invalid(
                "give the water's extent as `min` and `max` ([x, y]); without them it covers \
                 the [floor]"
                    .into(),
            ))
        }
    };
    if min.cmpge(max).any() {
        return Err(invalid(format!(
            "min {min} must be below max {max} on both axes"
        )));
    }
    Ok(Water {
        min,
        max,
        rest_height: w.rest_height.0,
        ior: w.ior.map_or(1.33, |i| i.0),
        waves: w
            .waves
            .iter()
            .map(|wave| Wave {
                amplitude: wave.amplitude.0,
                k: wave.k.0,
                phase: wave.phase.map_or(0.0, |p| p.0),
            })
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn error(text: &str) -> SceneError {
        parse(text, Path::new("test.toml")).expect_err("an error")
    }

    const MINIMAL: &str = r#"
[camera]
kind = "pinhole"
origin = [0, -2, 2]
target = [0, 0, 0]

[[light]]
kind = "point"
position = [0, 0, 2]
intensity = 1.0
"#;

    #[test]
    fn minimal_file_parses_with_defaults() {
        let file = parse(MINIMAL, Path::new("m.toml")).unwrap();
        assert_eq!(file.scene.ambient_irradiance, 0.0);
        assert!(file.scene.water.is_none());
        assert!(matches!(
            file.scene.camera,
            Camera::Pinhole {
                fov_y_degrees: 45.0,
                up: Vec3::Z,
                ..
            }
        ));
    }

    #[test]
    fn errors_name_line_and_field() {
        let e = error(&MINIMAL.replace("kind = \"point\"", "kind = \"spot\""));
        assert_eq!(e.field, "light[0].kind");
        assert_eq!(e.location.map(|l| l.0), Some(8));
        assert!(e.message.contains("expected one of point, rect"), "{e}");
        assert!(e.to_string().starts_with("test.toml:8:"), "{e}");
    }

    #[test]
    fn unknown_field_is_an_error() {
        let e = error(&format!("{MINIMAL}colour = [1, 1, 1]\n"));
        assert_eq!(e.field, "light[0].colour");
        assert!(e.message.contains("unknown field"), "{e}");
    }

    #[test]
    fn wrong_kind_of_field_is_an_error() {
        let e = error(&format!("{MINIMAL}radiance = 3.0\n"));
        assert_eq!(e.field, "light[0]");
        assert!(e.message.contains("not a field of a point light"), "{e}");
    }
}
