//! `[[light]]` tables: point, rectangle, sun and sky lights in physical units.

use super::{Built, Fields};
use crate::scene::file::spec::*;
use crate::scene::file::values::*;
use crate::scene::{Light, SkyMap};
use glam::Vec3;
use std::f32::consts::PI;
use std::path::Path;
use std::sync::Arc;
use toml::Spanned;

/// `base`: the folder the light's `file` is relative to.
pub(super) fn build_light(light: &Spanned<LightSpec>, field: String, base: &Path) -> Built<Light> {
    let l = light.get_ref();
    let fields = Fields {
        span: light.span(),
        field,
        kind: l.kind.name(),
        what: "light",
    };
    let color = l.color.map_or(Vec3::ONE, |c| c.0);
    reject_all_but(&fields, l, kind_fields(l.kind))?;
    let light = match l.kind {
        LightKind::Sun => build_sun(l, &fields, color)?,
        LightKind::Sky => build_sky(l, &fields, color, base)?,
        LightKind::Point => {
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
            let centre = fields.require("centre", l.centre)?.0;
            let (edge_u, edge_v) = rect_edges(l, &fields)?;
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

/// The fields of a light's kind besides `kind` and `color`.
fn kind_fields(kind: LightKind) -> &'static [&'static str] {
    match kind {
        LightKind::Point => &["position", "intensity", "power"],
        LightKind::Rect => &[
            "centre", "normal", "edge_u", "edge_v", "size", "radiance", "power",
        ],
        LightKind::Sun => &[
            "direction",
            "elevation",
            "azimuth",
            "angular_diameter",
            "irradiance",
            "illuminance",
            "temperature",
        ],
        LightKind::Sky => &["radiance", "file", "rotation", "scale"],
    }
}

/// Refuses every field but `keep` (and `kind`, `color`), naming the first
/// given in the order below.
fn reject_all_but(fields: &Fields<'_>, l: &LightSpec, keep: &[&str]) -> Built<()> {
    let present = [
        ("direction", l.direction.is_some()),
        ("elevation", l.elevation.is_some()),
        ("azimuth", l.azimuth.is_some()),
        ("angular_diameter", l.angular_diameter.is_some()),
        ("irradiance", l.irradiance.is_some()),
        ("illuminance", l.illuminance.is_some()),
        ("temperature", l.temperature.is_some()),
        ("position", l.position.is_some()),
        ("intensity", l.intensity.is_some()),
        ("centre", l.centre.is_some()),
        ("normal", l.normal.is_some()),
        ("edge_u", l.edge_u.is_some()),
        ("edge_v", l.edge_v.is_some()),
        ("size", l.size.is_some()),
        ("radiance", l.radiance.is_some()),
        ("power", l.power.is_some()),
        ("file", l.file.is_some()),
        ("rotation", l.rotation.is_some()),
        ("scale", l.scale.is_some()),
    ];
    fields.reject_all_but(&present, keep)
}

/// The sun's widest disc, degrees: beyond it the light is not a sun.
const MAX_SUN_DEGREES: f32 = 20.0;
/// Colour temperatures a sun may take, K, and the sun's own.
const MIN_KELVIN: f32 = 1000.0;
const MAX_KELVIN: f32 = 40000.0;
const SUN_KELVIN: f32 = 5778.0;

/// A sun: its direction (a vector toward it, or elevation and azimuth:
/// degrees above the horizon, and counter-clockwise from +x), its angular
/// diameter (default the sun's 0.53°; 0: a directional light), its
/// irradiance (W/m² over the renderer's 380–780 nm, or lux converted by a
/// black body's efficacy) and its colour (or a black body's temperature).
/// The disc its photons leave is fitted to the scene later.
fn build_sun(l: &LightSpec, fields: &Fields<'_>, color: Vec3) -> Built<Light> {
    let direction = match (l.direction, l.elevation, l.azimuth) {
        (Some(d), None, None) => d.0.try_normalize().ok_or_else(|| {
            fields.invalid("`direction` is zero; give the direction toward the sun".into())
        })?,
        (None, Some(e), Some(a)) => {
            let (e, a) = (e.0.to_radians(), a.0.to_radians());
            Vec3::new(e.cos() * a.cos(), e.cos() * a.sin(), e.sin())
        }
        _ => return Err(fields.invalid(
            "give the sun as `direction` (toward it), or as `elevation` and `azimuth` (degrees)"
                .into(),
        )),
    };
    if direction.z <= 0.0 {
        return Err(fields.invalid(format!(
            "the sun is at or below the horizon (elevation {:.1}°); z is up: give it an elevation above 0",
            direction.z.clamp(-1.0, 1.0).asin().to_degrees()
        )));
    }
    let degrees = l.angular_diameter.map_or(0.53, |d| d.0);
    if !(0.0..=MAX_SUN_DEGREES).contains(&degrees) {
        return Err(fields.invalid(format!(
            "angular_diameter {degrees}° is out of range; use 0 (a directional light) to \
             {MAX_SUN_DEGREES}°, e.g. the sun's 0.53"
        )));
    }
    // A black body's colour, and the lumens a watt of it makes (the sun's
    // 5778 K when only a colour is given).
    let (color, kelvin) = match (l.temperature, l.color) {
        (Some(_), Some(_)) => {
            return Err(fields.invalid("give `color` or `temperature`, not both".into()))
        }
        (Some(t), None) => {
            if !(MIN_KELVIN..=MAX_KELVIN).contains(&t.0) {
                return Err(fields.invalid(format!(
                    "temperature {} K is out of range; use {MIN_KELVIN} to {MAX_KELVIN} K, e.g. \
                     the sun's 5778",
                    t.0
                )));
            }
            (crate::spectrum::blackbody_rgb(t.0), t.0)
        }
        (None, _) => (color, SUN_KELVIN),
    };
    let irradiance = match (l.irradiance, l.illuminance) {
        (Some(e), None) => e.0,
        (None, Some(lux)) => lux.0 / crate::spectrum::luminous_efficacy(kelvin),
        _ => {
            return Err(fields
                .invalid("give exactly one of `irradiance` (W/m²) and `illuminance` (lux)".into()))
        }
    };
    Ok(Light::Sun {
        direction,
        angular_diameter: degrees.to_radians(),
        irradiance,
        color,
        disc_centre: Vec3::ZERO,
        disc_radius: 1.0,
    })
}

/// A sky: a constant `radiance` above the horizon, or an equirectangular
/// OpenEXR map `file` (relative to the scene file) over the whole sphere,
/// turned `rotation` degrees about +z and its texels times `scale`. The
/// ball its photons aim at is fitted to the scene later.
fn build_sky(l: &LightSpec, fields: &Fields<'_>, color: Vec3, base: &Path) -> Built<Light> {
    let (radiance, map, rotation) = match (&l.file, l.radiance) {
        (None, Some(radiance)) => {
            if l.rotation.is_some() || l.scale.is_some() {
                return Err(fields.invalid(
                    "`rotation` and `scale` are a sky map's; give the map as `file`, or drop them"
                        .into(),
                ));
            }
            (radiance.0, None, 0.0)
        }
        (Some(file), None) => {
            let (file_field, shown) = fields.file_field(file);
            let map = SkyMap::load(&base.join(file))
                .map_err(|e| file_field.invalid(format!("{shown}: {e}")))?;
            let rotation = l.rotation.map_or(0.0, |r| r.0.to_radians());
            (l.scale.map_or(1.0, |s| s.0), Some(Arc::new(map)), rotation)
        }
        _ => {
            return Err(fields.invalid(
                "give the sky as a constant `radiance` (W/(m²·sr)) or as a map `file` (an \
                 equirectangular .exr), one of the two"
                    .into(),
            ))
        }
    };
    Ok(Light::Sky {
        radiance,
        color,
        map,
        rotation,
        ball_centre: Vec3::ZERO,
        ball_radius: 1.0,
    })
}

/// A rectangle light's edges, given as `edge_u` and `edge_v` (with an
/// optional `normal` picking the side it emits on) or as `normal` and `size`.
fn rect_edges(l: &LightSpec, fields: &Fields<'_>) -> Built<(Vec3, Vec3)> {
    let edges = match (l.edge_u, l.edge_v, l.size) {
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
                        return Err(
                            fields.invalid("`normal` must be perpendicular to both edges".into())
                        );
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
        (None, None, Some(Exactly([w, h]))) => {
            let n = fields.require("normal", l.normal)?.0.normalize_or_zero();
            if n == Vec3::ZERO {
                return Err(fields.invalid("`normal` is zero".into()));
            }
            let helper = if n.x.abs() < 0.9 { Vec3::X } else { Vec3::Y };
            let t = n.cross(helper).normalize();
            (t * w.0, n.cross(t) * h.0)
        }
        _ => {
            return Err(fields.invalid(
                "give the rectangle as `edge_u` and `edge_v`, or as `normal` and `size`".into(),
            ))
        }
    };
    Ok(edges)
}
