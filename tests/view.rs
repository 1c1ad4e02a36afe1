//! `caustics view` on a virtual X server with twm and on a headless Weston
//! (both installed by .ci/run): a scripted session (orbit, zoom, the light
//! moved, resize and swapchain recreation, minimise and restore, frames
//! presented) with the validation layer and no message, its screenshot the
//! offline render of the same camera bit for bit; and without a display,
//! one line and exit 2.

mod common;

use caustics::output::tone_map;
use caustics::{LightChoice, Renderer, Scene, Settings};
use common::{caustics_command, scratch_dir, stderr, validated};

const SIZE: u32 = 64;
const PHOTONS: u32 = 32;

/// The display server a scripted session runs on.
#[derive(Clone, Copy)]
enum Display {
    /// A virtual X server with a window manager (twm: without one a
    /// window is never iconified).
    X11,
    /// A headless Weston compositor, and no X server: winit and the
    /// swapchain take the Wayland path.
    Wayland,
}

/// `caustics view --validate --script SCRIPT ARGS` in `dir` on `display`,
/// to its end: it must exit 0 with no validation message. Returns what it
/// printed on stderr.
fn clean_session(display: Display, dir: &std::path::Path, script: &str, args: &[&str]) -> String {
    let viewer = env!("CARGO_BIN_EXE_caustics");
    let mut command;
    let mut _compositor = None;
    match display {
        Display::X11 => {
            command = std::process::Command::new("xvfb-run");
            command
                .env_remove("WAYLAND_DISPLAY")
                .args([
                    "-a",
                    "sh",
                    "-c",
                    "twm >/dev/null 2>&1 & exec \"$0\" view \"$@\"",
                ])
                .arg(viewer);
        }
        Display::Wayland => {
            let weston = Weston::start(dir);
            command = std::process::Command::new(viewer);
            command
                .env_remove("DISPLAY")
                .env("XDG_RUNTIME_DIR", &weston.runtime_dir)
                .env("WAYLAND_DISPLAY", Weston::SOCKET)
                .arg("view");
            _compositor = Some(weston);
        }
    }
    let out = command
        .current_dir(dir)
        .env_remove("RUST_LOG")
        .args(["--validate", "--script", script])
        .args(args)
        .output()
        .expect("the viewer runs");
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(err.contains("validation: 0 message(s)"), "{err}");
    err
}

/// A headless Weston (installed by .ci/run) serving one session, stopped
/// when dropped.
struct Weston {
    process: std::process::Child,
    runtime_dir: std::path::PathBuf,
}

impl Weston {
    const SOCKET: &'static str = "caustics-test";

    fn start(dir: &std::path::Path) -> Self {
        use std::os::unix::fs::PermissionsExt;
        let runtime_dir = dir.join("xdg");
        std::fs::create_dir_all(&runtime_dir).unwrap();
        std::fs::set_permissions(&runtime_dir, std::fs::Permissions::from_mode(0o700)).unwrap();
        let process = std::process::Command::new("weston")
            .env("XDG_RUNTIME_DIR", &runtime_dir)
            .env_remove("DISPLAY")
            .env_remove("WAYLAND_DISPLAY")
            .args([
                // Its no-op renderer: Weston 10's pixman renderer segfaults
                // in some sessions on a loaded host (docs/viewer.md).
                "--backend=headless-backend.so",
                "--no-config",
                "--idle-time=0",
                &format!("--socket={}", Self::SOCKET),
                &format!("--log={}", dir.join("weston.log").display()),
            ])
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .spawn()
            .expect("weston runs (apt-get install weston)");
        let this = Self {
            process,
            runtime_dir,
        };
        let socket = this.runtime_dir.join(Self::SOCKET);
        let start = std::time::Instant::now();
        while !socket.exists() {
            assert!(
                start.elapsed().as_secs() < 30,
                "weston opened no socket: see {}",
                dir.join("weston.log").display()
            );
            std::thread::sleep(std::time::Duration::from_millis(50));
        }
        this
    }
}

impl Drop for Weston {
    fn drop(&mut self) {
        let _ = self.process.kill();
        let _ = self.process.wait();
    }
}

/// A session that moves, resizes, hides and shows the window, then stands
/// still for three passes and takes a screenshot.
const SCRIPT: &str = "\
frames 2
orbit 40 -12   # a drag: the camera turns about its target
frames 2
resize 200 150
frames 2
minimise
frames 1
restore
light 1 -1 0   # two key presses: the light moves along +x and -y
pan 10 5       # a middle-button drag
zoom 2
frames 3
screenshot shot
quit
";

/// Frames the script shows, and the passes since its last move.
const FRAMES: u32 = 10;
const STILL_PASSES: u32 = 3;

#[test]
fn a_scripted_session_is_clean_and_its_screenshot_is_the_render() {
    let err = scripted_session(Display::X11, "view-session");
    assert!(
        err.contains(&format!("presented {FRAMES} frames,")),
        "{err}"
    );
}

/// The same session on Wayland. Wayland lets no client restore its own
/// minimised window (winit warns and ignores it), and a compositor may
/// keep a hidden window's images: frames it took none for go unshown,
/// never block the session.
#[test]
fn a_scripted_session_on_wayland_is_clean_and_its_screenshot_is_the_render() {
    let err = scripted_session(Display::Wayland, "view-wayland");
    let counted = |before: &str, after: &str| -> u32 {
        err.split_once(before)
            .and_then(|(_, rest)| rest.split_once(after))
            .map_or(0, |(n, _)| n.parse().unwrap())
    };
    let (shown, unshown) = (
        counted("presented ", " frames"),
        counted(" frames (", " more not shown"),
    );
    // Six frames come before the window is minimised.
    assert!(shown >= 6 && shown + unshown == FRAMES, "{err}");
}

/// `SCRIPT` on `display`, its screenshot checked against the offline
/// render; returns what the viewer printed.
fn scripted_session(display: Display, name: &str) -> String {
    let dir = scratch_dir(name);
    std::fs::write(dir.join("session.txt"), SCRIPT).unwrap();
    let (size, photons) = (SIZE.to_string(), PHOTONS.to_string());
    let err = clean_session(
        display,
        &dir,
        "session.txt",
        &["--size", &size, "--photons", &photons],
    );
    assert!(
        err.contains(&format!("wrote shot.png ({STILL_PASSES} passes)")),
        "{err}"
    );

    // The same camera, moved as the script moved it, rendered offline.
    let mut scene = Scene::pool(LightChoice::default());
    scene.camera.drag(40.0, -12.0);
    scene.nudge_light(0, glam::Vec3::new(1.0, -1.0, 0.0));
    scene.camera.pan(10.0, 5.0);
    scene.camera.wheel(2.0);
    let settings = Settings {
        size: caustics::render::ImageSize {
            width: SIZE,
            height: SIZE,
        },
        photon_map_side: PHOTONS,
        ..Settings::default()
    };
    let frame = validated(|ctx| {
        let mut renderer = Renderer::new(ctx, &scene, &settings).unwrap();
        renderer
            .render_passes(caustics::Budget::passes(STILL_PASSES), |_| true)
            .unwrap()
    });
    let png = image::open(dir.join("shot.png")).unwrap().into_rgb8();
    assert_eq!(png.dimensions(), (SIZE, SIZE));
    assert!(
        png.as_raw() == &tone_map(&frame.radiance, 1.0),
        "the screenshot's PNG is not the render's"
    );
    let exr = image::open(dir.join("shot.exr")).unwrap().into_rgba32f();
    let rendered: Vec<f32> = frame.radiance.iter().flatten().copied().collect();
    assert!(
        exr.as_raw() == &rendered,
        "the screenshot's EXR is not the render's"
    );
    let _ = std::fs::remove_dir_all(&dir);
    err
}

/// Without a display: one line that says so and points at `render`, exit 2.
#[test]
fn without_a_display_view_says_so_in_one_line() {
    let out = caustics_command()
        .args(["view", "--size", "16", "--photons", "8"])
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert!(
        err.contains("no display") && err.contains("caustics render"),
        "{err}"
    );
}

/// A script with a line that is not an action is refused before any window.
#[test]
fn a_bad_script_is_refused_in_one_line() {
    let dir = scratch_dir("view-script");
    let script = dir.join("bad.txt");
    std::fs::write(&script, "frames 2\nspin 3\n").unwrap();
    let err = common::assert_usage_error(&["view", "--script", script.to_str().unwrap()], "line 2");
    assert!(err.contains("`spin 3`"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A right-click on simulated water drops a drop there and plays the
/// water: the session stays clean.
#[test]
fn a_click_drops_a_drop_on_simulated_water() {
    let dir = scratch_dir("view-drop");
    std::fs::write(
        dir.join("drop.txt"),
        "frames 1\ndrop 32 40\nframes 3\nquit\n",
    )
    .unwrap();
    let scene = common::scene_path("pool-rain.toml");
    let err = clean_session(
        Display::X11,
        &dir,
        "drop.txt",
        &[
            "--scene",
            scene.to_str().unwrap(),
            "--size",
            "64",
            "--photons",
            "32",
        ],
    );
    assert!(err.contains("a drop at ("), "{err}");
    assert!(err.contains("presented 4 frames"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The window's pixels, tone-mapped on the device (glsl/display.comp), are
/// `output::tone_map` of `Renderer::frame`, packed: red first or blue first,
/// for SPPM (the photon estimate added, with and without light tracing)
/// and for probabilistic PPM, within
/// one step of a byte where the device's exp and pow round otherwise.
#[test]
fn the_device_tone_maps_the_frame_as_the_host_does() {
    use caustics::gpu::{Buffer, BufferUsage, MemoryKind};
    for (estimator, splat) in [
        (caustics::render::Estimator::Sppm, caustics::Splat::Direct),
        (caustics::render::Estimator::Sppm, caustics::Splat::Off),
        (caustics::render::Estimator::Pppm, caustics::Splat::Off),
    ] {
        let settings = Settings {
            size: caustics::render::ImageSize {
                width: SIZE,
                height: SIZE,
            },
            photon_map_side: PHOTONS,
            estimator,
            splat,
            ..Settings::default()
        };
        let scene = Scene::pool(LightChoice::default());
        let (host, red_first, blue_first) = validated(|ctx| {
            let mut renderer = Renderer::new(ctx, &scene, &settings).unwrap();
            renderer.reset();
            for _ in 0..3 {
                renderer.add_pass().unwrap();
            }
            let host = tone_map(&renderer.frame().unwrap().radiance, 0.8);
            let mut packed = |blue: bool| {
                let pixels = Buffer::new(
                    ctx,
                    "pixels",
                    4 * (SIZE * SIZE) as u64,
                    BufferUsage::STORAGE | BufferUsage::TRANSFER_SRC,
                    MemoryKind::Readback,
                )
                .unwrap();
                renderer.display(&pixels, 0.8, blue).unwrap();
                pixels.read_vec::<u32>().unwrap()
            };
            (host, packed(false), packed(true))
        });
        let mut worst = 0;
        let mut differ = 0;
        for (i, (r, b)) in red_first.iter().zip(&blue_first).enumerate() {
            let (r, b) = (r.to_le_bytes(), b.to_le_bytes());
            assert_eq!(
                (r[3], [r[0], r[1], r[2]]),
                (255, [b[2], b[1], b[0]]),
                "pixel {i}"
            );
            for c in 0..3 {
                let d = (r[c] as i32 - host[3 * i + c] as i32).abs();
                worst = worst.max(d);
                differ += usize::from(d != 0);
            }
        }
        eprintln!(
            "{estimator:?} {splat:?}: {differ} of {} bytes differ, by at most {worst}",
            host.len()
        );
        assert!(worst <= 1, "{estimator:?} {splat:?}: a byte {worst} apart");
        assert!(
            differ * 1000 <= host.len(),
            "{estimator:?} {splat:?}: {differ} bytes differ"
        );
    }
}
