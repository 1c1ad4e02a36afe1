//! `caustics render`: a scene (built in or a file) and settings (flags over
//! the file's `[render]` section over the defaults) to one image.

use super::interrupt;
use caustics::gpu::{Context, ContextOptions};
use caustics::limits::quoted;
use caustics::output::PendingOutput;
use caustics::render::film::Film;
use caustics::render::Part;
use caustics::render::{Frame, RenderOverrides};
use caustics::{Budget, LightChoice, Renderer, Scene, Settings};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Instant;

#[derive(clap::Args)]
pub struct RenderArgs {
    /// Output image: .png (tone-mapped sRGB) or .exr (linear float); for
    /// animate, a numbered sequence such as frames/pool_%04d.png.
    #[arg(long)]
    pub(super) out: PathBuf,
    /// Scene file (TOML, see scenes/README.md); without it, the built-in pool.
    #[arg(long)]
    scene: Option<PathBuf>,
    #[command(flatten)]
    pub(super) settings: RenderOverrides,
    /// The built-in pool's light (not with --scene).
    #[arg(long, value_enum, conflicts_with = "scene")]
    light: Option<LightChoice>,
    /// Exposure applied before tone mapping (PNG only), > 0.
    #[arg(long, default_value_t = 1.0, allow_negative_numbers = true, value_parser = parse_exposure)]
    pub(super) exposure: f32,
    /// Run with the validation layer and synchronization validation; print
    /// the number of messages and fail if there was any.
    #[arg(long)]
    pub(super) validate: bool,
    /// Write the frame's statistics and timings as JSON.
    #[arg(long)]
    pub(super) stats: Option<PathBuf>,
    /// Progressive rendering: the number of passes, each a fresh photon map
    /// and camera sample per pixel, gathered with a shrinking radius; the
    /// image is their mean [default: 1, or as many as --seconds allows].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub(super) passes: Option<u32>,
    /// Progressive rendering: stop before a pass would end later than this
    /// many seconds after the start (with --passes: whichever comes first).
    #[arg(long, value_parser = parse_seconds)]
    pub(super) seconds: Option<f64>,
    /// Rewrite the output every this many seconds while passes go on.
    #[arg(long, value_parser = parse_seconds)]
    pub(super) snapshot_every: Option<f64>,
    /// No progress bar.
    #[arg(long)]
    pub(super) quiet: bool,
    /// Also write the film: the running sums and the passes they hold, to
    /// resume the render later (`--resume`); at the end and with every
    /// snapshot.
    #[arg(long)]
    pub(super) film: Option<PathBuf>,
    /// Continue the render a film holds (written by --film, with the same
    /// scene and flags): --passes / --seconds are this run's, the image is
    /// the mean of all the passes, and the film is written back (to --film
    /// if given).
    #[arg(long)]
    pub(super) resume: Option<PathBuf>,
    /// Render the K-th of N interleaved subsets of the passes (passes K − 1,
    /// K − 1 + N, …), e.g. a farm's task index; `caustics merge` adds the
    /// parts' films.
    #[arg(long, value_parser = parse_part)]
    pub(super) part: Option<Part>,
}

/// Two whole numbers either side of `separator` (`3/8`, `60..119`).
pub(super) fn parse_pair(s: &str, separator: &str) -> Option<(u32, u32)> {
    let (a, b) = s.split_once(separator)?;
    Some((a.trim().parse().ok()?, b.trim().parse().ok()?))
}

/// `K/N`, 1 ≤ K ≤ N ≤ 1000000.
pub fn parse_part(s: &str) -> Result<Part, String> {
    let refuse = || {
        format!(
            "{} is not a part; use K/N with 1 <= K <= N <= 1000000, e.g. 3/8",
            caustics::limits::quoted(s)
        )
    };
    let (k, n) = parse_pair(s, "/").ok_or_else(refuse)?;
    if k == 0 || k > n || n > 1_000_000 {
        return Err(refuse());
    }
    Ok(Part {
        index: k - 1,
        count: n,
    })
}

/// The most photons `--passes` may ask one command to trace (2^40, about
/// a day and a half on lavapipe: docs/limits.md). A longer render is asked
/// by `--seconds`, which bounds it by time instead.
pub(super) const MAX_PHOTONS_ASKED: f64 = 1_099_511_627_776.0;

impl RenderArgs {
    /// --passes and --seconds, whichever ends first; one pass without either.
    pub(super) fn budget(&self) -> Budget {
        Budget {
            passes: self.passes.or(self.seconds.is_none().then_some(1)),
            seconds: self.seconds,
        }
    }

    /// Fails when `frames` renders of --passes passes (with no --seconds to
    /// end them sooner) would trace more than MAX_PHOTONS_ASKED photons.
    pub(super) fn check_photon_work(&self, settings: &Settings, frames: u32) -> anyhow::Result<()> {
        let (Some(passes), None) = (self.passes, self.seconds) else {
            return Ok(());
        };
        let photons = settings.photon_count() as f64 * passes as f64 * frames as f64;
        if photons <= MAX_PHOTONS_ASKED {
            return Ok(());
        }
        Err(caustics::Error::InvalidSettings(format!(
            "--passes {passes} of {} photons{} is {photons:.2e} photons, more than the \
             {MAX_PHOTONS_ASKED:.2e} one command may ask for (about a day and a half on \
             lavapipe); give fewer --passes, or --seconds to bound the render by time",
            settings.photon_count(),
            if frames > 1 {
                format!(" for {frames} frames")
            } else {
                String::new()
            }
        ))
        .into())
    }
}

pub fn parse_exposure(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(x) if x > 0.0 && x <= 1.0e6 => Ok(x),
        _ => Err(format!(
            "{} is not a valid exposure; use a positive number up to 1000000, e.g. 1.5",
            quoted(s)
        )),
    }
}

pub fn parse_seconds(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(t) if t > 0.0 && t <= 1.0e9 => Ok(t),
        _ => Err(format!(
            "{} is not a duration; use a positive number of seconds",
            quoted(s)
        )),
    }
}

/// A scene file, or the built-in pool under the chosen light, and the
/// settings its `[render]` section gives.
pub fn load_scene(
    path: Option<&Path>,
    light: Option<LightChoice>,
) -> Result<(Scene, RenderOverrides), caustics::Error> {
    Ok(match path {
        Some(path) => {
            let loaded = caustics::scene::file::load(path)?;
            (loaded.scene, loaded.render)
        }
        None => (
            Scene::pool(light.unwrap_or_default()),
            RenderOverrides::default(),
        ),
    })
}

/// The scene and the settings: flags over the scene file's `[render]`
/// section over the defaults.
pub(super) fn scene_and_settings(args: &RenderArgs) -> anyhow::Result<(Scene, Settings)> {
    let (scene, file) = load_scene(args.scene.as_deref(), args.light)?;
    let settings = Settings::with(&args.settings.over(&file));
    settings.validate().map_err(caustics::Error::from)?;
    Ok((scene, settings))
}

pub fn render(args: &RenderArgs) -> anyhow::Result<ExitCode> {
    let start = Instant::now();
    let (scene, settings) = scene_and_settings(args)?;
    args.check_photon_work(&settings, 1)?;
    interrupt::install(true);
    // Claim the outputs first: an unwritable path fails now, not after the render.
    let resumed = args.resume.as_deref().map(read_film).transpose()?;
    let (mut image_out, format) = PendingOutput::image(&args.out)?;
    let mut stats_out = args.stats.as_deref().map(PendingOutput::new).transpose()?;
    let film_target = args.film.as_deref().or(args.resume.as_deref());
    let mut film_out = film_target.map(PendingOutput::new).transpose()?;
    let claimed: Vec<&PendingOutput> = std::iter::once(&image_out)
        .chain(&stats_out)
        .chain(&film_out)
        .collect();
    PendingOutput::check_distinct(&claimed)?;

    let ctx = Context::new(&ContextOptions {
        validation: args.validate,
        ..Default::default()
    })?;
    let log = ctx.validation_log();
    let mut outputs = Outputs {
        image: &mut image_out,
        film: film_out.as_mut(),
    };
    let (frame, film, interrupted) = render_passes(
        args,
        &ctx,
        (&scene, &settings),
        resumed.as_ref(),
        start,
        &mut outputs,
    )?;
    drop(ctx); // Destroy the device now, so leak reports are counted below.
    ensure_finite(&frame)?;

    // Both outputs written before either lands.
    image_out.write_image(
        format,
        frame.width,
        frame.height,
        &frame.radiance,
        args.exposure,
    )?;
    if let Some(out) = stats_out.as_mut() {
        out.write(&serde_json::to_vec_pretty(&frame.stats)?)?;
    }
    if let (Some(out), Some(film)) = (film_out.as_mut(), &film) {
        out.write(film)?;
    }
    image_out.commit()?;
    if let Some(out) = stats_out {
        out.commit()?;
    }
    if let Some(out) = film_out {
        out.commit()?;
    }
    eprintln!("{}", frame.stats);
    let passes = frame.stats.progressive.passes;
    if interrupted {
        eprintln!(
            "interrupted: wrote {} ({passes} pass{})",
            args.out.display(),
            if passes == 1 { "" } else { "es" }
        );
        return Ok(ExitCode::from(130));
    }
    eprintln!("wrote {}", args.out.display());
    Ok(super::validation_verdict(args.validate, &log))
}

/// The outputs a snapshot rewrites.
struct Outputs<'a> {
    image: &'a mut PendingOutput,
    film: Option<&'a mut PendingOutput>,
}

/// A film file, read and checked (not yet against the render: `resume`).
pub(super) fn read_film(path: &Path) -> anyhow::Result<Film> {
    let name = format!("the film {}", path.display());
    caustics::files::check_input(path)
        .map_err(|why| caustics::Error::InvalidSettings(format!("{name} {why}")))?;
    let bytes = std::fs::read(path).map_err(|e| {
        caustics::Error::InvalidSettings(format!("{name} cannot be read ({e}); check the path"))
    })?;
    Ok(Film::from_bytes(&bytes, &name)?)
}

/// Passes until the budget or an interrupt ends them (the bool:
/// interrupted), from a film's if one is resumed, with a snapshot into the
/// outputs every `--snapshot-every` seconds; the film's bytes too when one
/// is written.
fn render_passes(
    args: &RenderArgs,
    ctx: &Arc<Context>,
    (scene, settings): (&Scene, &Settings),
    resumed: Option<&Film>,
    start: Instant,
    outputs: &mut Outputs<'_>,
) -> anyhow::Result<(Frame, Option<Vec<u8>>, bool)> {
    let budget = args.budget();
    let simulating = simulation_spinner(scene, settings.time, args.quiet);
    let mut renderer = Renderer::new(ctx, scene, settings)?;
    simulating.finish_and_clear();
    let bar = ProgressBar::new(&budget, settings.photon_count(), args.quiet);
    let mut last_snapshot = Instant::now();
    let mut interrupted = false;
    match resumed {
        Some(film) => {
            if args.part.is_some_and(|p| p != film.header.part) {
                return Err(caustics::Error::InvalidSettings(format!(
                    "--part {}/{} is not the film's part ({}/{}); leave out --part to resume it",
                    args.part.map_or(0, |p| p.index + 1),
                    args.part.map_or(0, |p| p.count),
                    film.header.part.index + 1,
                    film.header.part.count
                ))
                .into());
            }
            renderer.resume(scene, film)?
        }
        None => {
            renderer.set_part(args.part.unwrap_or(Part::WHOLE));
            renderer.reset()
        }
    }
    // The budget is this run's: passes added to the film's.
    let first = renderer.passes();
    while budget.allows_another(
        renderer.passes() - first,
        start.elapsed().as_secs_f64(),
        renderer.next_pass_seconds(),
    ) {
        let report = renderer.add_pass()?;
        bar.update(&report, start.elapsed().as_secs_f64());
        if interrupt::requested() {
            interrupted = true;
            break;
        }
        if args
            .snapshot_every
            .is_some_and(|s| last_snapshot.elapsed().as_secs_f64() >= s)
        {
            let (frame, film) = frame_and_film(&renderer, scene, outputs.film.is_some())?;
            snapshot(args, &frame, film.as_deref(), outputs)?;
            last_snapshot = Instant::now();
        }
    }
    bar.finish();
    let (frame, film) = frame_and_film(&renderer, scene, outputs.film.is_some())?;
    Ok((frame, film, interrupted))
}

/// The mean of the passes so far, and the film's bytes when one is
/// written (one readback for both).
fn frame_and_film(
    renderer: &Renderer,
    scene: &Scene,
    with_film: bool,
) -> anyhow::Result<(Frame, Option<Vec<u8>>)> {
    if !with_film {
        return Ok((renderer.frame()?, None));
    }
    let (frame, film) = renderer.frame_and_film(scene)?;
    Ok((frame, Some(film.to_bytes())))
}

/// The mean so far written to the output, and a fresh temporary claimed
/// for the next.
/// (The signal handler knows each temporary before it exists:
/// `interrupt::install`.) A snapshot with a value that is not finite is not
/// written, as the final image would not be.
fn snapshot(
    args: &RenderArgs,
    frame: &Frame,
    film: Option<&[u8]>,
    outputs: &mut Outputs<'_>,
) -> anyhow::Result<()> {
    ensure_finite(frame)?;
    let (next, format) = PendingOutput::image(&args.out)?;
    let done = std::mem::replace(&mut *outputs.image, next);
    done.commit_image(
        format,
        frame.width,
        frame.height,
        &frame.radiance,
        args.exposure,
    )?;
    if let (Some(out), Some(bytes)) = (outputs.film.as_deref_mut(), film) {
        let next = PendingOutput::new(out.path())?;
        let mut done = std::mem::replace(out, next);
        done.write(bytes)?;
        done.commit()?;
    }
    Ok(())
}

/// Node updates past which the water's simulation before the first pass is
/// long enough (tens of seconds on lavapipe) to show a spinner for.
const LONG_SIMULATION: f64 = 1.0e9;

/// A spinner with the elapsed time while `Renderer::new` steps a long
/// simulation to `time` (it reports no steps; the work is known up front).
pub(super) fn simulation_spinner(scene: &Scene, time: f32, quiet: bool) -> indicatif::ProgressBar {
    let work = scene.water.as_ref().and_then(|w| {
        let sim = w.simulation.as_ref()?;
        sim.work_between(w, time.min(0.0), time).ok()
    });
    let Some(work) = work.filter(|w| w.total() > LONG_SIMULATION && !quiet) else {
        return indicatif::ProgressBar::hidden();
    };
    let spinner =
        indicatif::ProgressBar::with_draw_target(None, indicatif::ProgressDrawTarget::stderr());
    spinner.set_style(
        indicatif::ProgressStyle::with_template("{spinner} {elapsed_precise} {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_spinner()),
    );
    spinner.set_message(format!(
        "simulating the water to t = {time} s: {:.2e} steps of {} nodes, {} drops",
        work.steps, work.nodes, work.drops
    ));
    spinner.enable_steady_tick(std::time::Duration::from_millis(200));
    spinner
}

/// Every accepted input should render finite values: one that does not is a
/// bug, and no file is better than one with holes.
pub(super) fn ensure_finite(frame: &Frame) -> anyhow::Result<()> {
    let non_finite = frame
        .radiance
        .iter()
        .filter(|p| !p.iter().all(|c| c.is_finite()))
        .count();
    if non_finite > 0 {
        anyhow::bail!(
            "the render has {non_finite} pixel(s) that are not finite numbers, so nothing was \
             written; please report this with the scene and flags"
        );
    }
    Ok(())
}

/// Passes done, photons traced, their rate, elapsed and remaining time, on
/// stderr (indicatif draws nothing where stderr is not a terminal).
struct ProgressBar {
    bar: indicatif::ProgressBar,
    budget: Budget,
    photons_per_pass: u64,
}

impl ProgressBar {
    fn new(budget: &Budget, photons_per_pass: u64, quiet: bool) -> Self {
        // The bar's length: passes, or with a time budget alone, tenths of
        // a second.
        let length = match (budget.passes, budget.seconds) {
            (Some(n), _) => n as u64,
            (None, Some(s)) => (s * 10.0).ceil() as u64,
            (None, None) => 1,
        };
        let bar = if quiet {
            indicatif::ProgressBar::hidden()
        } else {
            indicatif::ProgressBar::with_draw_target(
                Some(length),
                indicatif::ProgressDrawTarget::stderr(),
            )
        };
        bar.set_style(
            indicatif::ProgressStyle::with_template("{bar:30} {msg}").expect("a valid template"),
        );
        Self {
            bar,
            budget: *budget,
            photons_per_pass,
        }
    }

    fn update(&self, report: &caustics::render::PassReport, elapsed_s: f64) {
        let pass_s = report.elapsed_ms / 1e3 / report.passes as f64;
        let remaining_s = match (self.budget.passes, self.budget.seconds) {
            (Some(n), seconds) => {
                let by_passes = n.saturating_sub(report.passes) as f64 * pass_s;
                seconds.map_or(by_passes, |s| by_passes.min((s - elapsed_s).max(0.0)))
            }
            (None, Some(s)) => (s - elapsed_s).max(0.0),
            (None, None) => 0.0,
        };
        let position = match (self.budget.passes, self.budget.seconds) {
            (Some(_), _) => report.passes as u64,
            _ => (elapsed_s * 10.0) as u64,
        };
        self.bar.set_position(position);
        let photons = report.photons_emitted;
        self.bar.set_message(format!(
            "{} passes, {:.1} M photons, {:.1} M photons/s, {:.1} s elapsed, {:.1} s left",
            report.passes,
            photons as f64 / 1e6,
            self.photons_per_pass as f64 / pass_s.max(1e-9) / 1e6,
            elapsed_s,
            remaining_s
        ));
    }

    fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
