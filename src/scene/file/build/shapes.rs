//! `[[surface]]` tables: rectangles, planes, boxes, spheres, convex shapes,
//! prisms and meshes.

use super::{Built, Fields};
use crate::scene::file::spec::*;
use crate::scene::file::values::*;
use crate::scene::mesh::{self, Mesh, Shading};
use crate::scene::{Convex, Shape};
use glam::{Affine3A, EulerRot, Mat4, Quat, Vec3, Vec4};
use std::path::Path;
use toml::Spanned;

pub(super) fn build_shape(
    surface: &Spanned<SurfaceSpec>,
    field: &str,
    material: &MaterialSpec,
    base: &Path,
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
        ShapeKind::Box | ShapeKind::Sphere | ShapeKind::Convex | ShapeKind::Prism | ShapeKind::Mesh
    );
    if material.kind == MaterialKind::Dielectric && !closed {
        return Err(fields.invalid(format!(
            "material `{}` is a dielectric, which needs a closed surface (box, sphere, convex, \
             prism or mesh) to enclose its medium",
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
        ShapeKind::Mesh => {
            let mesh = build_mesh(&fields, s, base)?;
            if material.kind == MaterialKind::Dielectric && !mesh.closed {
                tracing::warn!(
                    "{field}: the mesh {} is not closed (an edge without its twin, or faces \
                     wound both ways), so its dielectric has no inside everywhere; it is \
                     rendered as it is",
                    mesh.name
                );
            }
            Shape::Mesh(std::sync::Arc::new(mesh))
        }
    };
    Ok(shape)
}

/// A `mesh`: its file read, placed by its transform, checked, its BVH built.
fn build_mesh(fields: &Fields<'_>, s: &SurfaceSpec, base: &Path) -> Built<Mesh> {
    reject_all_but(
        fields,
        s,
        &["file", "smooth", "scale", "rotate", "translate", "matrix"],
    )?;
    let file = fields.require_ref("file", s.file.as_ref())?;
    let (file_field, shown) = fields.file_field(file);
    let transform = mesh_transform(fields, s)?;
    let shading = if s.smooth.unwrap_or(true) {
        Shading::Smooth
    } else {
        Shading::Flat
    };
    let path = base.join(file);
    let raw = mesh::load::read(&path).map_err(|e| file_field.invalid(format!("{shown}: {e}")))?;
    Mesh::new(&shown, raw, transform, shading)
        .map_err(|e| file_field.invalid(format!("{shown}: {e}")))
}

/// scale, then rotate, then translate; or the matrix alone.
fn mesh_transform(fields: &Fields<'_>, s: &SurfaceSpec) -> Built<Affine3A> {
    if let Some(Exactly(rows)) = &s.matrix {
        if s.scale.is_some() || s.rotate.is_some() || s.translate.is_some() {
            return Err(fields
                .invalid("give either `matrix` or `scale`/`rotate`/`translate`, not both".into()));
        }
        let row = |i: usize| {
            let Exactly(r) = rows[i];
            Vec4::new(r[0].0, r[1].0, r[2].0, r[3].0)
        };
        if row(3) != Vec4::W {
            return Err(fields.invalid(format!(
                "the matrix's last row is {}; a placement's is [0, 0, 0, 1]",
                row(3)
            )));
        }
        let m = Mat4::from_cols(row(0), row(1), row(2), row(3)).transpose();
        return Ok(Affine3A::from_mat4(m));
    }
    let scale = match s.scale {
        None => Vec3::ONE,
        Some(Scale::Uniform(k)) => Vec3::splat(k.0),
        Some(Scale::Axes(v)) => v.0,
    };
    let rotation = match s.rotate {
        None => Quat::IDENTITY,
        Some(Rotate::Euler(V3(v))) => {
            let r = v * (std::f32::consts::PI / 180.0);
            Quat::from_euler(EulerRot::ZYX, r.z, r.y, r.x)
        }
        Some(Rotate::AxisAngle { axis, degrees }) => {
            let Some(axis) = axis.0.try_normalize() else {
                return Err(fields.invalid("`rotate`'s axis is zero".into()));
            };
            Quat::from_axis_angle(axis, degrees.0.to_radians())
        }
    };
    let translate = s.translate.map_or(Vec3::ZERO, |t| t.0);
    Ok(Affine3A::from_scale_rotation_translation(
        scale, rotation, translate,
    ))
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
        ("file", s.file.is_some()),
        ("smooth", s.smooth.is_some()),
        ("scale", s.scale.is_some()),
        ("rotate", s.rotate.is_some()),
        ("translate", s.translate.is_some()),
        ("matrix", s.matrix.is_some()),
    ];
    fields.reject_all_but(&present, keep)
}
