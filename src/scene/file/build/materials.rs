//! `[materials]`: diffuse (optionally tiled), mirror and dielectric.

use super::{Built, Fields};
use crate::scene::file::spec::*;
use crate::scene::file::values::*;
use crate::scene::{Material, Tiles};
use glam::Vec3;
use toml::Spanned;

pub(super) fn build_material(name: &str, material: &Spanned<MaterialSpec>) -> Built<Material> {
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
