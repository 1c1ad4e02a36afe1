//! From the file's structure to a `Scene`: names resolved, kinds' fields
//! checked, shapes and lights built, every error kept with its table.

mod lights;
mod materials;
mod shapes;

use super::spec::*;
use super::values::*;
use super::SceneFile;
use crate::scene::{pool, Camera, Drop, Rain, Scene, Simulation, Surface, Water, Wave};
use glam::{Vec2, Vec3};
use lights::build_light;
use materials::build_material;
use shapes::build_shape;
use std::ops::Range;
use std::path::Path;
use toml::Spanned;

/// An error found after parsing: in the table at `span`.
pub(super) struct Invalid {
    pub(super) span: Range<usize>,
    pub(super) field: String,
    pub(super) message: String,
}

pub(super) type Built<T> = Result<T, Invalid>;

/// The most characters of a file's name that a message shows.
const SHOWN_PATH_CHARS: usize = 120;

/// Checks a table's kind-specific fields: those the kind needs are present,
/// and none belongs to another kind.
#[derive(Clone)]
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

    fn require_ref<'v, T>(&self, name: &str, value: Option<&'v T>) -> Built<&'v T> {
        value.ok_or_else(|| self.invalid(format!("a {} {} needs `{name}`", self.kind, self.what)))
    }

    /// The table's `file` field, for messages about the file it names, and
    /// the name as they show it (cut short past SHOWN_PATH_CHARS).
    fn file_field(&self, file: &str) -> (Fields<'_>, String) {
        let mut shown: String = file.chars().take(SHOWN_PATH_CHARS).collect();
        if shown.len() < file.len() {
            shown.push('…');
        }
        let field = Fields {
            field: format!("{}.file", self.field),
            ..self.clone()
        };
        (field, shown)
    }

    /// `present`: (name, given?) of every kind-specific field of the table;
    /// refuses the first given that is not in `keep`.
    fn reject_all_but(&self, present: &[(&str, bool)], keep: &[&str]) -> Built<()> {
        let others: Vec<(&str, bool)> = present
            .iter()
            .copied()
            .filter(|(name, _)| !keep.contains(name))
            .collect();
        self.reject(&others)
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

/// `base`: the folder the file's own paths (meshes) are relative to.
pub(super) fn build(spec: SceneSpec, base: &Path) -> Built<SceneFile> {
    let camera = build_camera(&spec.camera)?;
    let materials = spec
        .materials
        .iter()
        .map(|(name, m)| build_material(name, m))
        .collect::<Result<Vec<_>, _>>()?;
    let (surfaces, floor_extent) = build_surfaces(&spec, base)?;
    let lights = spec
        .light
        .iter()
        .enumerate()
        .map(|(i, l)| build_light(l, format!("light[{i}]"), base))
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
    let mut scene = Scene {
        camera,
        lights,
        materials,
        surfaces,
        water,
        ambient_irradiance: spec.ambient.map_or(0.0, |a| a.0),
        sky_radiance: spec.sky.map_or(Vec3::ZERO, |s| s.0),
    };
    scene.fit_sun_discs();
    Ok(SceneFile {
        scene,
        render: spec.render.clone(),
    })
}

/// The materials by name, in the order of the file, which is their index.
struct MaterialNames<'a> {
    spec: &'a SceneSpec,
    names: Vec<&'a String>,
}

impl MaterialNames<'_> {
    fn index(&self, name: &str, span: Range<usize>, field: String) -> Built<usize> {
        let names = &self.names;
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
                            .map(|s| format!("`{s}`"))
                            .collect::<Vec<_>>()
                            .join(", ")
                    )
                },
            })
    }

    fn spec(&self, index: usize) -> &MaterialSpec {
        self.spec.materials[self.names[index]].get_ref()
    }

    /// The floor and the walls are open rectangles: a dielectric needs a
    /// closed surface to enclose its medium.
    fn for_open_surface(&self, name: &str, span: Range<usize>, field: String) -> Built<usize> {
        let index = self.index(name, span.clone(), field.clone())?;
        if self.spec(index).kind == MaterialKind::Dielectric {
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
    }
}

/// The floor's extent and height, which the walls and the water take.
type FloorExtent = Option<(Vec2, Vec2, f32)>;

/// The floor, the walls and every [[surface]], with their materials' indices.
fn build_surfaces(spec: &SceneSpec, base: &Path) -> Built<(Vec<Surface>, FloorExtent)> {
    let materials = MaterialNames {
        spec,
        names: spec.materials.keys().collect(),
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
        let material =
            materials.for_open_surface(&f.material, floor.span(), "floor.material".into())?;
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
        let material =
            materials.for_open_surface(&w.material, walls.span(), "walls.material".into())?;
        surfaces.extend(
            pool::walls(min, max, z, w.height.0)
                .into_iter()
                .map(|shape| Surface { shape, material }),
        );
    }
    for (i, s) in spec.surface.iter().enumerate() {
        let field = format!("surface[{i}]");
        let material =
            materials.index(&s.get_ref().material, s.span(), format!("{field}.material"))?;
        let shape = build_shape(s, &field, materials.spec(material), base)?;
        surfaces.push(Surface { shape, material });
    }
    Ok((surfaces, floor_extent))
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
    let mut water = Water {
        min,
        max,
        rest_height: w.rest_height.0,
        ior: materials::build_ior(
            (w.ior.as_ref(), w.abbe, w.sellmeier.as_ref()),
            1.33,
            &|message| invalid(message),
        )?,
        waves: w
            .waves
            .iter()
            .map(|wave| Wave {
                amplitude: wave.amplitude.0,
                k: wave.k.0,
                phase: wave.phase.map_or(0.0, |p| p.0),
            })
            .collect(),
        simulation: None,
    };
    water.simulation = w
        .simulation
        .as_ref()
        .map(|sim| build_simulation(sim, &water, &invalid))
        .transpose()?;
    Ok(water)
}

/// Drops a second the rain may bring (each is a pass over the grid).
const MAX_RAIN_RATE: f32 = 1000.0;

/// `[water.simulation]`, its step checked against the CFL limit and its
/// drops against the water's extent.
fn build_simulation(
    sim: &SimulationSpec,
    water: &Water,
    invalid: &dyn Fn(String) -> Invalid,
) -> Built<Simulation> {
    let simulation = Simulation {
        resolution: sim.resolution.map_or(256, |r| r.0),
        damping: sim.damping.map_or(0.0, |d| d.0),
        speed: sim.speed.map(|s| s.0),
        step: sim.step.map(|s| s.0),
        drops: sim
            .drops
            .iter()
            .map(|d| Drop {
                centre: d.centre.0,
                time: d.time.map_or(0.0, |t| t.0),
                amplitude: d.amplitude.0,
                radius: d.radius.0,
            })
            .collect(),
        rain: sim.rain.as_ref().map(|r| Rain {
            rate: r.rate.0,
            amplitude: r.amplitude.0,
            radius: r.radius.0,
            seed: r.seed.unwrap_or(1),
        }),
    };
    let refuse = |message: String| invalid(format!("water.simulation: {message}"));
    if water.rest_height <= 0.0 && simulation.speed.is_none() {
        return Err(refuse(
            "the shallow-water speed needs a rest_height above the floor (z = 0); give \
             `speed` (m/s) otherwise"
                .into(),
        ));
    }
    simulation.stable_step(water).map_err(refuse)?;
    if let Some(rain) = simulation.rain.filter(|r| r.rate > MAX_RAIN_RATE) {
        return Err(refuse(format!(
            "rain at {} drops/s is more than {MAX_RAIN_RATE}; give a lower rate",
            rain.rate
        )));
    }
    let (min, max) = (water.min, water.max);
    if let Some(d) = simulation
        .drops
        .iter()
        .find(|d| d.centre.cmplt(min).any() || d.centre.cmpgt(max).any())
    {
        return Err(refuse(format!(
            "a drop at {} falls outside the water ({min} to {max})",
            d.centre
        )));
    }
    Ok(simulation)
}
