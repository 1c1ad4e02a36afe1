//! The validation harness every Vulkan test goes through: the Khronos layer
//! with synchronization validation, a debug-utils callback recording every
//! warning and error, and an assertion once the device is destroyed (so leak
//! reports from vkDestroyDevice count too).
#![allow(dead_code)]

pub mod flat_water;

use caustics::gpu::{Context, ContextOptions, ValidationMessage};
use std::sync::Arc;

/// Runs `body` on a validated context, destroys the context, and returns what
/// `body` returned with every message recorded from creation to destruction.
pub fn run_validated<R>(body: impl FnOnce(&Arc<Context>) -> R) -> (R, Vec<ValidationMessage>) {
    let ctx = Context::new(&ContextOptions {
        validation: true,
        ..Default::default()
    })
    .expect(
        "a Vulkan device with validation (install mesa-vulkan-drivers and vulkan-validationlayers)",
    );
    let log = ctx.validation_log();
    let result = body(&ctx);
    assert_eq!(
        Arc::strong_count(&ctx),
        1,
        "something still holds the context: it would not be destroyed here"
    );
    drop(ctx);
    (result, log.messages())
}

/// `run_validated`, failing the test on any validation message.
pub fn validated<R>(body: impl FnOnce(&Arc<Context>) -> R) -> R {
    let (result, messages) = run_validated(body);
    assert_clean(&messages);
    result
}

pub fn assert_clean(messages: &[ValidationMessage]) {
    if !messages.is_empty() {
        let listed: Vec<String> = messages.iter().map(|m| m.to_string()).collect();
        panic!(
            "{} validation message(s):\n{}",
            messages.len(),
            listed.join("\n")
        );
    }
}

/// Small settings for tests: a tiny map and image, everything else the
/// paper's.
pub fn small_settings() -> caustics::Settings {
    caustics::Settings {
        photon_map_side: 48,
        size: caustics::render::ImageSize {
            width: 40,
            height: 40,
        },
        // A larger radius keeps enough photons per query at this map size.
        gather_radius_fraction: 0.05,
        ..caustics::Settings::paper()
    }
}

/// Renders one frame of the built-in pool under the validation harness.
pub fn render_validated(scene: &caustics::Scene, settings: &caustics::Settings) -> caustics::Frame {
    validated(|ctx| {
        let mut renderer = caustics::Renderer::new(ctx, scene, settings).expect("renderer");
        renderer.render().expect("frame")
    })
}

/// A file of the shipped `scenes/` folder.
pub fn scene_path(name: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("scenes")
        .join(name)
}

/// A shipped scene file, loaded.
pub fn scene_file(name: &str) -> caustics::Scene {
    caustics::scene::file::load(&scene_path(name))
        .unwrap_or_else(|e| panic!("{e}"))
        .scene
}

/// The built-in pool closed by a lid on its walls (0.8 m, the floor's
/// material), its point light moved inside to height `light_z`: no photon
/// can escape.
pub fn closed_pool(light_z: f32) -> caustics::Scene {
    use caustics::scene::{Light, Shape, Surface};
    let mut scene = caustics::Scene::pool(caustics::LightChoice::Point);
    if let Light::Point { position, .. } = &mut scene.lights[0] {
        position.z = light_z;
    }
    scene.surfaces.push(Surface {
        shape: Shape::Rect {
            centre: glam::Vec3::new(0.0, 0.0, 0.8),
            edge_u: glam::Vec3::X * 2.0,
            edge_v: glam::Vec3::Y * 2.0,
        },
        material: scene.surfaces[0].material,
    });
    scene
}

/// The `caustics` binary with no log filter from the environment.
pub fn caustics_command() -> std::process::Command {
    let mut command = std::process::Command::new(env!("CARGO_BIN_EXE_caustics"));
    command.env_remove("RUST_LOG");
    command
}

/// An empty folder of its own under the system's temporary folder.
pub fn scratch_dir(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("caustics-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// An exact-answer scene of `tests/data` (`"pool-floor"`, `"pool-sharp"`),
/// loaded.
pub fn exact_scene(name: &str) -> caustics::Scene {
    caustics::scene::file::load(&exact_reference(name).0)
        .unwrap_or_else(|e| panic!("{e}"))
        .scene
}

/// The exact answers' output at `side`² with `photon_side`² photons: the
/// floor's irradiance, one refraction deep.
pub fn irradiance_settings(side: u32, photon_side: u32) -> caustics::Settings {
    caustics::Settings {
        size: caustics::render::ImageSize::square(side),
        photon_map_side: photon_side,
        output: caustics::Output::Irradiance,
        trace_depth: 1,
        ..caustics::Settings::default()
    }
}

/// An exact-answer scene of `tests/data` (`"pool-floor"`, `"pool-sharp"`),
/// and its reference irradiance.
pub fn exact_reference(name: &str) -> (std::path::PathBuf, std::path::PathBuf) {
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    (
        data.join(format!("{name}.toml")),
        data.join(format!("{name}_E_512.exr")),
    )
}

/// Runs the `caustics` binary with `args` to its end.
pub fn caustics(args: &[&str]) -> std::process::Output {
    caustics_command()
        .args(args)
        .output()
        .expect("run caustics")
}

/// What a run printed on stderr.
pub fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The names in a folder, sorted.
pub fn names_in(dir: &std::path::Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// Runs the binary with `args` and asserts a refusal of bad input: exit
/// code 2, a first line "error: …" that mentions `mentions`, no panic.
/// Returns what it printed on stderr.
pub fn assert_usage_error(args: &[&str], mentions: &str) -> String {
    let out = caustics(args);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
    let first = err.lines().next().unwrap_or_default();
    assert!(first.starts_with("error:"), "{args:?}: {err}");
    assert!(
        first.contains(mentions),
        "{args:?}: expected {mentions:?} in {first:?}"
    );
    assert!(!err.contains("panicked"), "{args:?}: {err}");
    err
}

/// `assert_usage_error`, and the refusal is the one line printed, it
/// mentions every one of `words`, and `out` was not written.
pub fn assert_refused_in_one_line(args: &[&str], words: &[&str], out: &std::path::Path) {
    let err = assert_usage_error(args, words[0]);
    assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
    for w in words {
        assert!(err.contains(w), "{args:?}: `{w}` not in: {err}");
    }
    assert!(!out.exists(), "{args:?}: {} was written", out.display());
}

/// How many photon slots two maps agree on: the same fate, and for a stored
/// photon the same position within 1e-4 m.
pub fn agreeing_photons(a: &[caustics::photon::Photon], b: &[caustics::photon::Photon]) -> usize {
    a.iter()
        .zip(b)
        .filter(|(g, c)| {
            g.flags == c.flags
                && (!g.is_stored() || (0..3).all(|i| (g.position[i] - c.position[i]).abs() < 1e-4))
        })
        .count()
}

/// One pass of `scene` under validation: the photon map it traced, and what
/// the CPU reference needs to trace the same (the scene as uploaded, the
/// photon pass's constants, the aimed-emission table).
pub fn gpu_photon_pass(
    scene: &caustics::Scene,
    settings: &caustics::Settings,
) -> (
    Vec<caustics::photon::Photon>,
    caustics::scene::layout::GpuScene,
    caustics::abi::PhotonPassParams,
    Vec<u32>,
) {
    validated(|ctx| {
        let mut renderer = caustics::Renderer::new(ctx, scene, settings).unwrap();
        renderer.render().unwrap();
        (
            renderer.photon_map().unwrap(),
            *renderer.gpu_scene(),
            renderer.photon_pass_params(),
            renderer.emit_cells().to_vec(),
        )
    })
}

/// A 64 × 32 sky map that varies with azimuth and height and holds a small
/// bright patch (the map's importance sampling has something to find),
/// below the horizon `ground` (W/(m²·sr)) in a gradient.
pub fn test_sky_map(ground: f32) -> caustics::scene::SkyMap {
    use glam::Vec3;
    let (w, h) = (64u32, 32u32);
    let radiance = (0..w * h)
        .map(|i| {
            let (x, y) = (i % w, i / w);
            let phi = std::f32::consts::PI * (1.0 - 2.0 * (x as f32 + 0.5) / w as f32);
            if y >= h / 2 {
                Vec3::new(1.0, 0.8, 0.6) * ground * (1.0 + 0.5 * phi.cos())
            } else if (20..22).contains(&x) && (9..11).contains(&y) {
                Vec3::new(60.0, 55.0, 40.0)
            } else {
                let height = 1.0 - y as f32 / (h / 2) as f32;
                Vec3::new(0.4, 0.6, 1.0) * (1.0 + 0.6 * phi.cos() + 0.3 * (2.0 * phi).sin())
                    + Vec3::splat(0.8 * height)
            }
        })
        .collect();
    caustics::scene::SkyMap::new(w, h, radiance).unwrap()
}

/// The irradiance a horizontal floor with nothing above it receives from
/// `map` times `scale`, per channel, exactly (f64): each texel above the
/// horizon times ∫ cos θ dω over its patch, Δφ (sin² θ₁ − sin² θ₀) / 2.
pub fn floor_irradiance_under(map: &caustics::scene::SkyMap, scale: f64) -> [f64; 3] {
    let mut e = [0.0f64; 3];
    let (w, h) = (map.width as usize, map.height as usize);
    for r in 0..h / 2 {
        let (t0, t1) = (
            std::f64::consts::PI * r as f64 / h as f64,
            std::f64::consts::PI * (r + 1) as f64 / h as f64,
        );
        let patch =
            2.0 * std::f64::consts::PI / w as f64 * 0.5 * (t1.sin().powi(2) - t0.sin().powi(2));
        for c in 0..w {
            let l = map.radiance[r * w + c];
            for (k, v) in [l.x, l.y, l.z].iter().enumerate() {
                e[k] += scale * *v as f64 * patch;
            }
        }
    }
    e
}
