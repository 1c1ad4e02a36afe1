//! Scene files: the shipped scenes load (the pool files are the built-in
//! scenes) and render validation-clean; malformed files are rejected by the
//! binary with exit code 2, naming the file, the line and the field.

mod common;

use caustics::scene::file::load;
use caustics::{LightChoice, Renderer, Scene, Settings};
use common::scene_path;
use std::path::{Path, PathBuf};
use std::process::Command;

fn scenes() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(scene_path(""))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
}

#[test]
fn pool_files_are_the_built_in_scenes() {
    for (file, light) in [
        ("pool.toml", LightChoice::Point),
        ("pool-rect.toml", LightChoice::Rect),
    ] {
        let loaded = load(&scene_path(file)).unwrap();
        assert_eq!(loaded.scene, Scene::pool(light), "{file}");
        // The file's [render] section spells the defaults out.
        assert_eq!(
            Settings::with(&loaded.render),
            Settings::default(),
            "{file}"
        );
        assert!(loaded.render.size.is_some() && loaded.render.photons.is_some());
    }
}

#[test]
fn every_shipped_scene_renders_validation_clean() {
    let files = scenes();
    assert!(files.len() >= 4, "{files:?}");
    for path in files {
        let loaded = load(&path).unwrap_or_else(|e| panic!("{e}"));
        let settings = Settings {
            photon_map_side: 32,
            size: caustics::render::ImageSize {
                width: 24,
                height: 20,
            },
            trace_depth: loaded.render.depth.map_or(2, |d| d.0),
            gather_radius_fraction: 0.05,
            ..Settings::paper()
        };
        let frame = common::validated(|ctx| {
            Renderer::new(ctx, &loaded.scene, &settings)
                .unwrap()
                .render()
                .unwrap()
        });
        assert!(
            frame
                .radiance
                .iter()
                .all(|p| p.iter().all(|v| v.is_finite() && *v >= 0.0)),
            "{}",
            path.display()
        );
        assert!(
            frame.radiance.iter().any(|p| p[0] > 0.0),
            "{}: all black",
            path.display()
        );
    }
}

/// Writes `text` as a scene file, renders it, and checks the rejection.
fn assert_scene_rejected(dir: &Path, name: &str, text: &str, mentions: &[&str]) {
    let scene = dir.join(format!("{name}.toml"));
    std::fs::write(&scene, text).unwrap();
    let out = dir.join(format!("{name}.png"));
    let result = Command::new(env!("CARGO_BIN_EXE_caustics"))
        .args(["render", "--size", "8", "--photons", "8", "--scene"])
        .arg(&scene)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&result.stderr);
    assert_eq!(result.status.code(), Some(2), "{name}: {err}");
    let first = err.lines().next().unwrap_or_default();
    assert!(first.starts_with("error: "), "{name}: {err}");
    assert!(
        first.contains(&format!("{name}.toml:")),
        "{name}: names the file: {first}"
    );
    for m in mentions {
        assert!(first.contains(m), "{name}: expected {m:?} in {first:?}");
    }
    assert!(!err.contains("panicked"), "{name}: {err}");
    assert!(!out.exists(), "{name}: no output file");
}

#[test]
fn malformed_scene_files_are_clear_errors_with_exit_code_2() {
    let dir = std::env::temp_dir().join(format!("caustics-scenes-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let pool = std::fs::read_to_string(scene_path("pool.toml")).unwrap();
    let line_of = |needle: &str| {
        let at = pool.find(needle).unwrap();
        format!(":{}:", pool[..at].matches('\n').count() + 1)
    };

    let syntax = pool.replace("ior = 1.33", "ior = = 1.33");
    assert_scene_rejected(&dir, "syntax", &syntax, &[&line_of("ior = 1.33")]);

    let unknown = pool.replace("ior = 1.33", "ior = 1.33\nviscosity = 1.0");
    assert_scene_rejected(
        &dir,
        "unknown",
        &unknown,
        &["water.viscosity", "unknown field"],
    );

    let wrong_type = pool.replace("rest_height = 0.5", "rest_height = \"half\"");
    assert_scene_rejected(
        &dir,
        "wrong_type",
        &wrong_type,
        &[&line_of("rest_height = 0.5"), "water.rest_height"],
    );

    let negative_ior = pool.replace("ior = 1.33", "ior = -1.33");
    assert_scene_rejected(
        &dir,
        "negative_ior",
        &negative_ior,
        &[&line_of("ior = 1.33"), "water.ior", "index of refraction"],
    );

    let rect = std::fs::read_to_string(scene_path("pool-rect.toml")).unwrap();
    let zero_light = rect.replace("edge_v = [0.3, 0.0, 0.0]", "edge_v = [0.0, 0.6, 0.0]");
    assert_scene_rejected(&dir, "zero_light", &zero_light, &["light[0]", "zero size"]);

    let bad_kind = pool.replace("kind = \"point\"", "kind = \"spot\"");
    assert_scene_rejected(
        &dir,
        "bad_kind",
        &bad_kind,
        &["light[0].kind", "expected one of point, rect"],
    );

    let no_material = pool.replace("material = \"wall\"", "material = \"marble\"");
    assert_scene_rejected(
        &dir,
        "no_material",
        &no_material,
        &["walls.material", "no material named `marble`"],
    );

    // A missing file is a usage error too.
    let result = Command::new(env!("CARGO_BIN_EXE_caustics"))
        .args(["render", "--scene", "/nonexistent/scene.toml", "--out"])
        .arg(dir.join("x.png"))
        .output()
        .unwrap();
    assert_eq!(result.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&result.stderr).contains("/nonexistent/scene.toml"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn render_section_sets_defaults_that_flags_override() {
    let dir = std::env::temp_dir().join(format!("caustics-render-section-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let pool = std::fs::read_to_string(scene_path("pool.toml")).unwrap();
    let small = pool
        .replace("size = 512", "size = [10, 6]")
        .replace("photons = 1024", "photons = 8");
    let scene = dir.join("small.toml");
    std::fs::write(&scene, small).unwrap();
    let render = |extra: &[&str], out: &str| {
        let out = dir.join(out);
        let result = Command::new(env!("CARGO_BIN_EXE_caustics"))
            .arg("render")
            .arg("--scene")
            .arg(&scene)
            .arg("--out")
            .arg(&out)
            .args(extra)
            .arg("--validate")
            .output()
            .unwrap();
        assert!(
            String::from_utf8_lossy(&result.stderr).contains("validation: 0 message(s)"),
            "{}",
            String::from_utf8_lossy(&result.stderr)
        );
        assert!(
            result.status.success(),
            "{}",
            String::from_utf8_lossy(&result.stderr)
        );
        let image = image::open(&out).unwrap();
        (image.width(), image.height())
    };
    assert_eq!(render(&[], "file.png"), (10, 6));
    assert_eq!(render(&["--size", "7"], "flag.png"), (7, 7));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn scene_features_name_what_each_scene_holds() {
    use caustics::scene::layout::{
        feature_light, feature_material, feature_shape, FEATURE_AIMED, FEATURE_TILES,
        FEATURE_WATER, LIGHT_POINT, LIGHT_RECT, MATERIAL_DIELECTRIC, MATERIAL_DIFFUSE,
        MATERIAL_MIRROR, SHAPE_BOX, SHAPE_RECT, SHAPE_SPHERE,
    };
    use caustics::scene::GpuScene;
    let features = |scene: &Scene| GpuScene::new(scene, 0.0, 1.0, 1024).unwrap().features();
    let pool = feature_shape(SHAPE_RECT)
        | feature_material(MATERIAL_DIFFUSE)
        | feature_material(MATERIAL_DIELECTRIC)
        | FEATURE_WATER
        | FEATURE_TILES;
    assert_eq!(
        features(&Scene::pool(LightChoice::Point)),
        pool | feature_light(LIGHT_POINT)
    );
    assert_eq!(
        features(&Scene::pool(LightChoice::Rect)),
        pool | feature_light(LIGHT_RECT)
    );
    let glass = features(&common::scene_file("glass.toml"));
    assert_ne!(glass & feature_shape(SHAPE_SPHERE), 0);
    assert_ne!(glass & feature_shape(SHAPE_BOX), 0);
    assert_ne!(glass & feature_material(MATERIAL_DIELECTRIC), 0);
    assert_eq!(
        glass & (FEATURE_WATER | feature_material(MATERIAL_MIRROR)),
        0
    );
    let mirror = features(&common::scene_file("mirror.toml"));
    assert_ne!(mirror & feature_material(MATERIAL_MIRROR), 0);
    assert_eq!(mirror & feature_material(MATERIAL_DIELECTRIC), 0);
    // Aimed emission is a feature of the frame's scene, once aimed.
    let scene = Scene::pool(LightChoice::Point);
    let mut gpu = GpuScene::new(&scene, 0.0, 1.0, 1024).unwrap();
    gpu.aim_emission(&scene);
    assert_eq!(
        gpu.features(),
        pool | feature_light(LIGHT_POINT) | FEATURE_AIMED
    );
}
