//! `[materials]`: diffuse (optionally tiled), mirror and dielectric.

use super::{Built, Fields, Invalid};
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
                ("abbe", m.abbe.is_some()),
                ("sellmeier", m.sellmeier.is_some()),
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
                ("abbe", m.abbe.is_some()),
                ("sellmeier", m.sellmeier.is_some()),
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
                ior: build_ior(
                    (m.ior.as_ref(), m.abbe, m.sellmeier.as_ref()),
                    1.5,
                    &|message| fields.invalid(message),
                )?,
            })
        }
    }
}

/// An index from `ior` (a number or a name), `abbe` (with a numeric `ior`:
/// n_d) or `sellmeier` (instead of `ior`); `default` without any.
pub(super) fn build_ior(
    (ior, abbe, sellmeier): (Option<&Ior>, Option<Abbe>, Option<&SellmeierSpec>),
    default: f32,
    invalid: &dyn Fn(String) -> Invalid,
) -> Built<crate::spectrum::Ior> {
    use crate::spectrum::Ior as Index;
    let index = match (ior, abbe, sellmeier) {
        (None, None, None) => Ok(Index::Constant(default)),
        (Some(Ior::Number(n)), None, None) => Ok(Index::Constant(n.0)),
        (Some(Ior::Named(name)), None, None) => Index::named(name),
        (Some(Ior::Number(n)), Some(v), None) => Index::from_abbe(n.0, v.0),
        (None, None, Some(s)) => {
            let values = |v: &[Finite]| v.iter().map(|x| x.0).collect::<Vec<_>>();
            Index::sellmeier(&values(&s.b), &values(&s.c))
        }
        (Some(Ior::Named(_)), Some(_), _) => {
            return Err(invalid(
                "`abbe` goes with a numeric `ior` (n_d), not a named material".into(),
            ))
        }
        (None, Some(_), _) => {
            return Err(invalid(
                "`abbe` needs `ior` (n_d), e.g. ior = 1.5, abbe = 40".into(),
            ))
        }
        (_, _, Some(_)) => {
            return Err(invalid(
                "give `sellmeier` alone, or `ior` (with `abbe`), not both".into(),
            ))
        }
    };
    index.map_err(|e| invalid(e.to_string()))
}
