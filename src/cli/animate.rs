//! `caustics animate`: frames at a given rate to a numbered PNG or EXR
//! sequence (and optionally an animated GIF), the water moved between them
//! (the sines' phases, or the simulation stepped). Every frame traces the
//! same photon sequence unless `--fresh-seeds`, so what is still does not
//! flicker. Ctrl-C keeps the frames written.

use super::interrupt;
use super::render::{ensure_finite, scene_and_settings, RenderArgs};
use caustics::gpu::{Context, ContextOptions};
use caustics::output::{tone_map, ImageFormat, PendingOutput};
use caustics::render::{Frame, MAX_TIME};
use caustics::{Budget, Renderer};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct AnimateArgs {
    /// Frames to render.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=100_000))]
    frames: u32,
    /// Frames per second of scene time: frame i shows time + i / fps.
    #[arg(long, default_value_t = 24.0, value_parser = parse_fps)]
    fps: f64,
    /// A new seed in every frame (seed + frame): the caustics' noise changes
    /// from frame to frame (flicker), as independent renders would.
    #[arg(long)]
    fresh_seeds: bool,
    /// Also write the frames as one looping animated GIF (tone-mapped).
    #[arg(long)]
    gif: Option<PathBuf>,
    /// Also encode the frames as a video with ffmpeg (which must be on the
    /// PATH), e.g. pool.mp4; the container and codec follow ffmpeg's
    /// defaults for the extension.
    #[arg(long)]
    video: Option<PathBuf>,
    /// Only frames A to B of the --frames (counted from 0, both included),
    /// each the same bit for bit as in a run of them all: a farm's share of
    /// an animation (docs/farm.md).
    #[arg(long, value_parser = parse_frame_range)]
    only: Option<(u32, u32)>,
    #[command(flatten)]
    render: RenderArgs,
}

/// `A..B` with A <= B.
fn parse_frame_range(s: &str) -> Result<(u32, u32), String> {
    let refuse = || {
        format!(
            "{} is not a frame range; use A..B with A <= B, frames counted from 0, e.g. 60..119",
            caustics::limits::quoted(s)
        )
    };
    let (a, b) = super::render::parse_pair(s, "..").ok_or_else(refuse)?;
    if a > b {
        return Err(refuse());
    }
    Ok((a, b))
}

fn parse_fps(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v.is_finite() && (0.001..=10_000.0).contains(&v) => Ok(v),
        _ => Err(format!(
            "{} is not a frame rate; use frames per second from 0.001 to 10000, e.g. 24",
            caustics::limits::quoted(s)
        )),
    }
}

/// A numbered output path: exactly one `%d` or `%0Nd` in the file name.
struct Sequence {
    before: String,
    width: usize,
    after: String,
}

impl Sequence {
    fn parse(pattern: &Path) -> anyhow::Result<Self> {
        let text = pattern.to_str().ok_or_else(|| {
            caustics::Error::InvalidSettings(format!(
                "{} is not valid UTF-8; give --out as a UTF-8 path",
                pattern.display()
            ))
        })?;
        let refuse = || {
            caustics::Error::InvalidSettings(format!(
                "--out {text:?} needs one frame number such as %04d in its name, \
                 e.g. frames/pool_%04d.png"
            ))
        };
        let start = text.find('%').ok_or_else(refuse)?;
        let rest = &text[start + 1..];
        let digits: String = rest.chars().take_while(|c| c.is_ascii_digit()).collect();
        if !rest[digits.len()..].starts_with('d') || rest[digits.len() + 1..].contains('%') {
            return Err(refuse().into());
        }
        let width = if digits.is_empty() {
            0
        } else {
            digits
                .parse::<usize>()
                .ok()
                .filter(|w| *w <= 9)
                .ok_or_else(refuse)?
        };
        Ok(Self {
            before: text[..start].to_string(),
            width,
            after: rest[digits.len() + 1..].to_string(),
        })
    }

    fn path(&self, frame: u32) -> PathBuf {
        PathBuf::from(format!(
            "{}{frame:0width$}{}",
            self.before,
            self.after,
            width = self.width
        ))
    }
}

pub fn animate(args: &AnimateArgs) -> anyhow::Result<ExitCode> {
    let r = &args.render;
    let sequence = Sequence::parse(&r.out)?;
    if r.stats.is_some()
        || r.snapshot_every.is_some()
        || r.film.is_some()
        || r.resume.is_some()
        || r.part.is_some()
    {
        return Err(caustics::Error::InvalidSettings(
            "animate writes frames only: leave out --stats, --snapshot-every, --film, --resume \
             and --part"
                .into(),
        )
        .into());
    }
    let (scene, settings) = scene_and_settings(r)?;
    let (first_frame, last_frame) = args.only.unwrap_or((0, args.frames - 1));
    if last_frame >= args.frames {
        return Err(caustics::Error::InvalidSettings(format!(
            "--only {first_frame}..{last_frame} is past the last of --frames {} (frame {}); \
             give a range within it",
            args.frames,
            args.frames - 1
        ))
        .into());
    }
    if args.only.is_some() && (args.gif.is_some() || args.video.is_some()) {
        return Err(caustics::Error::InvalidSettings(
            "--gif and --video need every frame; leave them out with --only and encode the \
             frames once all the parts are written"
                .into(),
        )
        .into());
    }
    let frames = first_frame..=last_frame;
    let frame_count = last_frame - first_frame + 1;
    let start_time = settings.time as f64;
    let last_time = start_time + last_frame as f64 / args.fps;
    if last_time.abs() > MAX_TIME as f64 {
        return Err(caustics::Error::InvalidSettings(format!(
            "the last frame's time {last_time:.1} s is out of range; keep --time and \
             --frames / --fps within ±{MAX_TIME} s"
        ))
        .into());
    }
    r.check_photon_work(&settings, frame_count)?;
    // The simulation's work to the last frame, before any frame.
    if let Some(water) = &scene.water {
        if let Some(sim) = &water.simulation {
            sim.work_between(water, (start_time as f32).min(0.0), last_time as f32)
                .and_then(|w| w.check())
                .map_err(caustics::Error::InvalidSettings)?;
        }
    }
    let format = ImageFormat::from_path(&sequence.path(0))?;
    check_outputs_distinct(args, &sequence, frames.clone())?;
    let video = args.video.as_deref().map(VideoOutput::claim).transpose()?;
    interrupt::install(true);
    // The GIF is claimed first: an unwritable path fails before any frame.
    let mut gif_out = args.gif.as_deref().map(PendingOutput::gif).transpose()?;
    let ctx = Context::new(&ContextOptions {
        validation: r.validate,
        ..Default::default()
    })?;
    let log = ctx.validation_log();
    let budget = r.budget();
    let simulating = super::render::simulation_spinner(&scene, settings.time, r.quiet);
    let mut renderer = Renderer::new(&ctx, &scene, &settings)?;
    simulating.finish_and_clear();
    let bar = frame_bar(frame_count, r.quiet);
    let mut gif_frames = Vec::new();
    let mut written = 0;
    for frame_index in frames {
        let time = start_time + frame_index as f64 / args.fps;
        renderer.set_time(time as f32)?;
        if args.fresh_seeds {
            renderer.set_seed(settings.seed.wrapping_add(frame_index));
        }
        let frame = render_frame(&mut renderer, &budget)?;
        let path = sequence.path(frame_index);
        write_frame(&path, format, &frame, r.exposure)?;
        written += 1;
        if gif_out.is_some() {
            gif_frames.push(tone_map(&frame.radiance, r.exposure));
        }
        bar.set_position(written as u64);
        bar.set_message(format!("t = {time:.3} s, {}", path.display()));
        if interrupt::requested() {
            break;
        }
    }
    bar.finish_and_clear();
    drop(renderer);
    drop(ctx);
    if let Some(gif) = gif_out.as_mut() {
        let delay_ms = (1000.0 / args.fps).round().clamp(10.0, 65_535.0) as u32;
        gif.write_gif(
            settings.size.width,
            settings.size.height,
            &gif_frames,
            delay_ms,
        )?;
    }
    if let Some(gif) = gif_out {
        gif.commit()?;
    }
    if let (Some(video), true) = (&video, written == frame_count) {
        video.encode(&r.out, args.fps)?;
    }
    let first = sequence.path(first_frame);
    if written < frame_count {
        eprintln!(
            "interrupted: wrote {written} of {frame_count} frames from {}",
            first.display()
        );
        return Ok(ExitCode::from(130));
    }
    eprintln!("wrote {written} frames from {}", first.display());
    Ok(super::validation_verdict(r.validate, &log))
}

/// Every file the command will write (each frame of the pattern, the GIF,
/// the video) lands on a file of its own, links followed and folders made
/// canonical, before any work: `same/%d/../x.png` or a GIF linked to frame
/// 0 would overwrite one with another.
fn check_outputs_distinct(
    args: &AnimateArgs,
    sequence: &Sequence,
    frames: std::ops::RangeInclusive<u32>,
) -> anyhow::Result<()> {
    let mut landings: std::collections::HashMap<PathBuf, String> = Default::default();
    let mut claim = |path: &Path, what: String| -> anyhow::Result<()> {
        let at = caustics::files::landing(path).map_err(|message| caustics::Error::Output {
            path: path.to_path_buf(),
            message,
        })?;
        if let Some(other) = landings.insert(at, what.clone()) {
            return Err(caustics::Error::InvalidSettings(format!(
                "{other} and {what} are the same file; give each output its own name"
            ))
            .into());
        }
        Ok(())
    };
    for frame in frames {
        let path = sequence.path(frame);
        claim(&path, format!("frame {frame} ({})", path.display()))?;
    }
    if let Some(gif) = &args.gif {
        claim(gif, format!("--gif {}", gif.display()))?;
    }
    if let Some(video) = &args.video {
        claim(video, format!("--video {}", video.display()))?;
    }
    Ok(())
}

/// One frame: passes until the budget or an interrupt ends them.
fn render_frame(renderer: &mut Renderer, budget: &Budget) -> anyhow::Result<Frame> {
    let frame = renderer.render_passes(*budget, |_| !interrupt::requested())?;
    ensure_finite(&frame)?;
    Ok(frame)
}

/// A frame written whole to its numbered file (its temporary, known to the
/// signal handler before it exists, removed if a signal stops the process
/// first).
fn write_frame(
    path: &Path,
    format: ImageFormat,
    frame: &Frame,
    exposure: f32,
) -> anyhow::Result<()> {
    let (out, _) = PendingOutput::image(path)?;
    out.commit_image(format, frame.width, frame.height, &frame.radiance, exposure)?;
    Ok(())
}

/// A video by ffmpeg: found on the PATH up front, written to a temporary
/// beside the target and renamed once ffmpeg succeeds.
struct VideoOutput {
    target: PathBuf,
    temporary: PathBuf,
}

impl VideoOutput {
    fn claim(target: &Path) -> anyhow::Result<Self> {
        let found = std::process::Command::new("ffmpeg")
            .arg("-version")
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null())
            .status()
            .is_ok_and(|s| s.success());
        if !found {
            return Err(caustics::Error::InvalidSettings(
                "--video needs ffmpeg on the PATH; install it, or leave out --video".into(),
            )
            .into());
        }
        let extension = target.extension().and_then(|e| e.to_str()).unwrap_or("mp4");
        let name = format!(".caustics-{}-video.{extension}", std::process::id());
        let temporary = target.with_file_name(name);
        // Claims the folder (it must exist and be writable) like any output.
        drop(PendingOutput::new(target)?);
        interrupt::remove_on_exit(&temporary);
        Ok(Self {
            target: target.to_path_buf(),
            temporary,
        })
    }

    fn encode(&self, pattern: &Path, fps: f64) -> anyhow::Result<()> {
        let out = std::process::Command::new("ffmpeg")
            .args([
                "-y",
                "-loglevel",
                "error",
                "-framerate",
                &format!("{fps}"),
                "-i",
            ])
            .arg(pattern)
            .args(["-pix_fmt", "yuv420p"])
            .arg(&self.temporary)
            .output()?;
        if !out.status.success() {
            let _ = std::fs::remove_file(&self.temporary);
            let message = String::from_utf8_lossy(&out.stderr);
            let first = message.lines().next().unwrap_or("no message");
            anyhow::bail!("ffmpeg could not encode {}: {first}", self.target.display());
        }
        std::fs::rename(&self.temporary, &self.target)?;
        interrupt::forget(&self.temporary);
        Ok(())
    }
}

fn frame_bar(frames: u32, quiet: bool) -> indicatif::ProgressBar {
    let bar = if quiet {
        indicatif::ProgressBar::hidden()
    } else {
        indicatif::ProgressBar::with_draw_target(
            Some(frames as u64),
            indicatif::ProgressDrawTarget::stderr(),
        )
    };
    bar.set_style(
        indicatif::ProgressStyle::with_template(
            "{bar:30} {pos}/{len} frames, {elapsed} elapsed, {eta} left, {msg}",
        )
        .expect("a valid template"),
    );
    bar
}
