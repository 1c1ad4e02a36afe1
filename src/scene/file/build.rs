//! From the file's structure to a `Scene`: names resolved, kinds' fields
//! checked, shapes and lights built, every error kept with its table.

use super::spec::*;
use super::values::*;
use super::{RenderDefaults, SceneFile};
use crate::scene::{pool, Camera, Light, Material, Scene, Shape, Surface, Tiles, Water, Wave};
use glam::{Vec2, Vec3};
use std::f32::consts::PI;
use std::ops::Range;
use toml::Spanned;

/// An error found after parsing: in the table at `span`.
pub(super) struct Invalid {
    pub(super) span: Range<usize>,
    pub(super) field: String,
    pub(super) message: String,
}

pub(super) type Built<T> = Result<T, Invalid>;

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

pub(super) fn build(spec: SceneSpec) -> Built<SceneFile> {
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
