//! `caustics view`: a window that shows the render as it refines. Dragging
//! with the left button orbits the camera about what it looks at, with the
//! middle one pans, the wheel zooms, the arrows and Page Up / Down move the
//! first light, a right-click drops a drop on simulated water, Space plays
//! or pauses the water (`--time` runs), P writes a screenshot (PNG and
//! EXR, the same bytes `caustics render` writes for the same camera and
//! passes), Esc quits. While anything moves, each frame is
//! one pass from a new image; when still, passes accumulate, as `render
//! --seconds` does. The title shows frames a second, passes and photons.
//!
//! `--script FILE` feeds the same actions from a file, one a line (tests
//! drive the window with it under Xvfb): `frames N`, `orbit DX DY` (a drag
//! of that many pixels), `pan DX DY`, `zoom LINES` (wheel lines), `light
//! DX DY DZ` (key presses), `drop X Y` (a right-click there), `resize W H`,
//! `minimise`, `restore`, `screenshot PATH` (PATH.png and PATH.exr),
//! `quit`; `#` starts a comment. `--record F.gif` keeps every frame shown
//! and writes them as an animated GIF on quitting.

use super::render::{load_scene, parse_exposure};
use anyhow::Context as _;
use caustics::gpu::present::{Presented, Surface, Swapchain};
use caustics::gpu::{Buffer, BufferUsage, Context, ContextOptions, MemoryKind};
use caustics::output::{tone_map, ImageFormat, PendingOutput};
use caustics::render::RenderOverrides;
use caustics::scene::Camera;
use caustics::Scene;
use caustics::{LightChoice, Renderer, Settings};
use glam::Vec3;
use raw_window_handle::{HasDisplayHandle, HasWindowHandle};
use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;
use winit::application::ApplicationHandler;
use winit::dpi::PhysicalSize;
use winit::event::{ElementState, MouseButton, MouseScrollDelta, WindowEvent};
use winit::event_loop::{ActiveEventLoop, ControlFlow, EventLoop};
use winit::keyboard::{Key, NamedKey};
use winit::window::{Window, WindowId};

#[derive(clap::Args)]
pub struct ViewArgs {
    /// Scene file (TOML, see scenes/README.md); without it, the built-in pool.
    #[arg(long)]
    scene: Option<PathBuf>,
    #[command(flatten)]
    settings: RenderOverrides,
    /// The built-in pool's light (not with --scene).
    #[arg(long, value_enum, conflicts_with = "scene")]
    light: Option<LightChoice>,
    /// Exposure applied before tone mapping, > 0.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true, value_parser = parse_exposure)]
    exposure: f32,
    /// Run with the validation layer and synchronization validation; print
    /// the number of messages at the end and fail if there was any.
    #[arg(long)]
    validate: bool,
    /// Input actions from a file instead of (before) the mouse and keys.
    #[arg(long)]
    script: Option<PathBuf>,
    /// Record every frame shown into this animated GIF, written on quitting
    /// (a screen capture of the session).
    #[arg(long)]
    record: Option<PathBuf>,
}

/// A recording's frames, at most: past it the GIF would hold minutes.
const MAX_RECORDED_FRAMES: usize = 1000;

/// One input action, from the mouse and keys or from a script.
#[derive(Clone, Debug, PartialEq)]
enum Action {
    Frames(u32),
    Orbit(f32, f32),
    Pan(f32, f32),
    Zoom(f32),
    /// Key presses that move the first light (`Light::nudge`).
    Light(Vec3),
    /// A right-click at this window pixel: a drop on the simulated water.
    Drop(f64, f64),
    Resize(u32, u32),
    Minimise(bool),
    Screenshot(PathBuf),
    Quit,
}

fn parse_script(path: &Path) -> anyhow::Result<VecDeque<Action>> {
    let text = std::fs::read_to_string(path)
        .with_context(|| {
            format!(
                "--script {}: cannot be read; check the path",
                path.display()
            )
        })
        .map_err(|e| caustics::Error::InvalidSettings(format!("{e:#}")))?;
    let mut actions = VecDeque::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.split('#').next().unwrap_or("").trim();
        if line.is_empty() {
            continue;
        }
        let words: Vec<&str> = line.split_whitespace().collect();
        let number = |i: usize| {
            words
                .get(i)
                .and_then(|w| w.parse::<f32>().ok())
                .filter(|v| v.is_finite())
        };
        let count = |i: usize| words.get(i).and_then(|w| w.parse::<u32>().ok());
        let action = match (words[0], words.len()) {
            ("frames", 2) => count(1).map(Action::Frames),
            ("orbit", 3) => number(1).zip(number(2)).map(|(x, y)| Action::Orbit(x, y)),
            ("pan", 3) => number(1).zip(number(2)).map(|(x, y)| Action::Pan(x, y)),
            ("zoom", 2) => number(1).map(Action::Zoom),
            ("drop", 3) => number(1)
                .zip(number(2))
                .map(|(x, y)| Action::Drop(x as f64, y as f64)),
            ("light", 4) => number(1)
                .zip(number(2))
                .zip(number(3))
                .map(|((x, y), z)| Action::Light(Vec3::new(x, y, z))),
            ("resize", 3) => count(1)
                .zip(count(2))
                .filter(|(w, h)| (1..=16384).contains(w) && (1..=16384).contains(h))
                .map(|(w, h)| Action::Resize(w, h)),
            ("minimise", 1) => Some(Action::Minimise(true)),
            ("restore", 1) => Some(Action::Minimise(false)),
            ("screenshot", 2) => Some(Action::Screenshot(PathBuf::from(words[1]))),
            ("quit", 1) => Some(Action::Quit),
            _ => None,
        };
        let action = action.ok_or_else(|| {
            caustics::Error::InvalidSettings(format!(
                "--script {}: line {}: `{line}` is not an action; use frames N, orbit DX DY, \
                 pan DX DY, zoom LINES, light DX DY DZ, drop X Y, resize W H, minimise, restore, screenshot PATH \
                 or quit",
                path.display(),
                n + 1
            ))
        })?;
        actions.push_back(action);
    }
    Ok(actions)
}

pub fn view(args: &ViewArgs) -> anyhow::Result<ExitCode> {
    let (scene, file) = load_scene(args.scene.as_deref(), args.light)?;
    let settings = Settings::with(&args.settings.over(&file));
    settings.validate().map_err(caustics::Error::from)?;
    let script = args.script.as_deref().map(parse_script).transpose()?;
    // Ctrl-C ends the session as Esc does: outputs whole or not at all.
    super::interrupt::install(true);
    // Claimed first: an unwritable path fails now, not after the session.
    let mut record = args.record.as_deref().map(PendingOutput::gif).transpose()?;
    let event_loop = EventLoop::new().map_err(|e| {
        caustics::Error::InvalidSettings(format!(
            "no display to open a window on ({e}); set DISPLAY or WAYLAND_DISPLAY, or render \
             offline with `caustics render`"
        ))
    })?;
    let display = event_loop
        .display_handle()
        .context("the display's handle")?
        .as_raw();
    let ctx = Context::new(&ContextOptions {
        validation: args.validate,
        presentation: Some(display),
        ..Default::default()
    })?;
    let log = ctx.validation_log();
    let renderer = Renderer::new(&ctx, &scene, &settings)?;
    let mut viewer = Viewer {
        ctx,
        renderer,
        scene: scene.clone(),
        camera: scene.camera.clone(),
        settings,
        exposure: args.exposure,
        script,
        waiting_frames: 0,
        window: None,
        swapchain: None,
        pixels: None,
        stale: false,
        minimised: false,
        moved: false,
        playing: false,
        time: 0.0,
        last_frame: Instant::now(),
        drag: None,
        cursor: None,
        presented: 0,
        skipped: 0,
        first_shown: None,
        recorded: record.as_ref().map(|_| Vec::new()),
        error: None,
    };
    viewer.time = viewer.settings.time;
    event_loop.set_control_flow(ControlFlow::Poll);
    event_loop
        .run_app(&mut viewer)
        .context("the window's event loop")?;
    let Viewer {
        ctx,
        renderer,
        swapchain,
        pixels,
        window,
        error,
        presented,
        skipped,
        first_shown,
        recorded,
        settings,
        ..
    } = viewer;
    // The swapchain before its window, the device last, so that leak
    // reports count below.
    drop(swapchain);
    drop(pixels);
    drop(window);
    drop(renderer);
    drop(ctx);
    if let Some(e) = error {
        return Err(e);
    }
    if let (Some(mut out), Some(frames)) = (record.take(), recorded) {
        let size = settings.size;
        // The frame rate the session had, at least 20 ms a frame (GIF's 2 cs).
        let delay = (mean_frame_ms(first_shown, presented + skipped) as u32).max(20);
        out.write_gif(size.width, size.height, &frames, delay)?;
        out.commit()?;
        eprintln!(
            "wrote {} ({} frames)",
            args.record.as_ref().expect("recording").display(),
            frames.len()
        );
    }
    let unshown = if skipped > 0 {
        format!(" ({skipped} more not shown: the window took no image)")
    } else {
        String::new()
    };
    eprintln!(
        "presented {presented} frames{unshown}, {:.1} ms a frame after the first",
        mean_frame_ms(first_shown, presented + skipped)
    );
    Ok(super::validation_verdict(args.validate, &log))
}

/// The mean time a frame took from the first shown on, ms.
fn mean_frame_ms(first_shown: Option<Instant>, presented: u64) -> f64 {
    first_shown.map_or(0.0, |t| {
        t.elapsed().as_secs_f64() * 1e3 / presented.saturating_sub(1).max(1) as f64
    })
}

struct Viewer {
    ctx: Arc<Context>,
    renderer: Renderer,
    /// The scene as it stands: its lights where the keys have moved them.
    scene: Scene,
    camera: Camera,
    settings: Settings,
    exposure: f32,
    script: Option<VecDeque<Action>>,
    /// Frames a script's `frames N` still waits for.
    waiting_frames: u32,
    swapchain: Option<Swapchain>,
    /// The frame as the window's pixels, packed on the device.
    pixels: Option<Buffer>,
    window: Option<Arc<Window>>,
    /// The window changed size: the swapchain is remade before a frame.
    stale: bool,
    minimised: bool,
    /// The camera or the water moved since the last frame: a new image.
    moved: bool,
    playing: bool,
    /// The water's time, s.
    time: f32,
    last_frame: Instant,
    /// While the left (orbit) or middle (pan) button is down: which, and
    /// the cursor's last position.
    drag: Option<(MouseButton, f64, f64)>,
    /// The cursor's last position in the window.
    cursor: Option<(f64, f64)>,
    presented: u64,
    /// Frames rendered while the window took no image (hidden).
    skipped: u64,
    /// When the first frame was shown: the mean frame time counts from it.
    first_shown: Option<Instant>,
    /// With `--record`: every frame shown, tone-mapped RGB.
    recorded: Option<Vec<Vec<u8>>>,
    /// What stopped the loop, reported once it has returned.
    error: Option<anyhow::Error>,
}

impl Viewer {
    fn fail(&mut self, event_loop: &ActiveEventLoop, e: anyhow::Error) {
        self.error.get_or_insert(e);
        event_loop.exit();
    }

    fn act(&mut self, event_loop: &ActiveEventLoop, action: Action) -> anyhow::Result<()> {
        match action {
            Action::Frames(n) => self.waiting_frames = n,
            Action::Orbit(dx, dy) => {
                self.camera.drag(dx, dy);
                self.moved = true;
            }
            Action::Pan(dx, dy) => {
                self.camera.pan(dx, dy);
                self.moved = true;
            }
            Action::Zoom(lines) => {
                self.camera.wheel(lines);
                self.moved = true;
            }
            Action::Light(steps) => {
                self.scene.nudge_light(0, steps);
                self.renderer.set_lights(&self.scene)?;
                self.moved = true;
            }
            Action::Drop(x, y) => self.drop_at(x, y),
            Action::Resize(w, h) => {
                if let Some(window) = &self.window {
                    let _ = window.request_inner_size(PhysicalSize::new(w, h));
                }
            }
            Action::Minimise(on) => {
                if let Some(window) = &self.window {
                    window.set_minimized(on);
                }
            }
            Action::Screenshot(path) => self.screenshot(&path)?,
            Action::Quit => event_loop.exit(),
        }
        Ok(())
    }

    /// A drop where the camera ray through window pixel (x, y) meets the
    /// water's rest plane, if the scene simulates its water; the water
    /// plays from then on.
    fn drop_at(&mut self, x: f64, y: f64) {
        let Some(water) = self.scene.water.as_ref() else {
            return;
        };
        let Some(window) = &self.window else {
            return;
        };
        // The image sits centred in the window.
        let size = self.settings.size;
        let inner = window.inner_size();
        let px = x - (inner.width as f64 - size.width as f64) / 2.0;
        let py = y - (inner.height as f64 - size.height as f64) / 2.0;
        if px < 0.0 || py < 0.0 || px >= size.width as f64 || py >= size.height as f64 {
            return;
        }
        let (origin, d) = caustics::reference::camera_ray(
            self.renderer.gpu_scene(),
            px as u32,
            py as u32,
            size.width,
            size.height,
        );
        let t = (water.rest_height - origin.z) / d.z;
        let at = (origin + t * d).truncate();
        let inside = t > 0.0 && at.cmpge(water.min).all() && at.cmple(water.max).all();
        if let (true, Some(sim)) = (inside, self.renderer.water_sim_mut()) {
            let drop = sim.add_drop(at);
            eprintln!(
                "a drop at ({:.3}, {:.3}) m, t = {:.3} s",
                at.x, at.y, drop.time
            );
            self.playing = true;
        }
    }

    /// The cursor moved to (x, y): with the left button down an orbit,
    /// with the middle one a pan.
    fn dragged(&mut self, event_loop: &ActiveEventLoop, x: f64, y: f64) -> anyhow::Result<()> {
        let Some((button, from_x, from_y)) = self.drag else {
            return Ok(());
        };
        self.drag = Some((button, x, y));
        if from_x.is_nan() {
            return Ok(());
        }
        let (dx, dy) = ((x - from_x) as f32, (y - from_y) as f32);
        let action = if button == MouseButton::Middle {
            Action::Pan(dx, dy)
        } else {
            Action::Orbit(dx, dy)
        };
        self.act(event_loop, action)
    }

    /// PATH.png and PATH.exr of the image as it stands, written as `render`
    /// writes them.
    fn screenshot(&self, path: &Path) -> anyhow::Result<()> {
        let frame = self.renderer.frame()?;
        super::render::ensure_finite(&frame)?;
        let mut written = Vec::new();
        for (extension, format) in [("png", ImageFormat::Png), ("exr", ImageFormat::Exr)] {
            let target = path.with_extension(extension);
            let mut out = PendingOutput::new(&target)?;
            out.write_image(
                format,
                frame.width,
                frame.height,
                &frame.radiance,
                self.exposure,
            )?;
            written.push((out, target));
        }
        for (out, target) in written {
            out.commit()?;
            eprintln!(
                "wrote {} ({} passes)",
                target.display(),
                frame.stats.progressive.passes
            );
        }
        Ok(())
    }

    /// One frame: a pass (from a new image if anything moved), shown.
    fn frame(&mut self) -> anyhow::Result<()> {
        let now = Instant::now();
        let dt = now.duration_since(self.last_frame).as_secs_f32();
        self.last_frame = now;
        if self.playing {
            self.time += dt;
            self.renderer.set_time(self.time)?;
            self.moved = true;
        }
        if self.moved || self.renderer.passes() == 0 {
            self.renderer.set_camera(&self.camera)?;
            self.renderer.reset();
            self.moved = false;
        }
        let report = self.renderer.add_pass()?;
        if self.minimised {
            return Ok(());
        }
        let window = self.window.clone().expect("a window before frames");
        if self.stale || self.swapchain.is_none() {
            let size = window.inner_size();
            match self.swapchain.as_mut() {
                Some(swapchain) => {
                    if !swapchain.resize(size.width, size.height)? {
                        self.swapchain = None;
                    }
                }
                None => {
                    // SAFETY: the window outlives the swapchain (dropped first).
                    let surface = unsafe {
                        Surface::new(
                            &self.ctx,
                            window.display_handle()?.as_raw(),
                            window.window_handle()?.as_raw(),
                        )
                    }?;
                    self.swapchain = Swapchain::new(surface, size.width, size.height)?;
                }
            }
            self.stale = false;
        }
        let Some(swapchain) = self.swapchain.as_mut() else {
            return Ok(());
        };
        let size = self.settings.size;
        let pixels = match self.pixels.take() {
            Some(p) => p,
            None => Buffer::new(
                &self.ctx,
                "window pixels",
                4 * size.width as u64 * size.height as u64,
                BufferUsage::STORAGE | BufferUsage::TRANSFER_SRC,
                MemoryKind::DeviceLocal,
            )?,
        };
        let pixels = &*self.pixels.insert(pixels);
        self.renderer
            .display(pixels, self.exposure, swapchain.blue_first())?;
        if let Some(frames) = self
            .recorded
            .as_mut()
            .filter(|f| f.len() < MAX_RECORDED_FRAMES)
        {
            frames.push(tone_map(&self.renderer.frame()?.radiance, self.exposure));
        }
        match swapchain.present(pixels, size.width, size.height)? {
            Presented::Shown => {
                self.presented += 1;
                self.first_shown.get_or_insert_with(Instant::now);
            }
            Presented::Stale => self.stale = true,
            Presented::Skipped => self.skipped += 1,
        }
        window.set_title(&format!(
            "caustics: {:.1} fps, {} passes, {:.1} M photons",
            1.0 / dt.max(1e-6),
            report.passes,
            report.photons_emitted as f64 / 1e6
        ));
        Ok(())
    }
}

impl ApplicationHandler for Viewer {
    fn resumed(&mut self, event_loop: &ActiveEventLoop) {
        if self.window.is_some() {
            return;
        }
        let size = self.settings.size;
        let attributes = Window::default_attributes()
            .with_title("caustics")
            .with_inner_size(PhysicalSize::new(size.width, size.height));
        match event_loop.create_window(attributes) {
            Ok(window) => self.window = Some(Arc::new(window)),
            Err(e) => self.fail(event_loop, anyhow::anyhow!("cannot open a window: {e}")),
        }
    }

    fn window_event(&mut self, event_loop: &ActiveEventLoop, _: WindowId, event: WindowEvent) {
        let result = match event {
            WindowEvent::CloseRequested => {
                event_loop.exit();
                Ok(())
            }
            WindowEvent::Resized(size) => {
                self.minimised = size.width == 0 || size.height == 0;
                self.stale = true;
                Ok(())
            }
            WindowEvent::Occluded(hidden) => {
                self.minimised = hidden;
                self.stale = true;
                Ok(())
            }
            WindowEvent::KeyboardInput { event, .. } if event.state == ElementState::Pressed => {
                match event.logical_key {
                    Key::Named(NamedKey::Escape) => self.act(event_loop, Action::Quit),
                    Key::Named(NamedKey::Space) => {
                        self.playing = !self.playing;
                        Ok(())
                    }
                    Key::Named(key) => match light_key(key) {
                        Some(steps) => self.act(event_loop, Action::Light(steps)),
                        None => Ok(()),
                    },
                    Key::Character(c) if c.eq_ignore_ascii_case("p") => {
                        let name = format!("caustics-view-{}", std::process::id());
                        self.act(event_loop, Action::Screenshot(PathBuf::from(name)))
                    }
                    _ => Ok(()),
                }
            }
            WindowEvent::MouseInput {
                state,
                button: button @ (MouseButton::Left | MouseButton::Middle),
                ..
            } => {
                if state == ElementState::Released {
                    self.drag = None;
                } else {
                    let (x, y) = self.cursor.unwrap_or((f64::NAN, f64::NAN));
                    self.drag = Some((button, x, y));
                }
                Ok(())
            }
            WindowEvent::MouseInput {
                state: ElementState::Pressed,
                button: MouseButton::Right,
                ..
            } => {
                if let Some((x, y)) = self.cursor {
                    self.act(event_loop, Action::Drop(x, y))
                } else {
                    Ok(())
                }
            }
            WindowEvent::CursorMoved { position, .. } => {
                self.cursor = Some((position.x, position.y));
                self.dragged(event_loop, position.x, position.y)
            }
            WindowEvent::MouseWheel { delta, .. } => {
                let lines = match delta {
                    MouseScrollDelta::LineDelta(_, y) => y,
                    MouseScrollDelta::PixelDelta(p) => p.y as f32 / 40.0,
                };
                self.act(event_loop, Action::Zoom(lines))
            }
            _ => Ok(()),
        };
        if let Err(e) = result {
            self.fail(event_loop, e);
        }
    }

    fn about_to_wait(&mut self, event_loop: &ActiveEventLoop) {
        if self.window.is_none() || self.error.is_some() {
            return;
        }
        // A script's next actions, up to the next frames to wait for.
        while self.waiting_frames == 0 {
            let Some(action) = self.script.as_mut().and_then(VecDeque::pop_front) else {
                break;
            };
            let quit = action == Action::Quit;
            if let Err(e) = self.act(event_loop, action) {
                return self.fail(event_loop, e);
            }
            if quit {
                return;
            }
        }
        if let Err(e) = self.frame() {
            return self.fail(event_loop, e);
        }
        self.waiting_frames = self.waiting_frames.saturating_sub(1);
        if self.script.as_ref().is_some_and(VecDeque::is_empty) && self.waiting_frames == 0 {
            // A script that ends without `quit` leaves the window to the user.
            self.script = None;
        }
        if super::interrupt::requested() {
            event_loop.exit();
        }
    }
}

/// The arrows move the first light along x and y (a sun's azimuth and
/// elevation), Page Up and Page Down along z.
fn light_key(key: NamedKey) -> Option<Vec3> {
    Some(match key {
        NamedKey::ArrowLeft => Vec3::NEG_X,
        NamedKey::ArrowRight => Vec3::X,
        NamedKey::ArrowDown => Vec3::NEG_Y,
        NamedKey::ArrowUp => Vec3::Y,
        NamedKey::PageDown => Vec3::NEG_Z,
        NamedKey::PageUp => Vec3::Z,
        _ => return None,
    })
}
