//! `[[surface]]` tables: rectangles, planes, boxes, spheres, convex shapes
//! and prisms.

use super::{Built, Fields};
use crate::scene::file::spec::*;
use crate::scene::file::values::*;
use crate::scene::{Convex, Shape};
use glam::Vec3;
use toml::Spanned;

pub(super) fn build_shape(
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
    let closed = matches!(
        s.kind,
        ShapeKind::Box | ShapeKind::Sphere | ShapeKind::Convex | ShapeKind::Prism
    );
    if material.kind == MaterialKind::Dielectric && !closed {
        return Err(fields.invalid(format!(
            "material `{}` is a dielectric, which needs a closed surface (box, sphere, convex \
             or prism) to enclose its medium",
            s.material
        )));
    }
    let shape = match s.kind {
        ShapeKind::Rect => {
            reject_all_but(&fields, s, &["centre", "edge_u", "edge_v"])?;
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
            reject_all_but(&fields, s, &["point", "normal"])?;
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
            reject_all_but(&fields, s, &["min", "max"])?;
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
            reject_all_but(&fields, s, &["centre", "radius"])?;
            Shape::Sphere {
                centre: fields.require("centre", s.centre)?.0,
                radius: fields.require("radius", s.radius)?.0,
            }
        }
        ShapeKind::Convex | ShapeKind::Prism => Shape::Convex(build_convex(&fields, s)?),
    };
    Ok(shape)
}

/// A `convex` shape from its planes, or a `prism` from its triangle and sweep.
fn build_convex(fields: &Fields<'_>, s: &SurfaceSpec) -> Built<Convex> {
    let convex = if s.kind == ShapeKind::Convex {
        reject_all_but(fields, s, &["planes"])?;
        let planes: Vec<(Vec3, f32)> = fields
            .require_ref("planes", s.planes.as_ref())?
            .iter()
            .map(|Exactly([x, y, z, d])| (Vec3::new(x.0, y.0, z.0), d.0))
            .collect();
        Convex::new(&planes)
    } else {
        reject_all_but(fields, s, &["vertices", "axis"])?;
        let Exactly([a, b, c]) = *fields.require_ref("vertices", s.vertices.as_ref())?;
        let axis = fields.require("axis", s.axis)?.0;
        Convex::prism(a.0, b.0, c.0, axis)
    };
    convex.map_err(|e| fields.invalid(e))
}

/// Refuses every geometric field but `keep`.
fn reject_all_but(fields: &Fields<'_>, s: &SurfaceSpec, keep: &[&str]) -> Built<()> {
    let present = [
        ("centre", s.centre.is_some()),
        ("edge_u", s.edge_u.is_some()),
        ("edge_v", s.edge_v.is_some()),
        ("point", s.point.is_some()),
        ("normal", s.normal.is_some()),
        ("min", s.min.is_some()),
        ("max", s.max.is_some()),
        ("radius", s.radius.is_some()),
        ("planes", s.planes.is_some()),
        ("vertices", s.vertices.is_some()),
        ("axis", s.axis.is_some()),
    ];
    let others: Vec<(&str, bool)> = present
        .into_iter()
        .filter(|(name, _)| !keep.contains(name))
        .collect();
    fields.reject(&others)
}
