//! The sun and the sky as lights, in physical units against analytic
//! answers (under a sun, the floor under flat water: E·cos θᵢ·T(θᵢ), a bare
//! floor: E·cos θᵢ; under a constant sky of radiance L, E = πL by shadow
//! rays and by photons alone; under a sky map, its exact floor irradiance,
//! equal to a constant sky's of the same), the GPU's photons against the
//! CPU reference's, and bad inputs refused.

mod common;

use caustics::reference::{trace_photon_map_through, SceneTracer};
use caustics::scene::SkyMap;
use caustics::scene::{pool, Camera, Ior, Light, Material, Scene, Surface, Water};
use caustics::{Emission, Output, Renderer, Settings};
use common::flat_water::fresnel;
use common::{scene_file, scratch_dir, small_settings, validated};
use glam::{Vec2, Vec3};
use std::sync::Arc;

const IRRADIANCE: f32 = 1000.0;
const ELEVATION_DEGREES: f32 = 40.0;

/// A floor over [-1.5, 1.5]² under a sun at 40° (optionally flat water of
/// index 1.33 over [-2, 2]² at z = 0.5), seen from above.
fn sun_scene(water: bool, angular_diameter_degrees: f32) -> Scene {
    let e = ELEVATION_DEGREES.to_radians();
    let mut scene = Scene {
        camera: Camera::Orthographic {
            origin: Vec3::new(0.0, 0.0, 2.0),
            direction: -Vec3::Z,
            up: Vec3::Y,
            width: 2.4,
            height: 2.4,
        },
        lights: vec![Light::Sun {
            direction: Vec3::new(e.cos() * 0.6, e.cos() * 0.8, e.sin()),
            angular_diameter: angular_diameter_degrees.to_radians(),
            irradiance: IRRADIANCE,
            color: Vec3::ONE,
            disc_centre: Vec3::ZERO,
            disc_radius: 1.0,
        }],
        materials: vec![Material::Diffuse {
            albedo: Vec3::splat(0.5),
            tiles: None,
        }],
        surfaces: vec![Surface {
            shape: pool::floor(Vec2::splat(-1.5), Vec2::splat(1.5), 0.0),
            material: 0,
        }],
        water: water.then(|| Water {
            min: Vec2::splat(-2.0),
            max: Vec2::splat(2.0),
            rest_height: 0.5,
            ior: Ior::Constant(1.33),
            waves: Vec::new(),
            simulation: None,
        }),
        ambient_irradiance: 0.0,
        sky_radiance: Vec3::ZERO,
    };
    scene.fit_sun_discs();
    scene
}

/// The mean floor irradiance over [-0.6, 0.6]² after `passes` passes.
fn central_mean(scene: &Scene, passes: u32) -> f64 {
    central_mean_with(scene, passes, caustics::DirectLight::ShadowRays)
}

fn central_mean_with(scene: &Scene, passes: u32, direct: caustics::DirectLight) -> f64 {
    *central_means(scene, passes, direct).last().unwrap()
}

/// The mean floor irradiance over [-0.6, 0.6]² after each of `passes` passes.
fn central_means(scene: &Scene, passes: u32, direct: caustics::DirectLight) -> Vec<f64> {
    let settings = Settings {
        direct,
        photon_map_side: 1024,
        size: caustics::render::ImageSize {
            width: 64,
            height: 64,
        },
        output: Output::Irradiance,
        emit: Emission::Uniform,
        estimator: caustics::render::Estimator::Pppm,
        splat: caustics::Splat::Off,
        seed: 11,
        ..Settings::default()
    };
    validated(|ctx| {
        let mut renderer = Renderer::new(ctx, scene, &settings).unwrap();
        renderer.reset();
        (0..passes)
            .map(|_| {
                renderer.add_pass().unwrap();
                let image = renderer.frame().unwrap().radiance;
                // Pixels 16..48 of 64 span [-0.6, 0.6] of the 2.4 m view.
                let mut sum = 0.0f64;
                for y in 16..48 {
                    for x in 16..48 {
                        sum += image[y * 64 + x][1] as f64;
                    }
                }
                sum / (32.0 * 32.0)
            })
            .collect()
    })
}

/// Under flat water the floor receives the sun's irradiance times cos θᵢ
/// (its beam spread over the horizontal) times the Fresnel transmittance:
/// within 0.5 %, for a directional light and for the sun's 0.53° disc.
#[test]
fn flat_water_under_the_sun_gives_e_cos_t() {
    let theta_i = (90.0 - ELEVATION_DEGREES as f64).to_radians();
    let exact = IRRADIANCE as f64 * theta_i.cos() * (1.0 - fresnel(theta_i, 1.33));
    for degrees in [0.0, 0.53] {
        let mean = central_mean(&sun_scene(true, degrees), 6);
        let error = (mean - exact) / exact;
        eprintln!(
            "angular diameter {degrees}°: floor {mean:.3} W/m², exact {exact:.3} ({:+.3} %)",
            100.0 * error
        );
        assert!(error.abs() <= 0.005, "{degrees}°: {mean} against {exact}");
    }
}

/// A bare floor in the sun: its shadow rays give E·cos θᵢ.
#[test]
fn a_bare_floor_in_the_sun_gets_e_cos_theta() {
    let exact = IRRADIANCE as f64 * (90.0 - ELEVATION_DEGREES as f64).to_radians().cos();
    for degrees in [0.0, 0.53] {
        let mean = central_mean(&sun_scene(false, degrees), 2);
        assert!(
            ((mean - exact) / exact).abs() <= 1e-4,
            "{degrees}°: {mean} against {exact}"
        );
    }
}

/// The radiance a camera at `origin` sees along `d` (unit), through a view
/// `fov` degrees wide.
fn seen_along(mut scene: Scene, origin: Vec3, d: Vec3, fov: f32) -> Vec3 {
    scene.camera = Camera::Pinhole {
        origin,
        target: origin + d,
        up: if d.z.abs() > 0.9 { Vec3::X } else { Vec3::Z },
        fov_y_degrees: fov,
    };
    let settings = Settings {
        photon_map_side: 64,
        size: caustics::render::ImageSize {
            width: 8,
            height: 8,
        },
        ..small_settings()
    };
    let frame = common::render_validated(&scene, &settings);
    Vec3::from_slice(&frame.radiance[4 * 8 + 4][..3])
}

/// A camera looking into the sun sees its radiance, E over its cone's solid
/// angle, on top of the sky; a directional light is not seen.
#[test]
fn the_sun_is_seen_with_its_radiance() {
    for degrees in [0.53f32, 0.0] {
        let mut scene = sun_scene(false, degrees);
        let Light::Sun { direction, .. } = scene.lights[0] else {
            unreachable!()
        };
        scene.sky_radiance = Vec3::splat(0.5);
        let centre = seen_along(scene, Vec3::new(0.0, 0.0, 1.0), direction, 0.1).y;
        let half = (0.5 * degrees).to_radians();
        let seen = if degrees > 0.0 {
            IRRADIANCE / (2.0 * std::f32::consts::PI * (1.0 - half.cos()))
        } else {
            0.0
        };
        assert!(
            (centre - (0.5 + seen)).abs() <= 1e-3 * (0.5 + seen),
            "{degrees}°: {centre}, expected {}",
            0.5 + seen
        );
    }
}

/// The floor of `sun_scene` under a constant sky of radiance 2 instead.
fn sky_scene(water: bool) -> Scene {
    let mut scene = sun_scene(water, 0.0);
    scene.lights = vec![Light::Sky {
        radiance: 2.0,
        color: Vec3::ONE,
        map: None,
        rotation: 0.0,
        ball_centre: Vec3::ZERO,
        ball_radius: 1.0,
    }];
    scene.fit_sun_discs();
    scene
}

/// A bare floor under a constant sky of radiance L receives πL: by its
/// shadow rays, and by photons alone (every photon stored where it lands:
/// the sky's power and its photons' directions are right).
#[test]
fn a_floor_under_a_constant_sky_gets_pi_l() {
    let exact = std::f64::consts::PI * 2.0;
    let rays = central_mean(&sky_scene(false), 2);
    assert!(
        ((rays - exact) / exact).abs() <= 1e-4,
        "shadow rays: {rays} against {exact}"
    );
    let photons = central_mean_with(&sky_scene(false), 16, caustics::DirectLight::Photons);
    let error = (photons - exact) / exact;
    eprintln!(
        "photons alone: {photons:.4} W/m², exact {exact:.4} ({:+.3} %)",
        100.0 * error
    );
    assert!(error.abs() <= 0.005, "photons: {photons} against {exact}");
}

/// A sky light of `map` times `scale`, turned `rotation` radians.
fn map_sky(map: SkyMap, scale: f32, rotation: f32) -> Light {
    Light::Sky {
        radiance: scale,
        color: Vec3::ONE,
        map: Some(Arc::new(map)),
        rotation,
        ball_centre: Vec3::ZERO,
        ball_radius: 1.0,
    }
}

/// The bare floor of `sun_scene` under a sky map (none below the horizon)
/// scaled to give the constant sky's πL = 2π: its exact irradiance, by
/// shadow rays (the map's and the cosine's samples, weighted) and by
/// photons alone, within 0.5 %; the map's mean and the constant's agree.
/// The shadow rays' first pass takes the cells' centres, one quadrature
/// for every pixel, and is left out: the later passes are measured.
#[test]
fn a_sky_map_gives_its_exact_floor_irradiance() {
    let map = common::test_sky_map(0.0);
    let target = std::f64::consts::PI * 2.0;
    let scale = target / common::floor_irradiance_under(&map, 1.0)[1];
    let exact = common::floor_irradiance_under(&map, scale);
    let mut scene = sun_scene(false, 0.0);
    scene.lights = vec![map_sky(map, scale as f32, 0.4)];
    scene.fit_sun_discs();
    let means = central_means(&scene, 6, caustics::DirectLight::ShadowRays);
    let n = means.len() as f64;
    let rays = (n * means[means.len() - 1] - means[0]) / (n - 1.0);
    eprintln!(
        "shadow rays, the first pass alone: {:.4} W/m² ({:+.2} %)",
        means[0],
        100.0 * (means[0] - exact[1]) / exact[1]
    );
    let photons = central_mean_with(&scene, 6, caustics::DirectLight::Photons);
    let constant = central_mean(&sky_scene(false), 2);
    for (what, mean) in [("shadow rays", rays), ("photons alone", photons)] {
        let error = (mean - exact[1]) / exact[1];
        eprintln!(
            "{what}: {mean:.4} W/m², exact {:.4} ({:+.3} %)",
            exact[1],
            100.0 * error
        );
        assert!(error.abs() <= 0.005, "{what}: {mean} against {}", exact[1]);
        let apart = (mean - constant) / constant;
        assert!(
            apart.abs() <= 0.005,
            "{what}: {mean}, the constant sky {constant}"
        );
    }
}

/// A camera sees the map's texel toward each direction, times its scale,
/// with the image's centre column toward the rotation's azimuth.
#[test]
fn a_camera_sees_the_map_turned_by_its_rotation() {
    let map = common::test_sky_map(0.3);
    let rotation = 0.9f32;
    let (w, h) = (map.width, map.height);
    // Texel centres: above and below the horizon, in the patch, near the seam.
    for (c, r) in [(20u32, 9u32), (40, 3), (5, 25), (63, 12), (32, 15)] {
        let theta = std::f32::consts::PI * (r as f32 + 0.5) / h as f32;
        let phi = std::f32::consts::PI * (1.0 - 2.0 * (c as f32 + 0.5) / w as f32) + rotation;
        let d = Vec3::new(
            theta.sin() * phi.cos(),
            theta.sin() * phi.sin(),
            theta.cos(),
        );
        let mut scene = sun_scene(false, 0.0);
        scene.lights = vec![map_sky(map.clone(), 2.0, rotation)];
        scene.fit_sun_discs();
        let origin = Vec3::new(0.0, 0.0, 1.0);
        // Below the horizon, out past the floor's edge.
        let origin = if d.z < 0.0 {
            origin + Vec3::new(10.0, 0.0, 0.0)
        } else {
            origin
        };
        let seen = seen_along(scene, origin, d, 0.05);
        let texel = 2.0 * map.radiance[(r * w + c) as usize];
        assert!(
            (seen - texel).abs().max_element() <= 1e-4 * texel.max_element(),
            "texel ({c}, {r}): seen {seen}, the map's {texel}"
        );
    }
}

/// The sunlit pool's photons are the CPU reference's, uniform and aimed.
#[test]
fn gpu_photon_map_matches_the_cpu_reference_in_the_sun() {
    let mut mapped = scene_file("pool-sun.toml");
    mapped
        .lights
        .push(map_sky(common::test_sky_map(0.2), 0.05, 1.0));
    mapped.fit_sun_discs();
    let mut sky = scene_file("pool-sun.toml");
    sky.lights.push(Light::Sky {
        radiance: 0.4,
        color: Vec3::new(0.8, 0.9, 1.0),
        map: None,
        rotation: 0.0,
        ball_centre: Vec3::ZERO,
        ball_radius: 1.0,
    });
    sky.fit_sun_discs();
    for (scene, emit) in [
        (scene_file("pool-sun.toml"), Emission::Uniform),
        (scene_file("pool-sun.toml"), Emission::Aimed),
        (sky.clone(), Emission::Uniform),
        (sky, Emission::Aimed),
        (mapped.clone(), Emission::Uniform),
        (mapped, Emission::Aimed),
    ] {
        let settings = Settings {
            photon_map_side: 128,
            seed: 5,
            emit,
            ..small_settings()
        };
        let (gpu, gpu_scene, params, cells) = common::gpu_photon_pass(&scene, &settings);
        let assets = caustics::scene::assets::pack(&scene);
        let tracer = SceneTracer::new(&gpu_scene).with_assets(&assets);
        let cpu = trace_photon_map_through(&tracer, &gpu_scene, &params, &cells);
        let close = common::agreeing_photons(&gpu, &cpu);
        let stored = cpu.iter().filter(|p| p.is_stored()).count();
        eprintln!("{emit:?}: {close} of {} agree, {stored} stored", gpu.len());
        assert!(stored >= 1000, "{emit:?}: {stored} stored");
        assert!(
            close as f64 >= 0.999 * gpu.len() as f64,
            "{emit:?}: {close} agree"
        );
    }
}

/// `render` of the scene file `text` (written to `path`) is refused in one
/// line naming `words`, exit 2, no image beside it.
fn assert_scene_refused(path: &std::path::Path, text: &str, words: &[&str]) {
    std::fs::write(path, text).unwrap();
    let out = path.with_file_name("out.png");
    common::assert_refused_in_one_line(
        &[
            "render",
            "--scene",
            path.to_str().unwrap(),
            "--quiet",
            "--out",
            out.to_str().unwrap(),
        ],
        words,
        &out,
    );
}

/// Every bad sun is one line, exit 2, no image.
#[test]
fn bad_suns_are_refused_in_one_line() {
    let dir = scratch_dir("sun-bad");
    let head = "[camera]\nkind = \"pinhole\"\norigin = [0, -2, 2]\ntarget = [0, 0, 0]\n\n[materials.floor]\nkind = \"diffuse\"\nalbedo = 0.5\n\n[floor]\nmin = [-1, -1]\nmax = [1, 1]\nmaterial = \"floor\"\n\n[[light]]\nkind = \"sun\"\n";
    let cases: &[(&str, &str)] = &[
        (
            "direction = [0, 1, -0.2]\nirradiance = 1000",
            "below the horizon",
        ),
        (
            "elevation = 0\nazimuth = 10\nirradiance = 1000",
            "below the horizon",
        ),
        (
            "elevation = 30\nirradiance = 1000",
            "`elevation` and `azimuth`",
        ),
        (
            "direction = [0, 0, 1]\nelevation = 30\nazimuth = 0\nirradiance = 1000",
            "as `direction`",
        ),
        (
            "direction = [0, 0, 0]\nirradiance = 1000",
            "`direction` is zero",
        ),
        ("direction = [0, 0, 1]", "exactly one of `irradiance`"),
        (
            "direction = [0, 0, 1]\nirradiance = 1\nilluminance = 1000",
            "exactly one of `irradiance`",
        ),
        (
            "direction = [0, 0, 1]\nilluminance = 1000\ntemperature = 5000\ncolor = 1",
            "not both",
        ),
        (
            "direction = [0, 0, 1]\nilluminance = 1000\ntemperature = 500",
            "temperature 500 K",
        ),
        (
            "direction = [0, 0, 1]\nirradiance = 1000\nangular_diameter = -1",
            "angular_diameter -1",
        ),
        (
            "direction = [0, 0, 1]\nirradiance = 1000\nangular_diameter = 30",
            "angular_diameter 30",
        ),
        (
            "direction = [0, 0, 1]\nirradiance = 1000\nposition = [0, 0, 3]",
            "`position` is not a field of a sun",
        ),
        ("direction = [0, 0, 1]\nirradiance = 0", "no power"),
    ];
    for (fields, words) in cases {
        assert_scene_refused(
            &dir.join("sun.toml"),
            &format!("{head}{fields}\n"),
            &[words],
        );
    }
    for (fields, words) in [
        ("kind = \"sky\"\n", "a constant `radiance`"),
        (
            "kind = \"sky\"\nradiance = 1\nposition = [0, 0, 1]\n",
            "`position` is not a field of a sky",
        ),
        (
            "kind = \"sky\"\nradiance = 1\ndirection = [0, 0, 1]\n",
            "`direction` is not a field of a sky",
        ),
    ] {
        let text = head.replace("kind = \"sun\"\n", fields);
        let e = caustics::scene::file::parse(&text, &dir.join("sky.toml")).unwrap_err();
        assert!(e.to_string().contains(words), "{fields}: {e}");
    }
    // Lux and a colour temperature: the irradiance over the renderer's band
    // that makes them, in the black body's colour (luminance 1).
    let text = head.replace(
        "kind = \"sun\"\n",
        "kind = \"sun\"\nelevation = 60\nazimuth = 0\nilluminance = 100000\ntemperature = 5778\n",
    );
    let scene = caustics::scene::file::parse(&text, &dir.join("lux.toml"))
        .unwrap()
        .scene;
    let Light::Sun {
        irradiance, color, ..
    } = scene.lights[0]
    else {
        unreachable!()
    };
    let expected = 100000.0 / caustics::spectrum::luminous_efficacy(5778.0);
    assert!(
        (irradiance - expected).abs() <= 1e-3 * expected,
        "{irradiance}"
    );
    assert!((400.0..600.0).contains(&irradiance), "{irradiance} W/m²");
    let luminance = 0.2126 * color.x + 0.7152 * color.y + 0.0722 * color.z;
    assert!((luminance - 1.0).abs() < 1e-4, "{color}");
    // A directional light (0°) is a sun too.
    std::fs::write(
        dir.join("sun.toml"),
        format!("{head}elevation = 60\nazimuth = 30\nirradiance = 500\nangular_diameter = 0\n"),
    )
    .unwrap();
    assert!(caustics::scene::file::load(&dir.join("sun.toml")).is_ok());
    let _ = std::fs::remove_dir_all(&dir);
}

/// Writes `map` (W × H texels of `texel(x, y)`) as an OpenEXR file.
fn write_exr(path: &std::path::Path, w: u32, h: u32, texel: impl Fn(u32, u32) -> [f32; 3]) {
    image::Rgb32FImage::from_fn(w, h, |x, y| image::Rgb(texel(x, y)))
        .save_with_format(path, image::ImageFormat::OpenExr)
        .unwrap();
}

/// A sky map file: read relative to the scene file, turned and scaled; every
/// bad one (missing, not OpenEXR, truncated, NaN or negative texels, not
/// 2:1, black, with a constant radiance besides) is one line, exit 2, no
/// image.
#[test]
fn sky_maps_are_read_and_bad_ones_refused_in_one_line() {
    let dir = scratch_dir("sky-map-files");
    let head = "[camera]\nkind = \"pinhole\"\norigin = [0, -2, 2]\ntarget = [0, 0, 0]\n\n[materials.floor]\nkind = \"diffuse\"\nalbedo = 0.5\n\n[floor]\nmin = [-1, -1]\nmax = [1, 1]\nmaterial = \"floor\"\n\n[[light]]\nkind = \"sky\"\n";
    std::fs::create_dir_all(dir.join("skies")).unwrap();
    write_exr(&dir.join("skies/good.exr"), 8, 4, |x, y| {
        [1.0 + x as f32, 2.0, 3.0 + y as f32]
    });
    write_exr(&dir.join("nan.exr"), 8, 4, |x, y| {
        [if (x, y) == (5, 2) { f32::NAN } else { 1.0 }, 1.0, 1.0]
    });
    write_exr(&dir.join("negative.exr"), 8, 4, |x, y| {
        [1.0, if (x, y) == (1, 3) { -2.0 } else { 1.0 }, 1.0]
    });
    write_exr(&dir.join("square.exr"), 4, 4, |_, _| [1.0; 3]);
    write_exr(&dir.join("black.exr"), 8, 4, |_, _| [0.0; 3]);
    image::RgbImage::from_pixel(8, 4, image::Rgb([9, 9, 9]))
        .save_with_format(dir.join("png.exr"), image::ImageFormat::Png)
        .unwrap();
    std::fs::write(dir.join("text.exr"), "not an image\n").unwrap();
    let good = std::fs::read(dir.join("skies/good.exr")).unwrap();
    std::fs::write(dir.join("truncated.exr"), &good[..good.len() / 2]).unwrap();

    // Read from the scene file's folder, turned and scaled.
    let text = format!("{head}file = \"skies/good.exr\"\nrotation = 90\nscale = 0.5\n");
    let scene = caustics::scene::file::parse(&text, &dir.join("scene.toml"))
        .unwrap()
        .scene;
    let Light::Sky {
        radiance,
        map: Some(map),
        rotation,
        ..
    } = &scene.lights[0]
    else {
        panic!("{:?}", scene.lights[0])
    };
    assert_eq!((*radiance, map.width, map.height), (0.5, 8, 4));
    assert_eq!(map.radiance[8 + 3], Vec3::new(4.0, 2.0, 4.0));
    assert!((rotation - std::f32::consts::FRAC_PI_2).abs() < 1e-6);

    let cases: &[(&str, &[&str])] = &[
        ("file = \"missing.exr\"", &["missing.exr", "cannot be read"]),
        ("file = \"skies\"", &["skies", "not a regular file"]),
        ("file = \"text.exr\"", &["text.exr", "not an OpenEXR file"]),
        ("file = \"png.exr\"", &["png.exr", "not an OpenEXR file"]),
        (
            "file = \"truncated.exr\"",
            &["truncated.exr", "cannot read it as OpenEXR"],
        ),
        (
            "file = \"nan.exr\"",
            &["texel (5, 2)", "not a finite radiance"],
        ),
        (
            "file = \"negative.exr\"",
            &["texel (1, 3)", "negative radiance"],
        ),
        ("file = \"square.exr\"", &["4 × 4", "2:1"]),
        ("file = \"black.exr\"", &["no power"]),
        (
            "file = \"skies/good.exr\"\nradiance = 1",
            &["one of the two"],
        ),
        ("radiance = 1\nrotation = 30", &["a sky map's"]),
        ("file = \"skies/good.exr\"\nscale = -1", &["scale"]),
    ];
    for (fields, words) in cases {
        assert_scene_refused(&dir.join("sky.toml"), &format!("{head}{fields}\n"), words);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The shipped sky maps are `cargo run --example skies`'s output.
#[test]
fn the_shipped_sky_maps_are_their_generators_output() {
    for (name, map) in caustics::scene::sky_map::assets() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("scenes/skies")
            .join(name);
        let shipped = std::fs::read(&path).unwrap();
        assert!(
            shipped == map.to_exr(),
            "scenes/skies/{name} differs from its generator: run `cargo run --release --example skies`"
        );
        // And it reads back as the map it was made from.
        assert_eq!(SkyMap::load(&path).unwrap(), map, "{name}");
    }
}
