//! Triangle meshes: the BVH against every triangle, the icosphere's caustic
//! against the analytic sphere's, a closed glass that leaks no light, the
//! GPU photon map against the CPU reference, scene-file placement, the
//! shipped assets, and every bad mesh file refused.

mod common;

use caustics::reference::{trace_photon_map_through, SceneTracer};
use caustics::scene::layout::GpuScene;
use caustics::scene::mesh::{self, make, Mesh, MeshLayout, RawMesh, Shading};
use caustics::scene::{Camera, Light, Material, Scene, Shape, Surface};
use caustics::{Emission, Output, Renderer, Settings};
use common::{scene_file, scratch_dir, small_settings, validated};
use glam::{Affine3A, Vec3};
use std::sync::Arc;

fn placed(raw: RawMesh, transform: Affine3A, shading: Shading) -> Arc<Mesh> {
    Arc::new(Mesh::new("test", raw, transform, shading).unwrap())
}

/// A scene of the given surfaces under one point light, a camera looking
/// down.
fn scene_of(surfaces: Vec<Surface>, materials: Vec<Material>, light: Vec3) -> Scene {
    Scene {
        camera: Camera::Orthographic {
            origin: Vec3::new(0.0, 0.0, 3.0),
            direction: -Vec3::Z,
            up: Vec3::Y,
            width: 2.0,
            height: 2.0,
        },
        lights: vec![Light::Point {
            position: light,
            intensity: 1.0,
            color: Vec3::ONE,
        }],
        materials,
        surfaces,
        water: None,
        ambient_irradiance: 0.0,
        sky_radiance: Vec3::ZERO,
    }
}

fn glass() -> Material {
    Material::Dielectric { ior: 1.5.into() }
}

fn diffuse() -> Material {
    Material::Diffuse {
        albedo: Vec3::splat(0.8),
        tiles: None,
    }
}

/// xorshift: the tests' own random numbers.
struct Random(u32);

impl Random {
    fn next(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 17;
        self.0 ^= self.0 << 5;
        self.0 as f32 / u32::MAX as f32
    }

    fn in_box(&mut self, lo: Vec3, hi: Vec3) -> Vec3 {
        lo + (hi - lo) * Vec3::new(self.next(), self.next(), self.next())
    }
}

/// 10⁵ rays at each mesh (from around it, half of them aimed at points
/// inside its bounds): the BVH finds the nearest triangle every triangle
/// test finds, at the same t.
#[test]
fn the_bvh_finds_what_every_triangle_finds() {
    let meshes = [
        ("icosphere", make::icosphere(4)),
        ("wine glass", make::wine_glass(32)),
        ("ring", make::ring(32)),
        ("gem", make::gem(16)),
    ];
    for (name, raw) in meshes {
        let mesh = placed(raw, Affine3A::IDENTITY, Shading::Smooth);
        let count = mesh.triangles.len() as u32;
        let (lo, hi) = mesh.bounds();
        let scene = scene_of(
            vec![Surface {
                shape: Shape::Mesh(mesh.clone()),
                material: 0,
            }],
            vec![glass()],
            Vec3::Z,
        );
        let gpu = GpuScene::new(&scene, 0.0, 1.0, 1).unwrap();
        let texels = mesh::pack(scene.meshes());
        let tracer = SceneTracer::new(&gpu).with_assets(&texels);
        let prim = gpu.primitives()[0];
        let first = MeshLayout::of(scene.meshes()).first_triangles[0];
        let (centre, size) = (0.5 * (lo + hi), (hi - lo).max_element());
        let mut random = Random(7);
        let (mut hits, mut different) = (0, 0);
        for i in 0..100_000 {
            let o = random.in_box(centre - Vec3::splat(size), centre + Vec3::splat(size));
            let d = if i % 2 == 0 {
                (random.in_box(lo, hi) - o).normalize()
            } else {
                (random.in_box(-Vec3::ONE, Vec3::ONE)).normalize()
            };
            let bvh = tracer.intersect_mesh(&prim, o, d, 1e30, false);
            let all = tracer.intersect_triangles(first..first + count, o, d, 1e30);
            match (bvh, all) {
                (None, None) => {}
                (Some((tb, ib, _)), Some((ta, ia, _))) => {
                    hits += 1;
                    assert!(
                        (tb - ta).abs() <= 1e-5,
                        "{name}: ray {i}: BVH t {tb} (triangle {ib}), every triangle {ta} ({ia})"
                    );
                    different += (ib != ia) as u32;
                }
                (b, a) => panic!("{name}: ray {i} from {o} along {d}: BVH {b:?}, all {a:?}"),
            }
        }
        // Only ties (an edge or a vertex two triangles share) may differ.
        assert!(
            different < 10,
            "{name}: {different} hits on another triangle"
        );
        assert!(hits > 20_000, "{name}: only {hits} rays hit");
        eprintln!("{name}: {count} triangles, {hits} of 10^5 rays hit");
    }
}

/// A glass sphere over a floor, either the analytic shape or an icosphere
/// of 81 920 triangles with smooth normals in its place.
fn sphere_scene(as_mesh: bool) -> Scene {
    // Off the pixels' symmetry: the shadow's edge (where the inscribed
    // facets' shadow is 10 µm smaller than the sphere's) would otherwise
    // pass through a dozen pixel centres at once.
    let (centre, radius) = (Vec3::new(0.0123, -0.0217, 0.5), 0.3);
    let shape = if as_mesh {
        Shape::Mesh(placed(
            make::icosphere(6),
            Affine3A::from_scale_rotation_translation(
                Vec3::splat(radius),
                glam::Quat::IDENTITY,
                centre,
            ),
            Shading::Smooth,
        ))
    } else {
        Shape::Sphere { centre, radius }
    };
    scene_of(
        vec![
            Surface {
                shape: caustics::scene::pool::floor(-glam::Vec2::ONE, glam::Vec2::ONE, 0.0),
                material: 1,
            },
            Surface { shape, material: 0 },
        ],
        vec![glass(), diffuse()],
        Vec3::new(0.0, 0.0, 1.6),
    )
}

fn irradiance(scene: &Scene, passes: u32) -> Vec<[f32; 4]> {
    let settings = Settings {
        photon_map_side: 384,
        size: caustics::render::ImageSize {
            width: 128,
            height: 128,
        },
        output: Output::Irradiance,
        // The same photons through either sphere (uniform emission: aimed
        // emission's cells would differ with the bounds), gathered with the
        // same radii (probabilistic PPM): the two images differ by the
        // geometry, not by their noise.
        emit: Emission::Uniform,
        estimator: caustics::render::Estimator::Pppm,
        splat: caustics::Splat::Off,
        seed: 3,
        ..Settings::default()
    };
    validated(|ctx| {
        let mut renderer = Renderer::new(ctx, scene, &settings).unwrap();
        let frame = renderer.render_passes(caustics::Budget::passes(passes), |_| true);
        frame.unwrap().radiance
    })
}

/// The icosphere casts the analytic sphere's caustic: each 8×8 block of the
/// floor's irradiance (the focus under the sphere included) within 2 % of
/// its value, or of the floor's mean for the blocks darker than it (the
/// sphere's shadow holds a photon or two a pixel: one photon more or less
/// is a large part of nothing).
#[test]
fn an_icosphere_casts_the_spheres_caustic() {
    let passes = 6;
    let sphere = irradiance(&sphere_scene(false), passes);
    let mesh = irradiance(&sphere_scene(true), passes);
    let block_mean = |image: &[[f32; 4]], bx: usize, by: usize| {
        let mut sum = 0.0f64;
        for y in by * 8..by * 8 + 8 {
            for x in bx * 8..bx * 8 + 8 {
                sum += image[y * 128 + x][1] as f64;
            }
        }
        sum / 64.0
    };
    let floor_mean = sphere.iter().map(|p| p[1] as f64).sum::<f64>() / sphere.len() as f64;
    let mut worst = (0.0f64, 0, 0);
    for by in 0..16 {
        let mut row = String::new();
        for bx in 0..16 {
            let (s, m) = (block_mean(&sphere, bx, by), block_mean(&mesh, bx, by));
            let error = (m - s).abs() / s.max(floor_mean);
            row.push_str(&format!("{:6.3}/{:+5.1} ", s, 100.0 * error));
            if error > worst.0 {
                worst = (error, bx, by);
            }
        }
        eprintln!("{row}");
    }
    eprintln!(
        "worst 8x8 block: {:.3} % at ({}, {})",
        worst.0 * 100.0,
        worst.1,
        worst.2
    );
    assert!(worst.0 <= 0.02, "worst block {:.3} % off", worst.0 * 100.0);
}

/// A light inside a closed glass (flat icosahedral facets, a ray through
/// every edge and vertex included: the light at the centre sees them
/// exactly), inside a diffuse room: every photon crosses the glass before
/// it lands, so none lands as direct light (a leak through a seam would),
/// none escapes, and all but the exhausted land.
#[test]
fn a_closed_glass_leaks_no_light() {
    for light in [Vec3::new(0.0, 0.0, 0.5), Vec3::new(0.031, -0.047, 0.52)] {
        let glass_mesh = placed(
            make::icosphere(2),
            Affine3A::from_scale_rotation_translation(
                Vec3::splat(0.2),
                glam::Quat::IDENTITY,
                Vec3::new(0.0, 0.0, 0.5),
            ),
            Shading::Flat,
        );
        let scene = scene_of(
            vec![
                Surface {
                    shape: Shape::Mesh(glass_mesh),
                    material: 0,
                },
                Surface {
                    shape: Shape::Box {
                        min: Vec3::new(-1.0, -1.0, -0.5),
                        max: Vec3::new(1.0, 1.0, 1.5),
                    },
                    material: 1,
                },
            ],
            vec![glass(), diffuse()],
            light,
        );
        let settings = Settings {
            photon_map_side: 256,
            emit: Emission::Uniform,
            ..small_settings()
        };
        let map = validated(|ctx| {
            let mut renderer = Renderer::new(ctx, &scene, &settings).unwrap();
            renderer.render().unwrap();
            renderer.photon_map().unwrap()
        });
        let fates = |flags: u32| map.iter().filter(|p| p.flags == flags).count();
        let (stored, escaped, direct, exhausted) = (fates(0), fates(1), fates(2), fates(3));
        eprintln!("light {light}: stored {stored}, escaped {escaped}, direct {direct}, exhausted {exhausted}");
        assert_eq!(
            direct, 0,
            "photons reached the room without crossing the glass"
        );
        assert_eq!(escaped, 0);
        assert!(
            exhausted as f64 <= 0.001 * map.len() as f64,
            "{exhausted} of {} photons ran out of bounces",
            map.len()
        );
        let power: f64 = map.iter().map(|p| p.power[1] as f64).sum();
        let emitted = scene.emitted_power().y as f64;
        assert!(
            (power - emitted).abs() <= 0.001 * emitted,
            "stored power {power} of {emitted} emitted"
        );
    }
}

/// On mesh scenes the GPU's photons are the CPU reference's (same BVH,
/// same watertight test, same random numbers).
#[test]
fn gpu_photon_map_matches_the_cpu_reference_on_meshes() {
    for (name, scene, emit) in [
        ("wine glass", scene_file("wine-glass.toml"), Emission::Aimed),
        ("ring", scene_file("ring.toml"), Emission::Aimed),
        ("gem", scene_file("gem.toml"), Emission::Aimed),
    ] {
        let settings = Settings {
            photon_map_side: 128,
            seed: 5,
            emit,
            ..small_settings()
        };
        let (gpu, gpu_scene, params, cells) = common::gpu_photon_pass(&scene, &settings);
        let texels = mesh::pack(scene.meshes());
        let tracer = SceneTracer::new(&gpu_scene).with_assets(&texels);
        let cpu = trace_photon_map_through(&tracer, &gpu_scene, &params, &cells);
        let close = common::agreeing_photons(&gpu, &cpu);
        let stored = cpu.iter().filter(|p| p.is_stored()).count();
        eprintln!("{name}: {close} of {} agree, {stored} stored", gpu.len());
        assert!(stored >= 100, "{name}: {stored} stored");
        // Several curved interfaces amplify the device's rounding, as on the
        // analytic glass (tests/reference.rs).
        assert!(
            close as f64 >= 0.98 * gpu.len() as f64,
            "{name}: {close} of {} photons agree",
            gpu.len()
        );
    }
}

/// The shipped assets are `cargo run --example meshes`'s output.
#[test]
fn the_shipped_meshes_are_the_generators_output() {
    let folder = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/meshes");
    for (name, raw) in make::assets() {
        let mut bytes = Vec::new();
        make::write_ply(&raw, &mut bytes).unwrap();
        let shipped = std::fs::read(folder.join(name)).unwrap();
        assert!(
            shipped == bytes,
            "scenes/meshes/{name} differs from its generator: run `cargo run --release --example meshes`"
        );
    }
}

const SCENE_HEAD: &str = r#"
[camera]
kind = "pinhole"
origin = [0, -2, 2]
target = [0, 0, 0]

[[light]]
kind = "point"
position = [0, 0, 2]
intensity = 1.0

[materials.glass]
kind = "dielectric"
ior = 1.5
"#;

fn mesh_scene(dir: &std::path::Path, fields: &str) -> std::path::PathBuf {
    let path = dir.join("scene.toml");
    std::fs::write(
        &path,
        format!("{SCENE_HEAD}\n[[surface]]\nkind = \"mesh\"\nmaterial = \"glass\"\n{fields}\n"),
    )
    .unwrap();
    path
}

fn write_mesh(dir: &std::path::Path, name: &str, raw: &RawMesh) {
    let mut bytes = Vec::new();
    if name.ends_with(".ply") {
        make::write_ply(raw, &mut bytes).unwrap();
    } else {
        make::write_obj(raw, &mut bytes).unwrap();
    }
    std::fs::write(dir.join(name), bytes).unwrap();
}

/// OBJ and PLY read the same mesh, placed relative to the scene file, by
/// scale, rotate and translate or by a matrix.
#[test]
fn meshes_are_read_and_placed() {
    let dir = scratch_dir("mesh-place");
    let raw = make::icosphere(2);
    write_mesh(&dir, "ico.ply", &raw);
    write_mesh(&dir, "ico.obj", &raw);
    let bounds = |fields: &str| {
        let scene = caustics::scene::file::load(&mesh_scene(&dir, fields))
            .unwrap_or_else(|e| panic!("{e}"))
            .scene;
        let (lo, hi) = scene.surfaces[0].shape.bounds().unwrap();
        (lo, hi)
    };
    let close = |(lo, hi): (Vec3, Vec3), (elo, ehi): (Vec3, Vec3)| {
        assert!(
            lo.abs_diff_eq(elo, 1e-5) && hi.abs_diff_eq(ehi, 1e-5),
            "bounds {lo} {hi}, expected {elo} {ehi}"
        );
    };
    let unit = (Vec3::splat(-1.0), Vec3::splat(1.0));
    close(bounds("file = \"ico.ply\""), unit);
    close(bounds("file = \"ico.obj\""), unit);
    close(
        bounds("file = \"ico.ply\"\nscale = [2, 1, 0.5]\ntranslate = [0, 0, 3]"),
        (Vec3::new(-2.0, -1.0, 2.5), Vec3::new(2.0, 1.0, 3.5)),
    );
    // Stretched along x, then turned 90° about z: along y.
    let turned = (Vec3::new(-1.0, -2.0, -1.0), Vec3::new(1.0, 2.0, 1.0));
    close(
        bounds("file = \"ico.ply\"\nscale = [2, 1, 1]\nrotate = [0, 0, 90]"),
        turned,
    );
    close(
        bounds(
            "file = \"ico.ply\"\nscale = [2, 1, 1]\nrotate = { axis = [0, 0, 1], degrees = 90 }",
        ),
        turned,
    );
    close(
        bounds("file = \"ico.ply\"\nmatrix = [[0, -1, 0, 0], [2, 0, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]"),
        turned,
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every bad mesh file or placement is one line naming the file and the
/// line or element, exit 2, no image.
#[test]
fn bad_meshes_are_refused_in_one_line() {
    let dir = scratch_dir("mesh-bad");
    let ico = make::icosphere(1);
    write_mesh(&dir, "good.ply", &ico);
    std::fs::write(
        dir.join("holes.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n",
    )
    .unwrap();
    std::fs::write(
        dir.join("nan.obj"),
        "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    std::fs::write(dir.join("flat.obj"), "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n").unwrap();
    std::fs::write(
        dir.join("words.obj"),
        "v 0 0 0\nv 1 0 zero\nv 0 1 0\nf 1 2 3\n",
    )
    .unwrap();
    std::fs::write(dir.join("empty.obj"), "# nothing\n").unwrap();
    std::fs::write(dir.join("model.stl"), "solid x\n").unwrap();
    let mut ply = Vec::new();
    make::write_ply(&ico, &mut ply).unwrap();
    std::fs::write(dir.join("cut.ply"), &ply[..ply.len() - 100]).unwrap();
    std::fs::write(
        dir.join("two.ply"),
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n\
         element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n",
    )
    .unwrap();
    std::fs::create_dir_all(dir.join("folder.obj")).unwrap();
    let out = dir.join("out.png");
    let cases: &[(&str, &[&str])] = &[
        ("file = \"missing.obj\"", &["missing.obj", "cannot"]),
        ("file = \"holes.obj\"", &["holes.obj", "line 4"]),
        ("file = \"nan.obj\"", &["nan.obj", "vertex 1", "not finite"]),
        ("file = \"flat.obj\"", &["flat.obj", "triangle 0 has zero area"]),
        ("file = \"words.obj\"", &["words.obj", "line 2"]),
        ("file = \"empty.obj\"", &["empty.obj", "no faces"]),
        ("file = \"model.stl\"", &["model.stl", ".obj or a .ply"]),
        ("file = \"cut.ply\"", &["cut.ply", "truncated"]),
        ("file = \"two.ply\"", &["two.ply", "face 0 has 2 vertices"]),
        ("file = \"folder.obj\"", &["folder.obj", "folder"]),
        ("file = \"good.ply\"\nscale = 0", &["scale"]),
        ("file = \"good.ply\"\nscale = [1, 0, 1]", &["singular"]),
        (
            "file = \"good.ply\"\nmatrix = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 1, 1]]",
            &["last row"],
        ),
        (
            "file = \"good.ply\"\nscale = 2\nmatrix = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]",
            &["either `matrix`"],
        ),
        ("file = \"good.ply\"\nrotate = { axis = [0, 0, 0], degrees = 3 }", &["axis is zero"]),
        ("file = \"good.ply\"\nradius = 2", &["`radius` is not a field of a mesh"]),
        ("smooth = true", &["needs `file`"]),
    ];
    for (fields, words) in cases {
        let scene = mesh_scene(&dir, fields);
        common::assert_refused_in_one_line(
            &[
                "render",
                "--scene",
                scene.to_str().unwrap(),
                "--passes",
                "1",
                "--quiet",
                "--out",
                out.to_str().unwrap(),
            ],
            words,
            &out,
        );
    }
    // A sphere's table refuses a mesh's fields.
    let text = format!(
        "{SCENE_HEAD}\n[[surface]]\nkind = \"sphere\"\nmaterial = \"glass\"\ncentre = [0, 0, 0]\nradius = 1\nfile = \"good.ply\"\n"
    );
    let e = caustics::scene::file::parse(&text, &dir.join("s.toml")).unwrap_err();
    assert!(
        e.to_string().contains("`file` is not a field of a sphere"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
