//! `caustics render`: a scene (built in or a file) and settings (flags over
//! the file's `[render]` section over the defaults) to one image.

use caustics::gpu::{Context, ContextOptions};
use caustics::output::PendingOutput;
use caustics::scene::file::RenderDefaults;
use caustics::{
    DirectLight, Emission, GatherMode, Kernel, LightChoice, Output, Pass2, Renderer, Scene,
    Settings, SortMode,
};
use clap::ValueEnum;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(clap::Args)]
pub struct RenderArgs {
    /// Output image: .png (tone-mapped sRGB) or .exr (linear float).
    #[arg(long)]
    out: PathBuf,
    /// Scene file (TOML, see scenes/README.md); without it, the built-in pool.
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Photon-map side N: N×N photons are emitted [default: 256].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    photons: Option<u32>,
    /// Image size, W (square) or WxH [default: 512].
    #[arg(long, value_parser = parse_size)]
    size: Option<(u32, u32)>,
    /// Trace depth: specular bounces followed along a camera path, 1 to 4 [default: 2].
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=4))]
    depth: Option<u32>,
    /// Gather radius ε as a fraction of the scene size, > 0 [default: 0.015].
    #[arg(long, allow_negative_numbers = true, value_parser = parse_epsilon)]
    epsilon: Option<f32>,
    /// naive: scan every photon; sorted: binary-search the sorted map for the
    /// ε-slab; grid: visit the grid cells the ε-ball overlaps.
    #[arg(long, value_enum, default_value_t = GatherArg::Sorted)]
    gather: GatherArg,
    /// Where the map is sorted: cpu (download, sort, upload: the paper's) or
    /// gpu (a radix sort on the device, no bus round trip).
    #[arg(long, value_enum, default_value_t = SortArg::Cpu)]
    sort: SortArg,
    /// uniform: the lights emit everywhere (the paper's); aimed: only toward
    /// the specular objects, photons weighted by the share they stand for.
    #[arg(long, value_enum, default_value_t = EmitArg::Uniform)]
    emit: EmitArg,
    /// Density-estimation kernel [default: box].
    #[arg(long, value_enum)]
    kernel: Option<KernelArg>,
    /// What to write: radiance, or the irradiance E (W/m²) at the first
    /// diffuse surface each camera ray reaches.
    #[arg(long, value_enum, default_value_t = AovArg::Radiance)]
    aov: AovArg,
    /// Direct light by shadow rays, or by photons stored at direct hits.
    #[arg(long, value_enum, default_value_t = DirectArg::Rays)]
    direct: DirectArg,
    /// Pass 2 as one kernel (fused, the faster here), or as four timed
    /// stages over a queue of diffuse hits (staged); the same image.
    #[arg(long, value_enum, default_value_t = Pass2Arg::Fused)]
    pass2: Pass2Arg,
    /// The built-in pool's light (not with --scene).
    #[arg(long, value_enum, conflicts_with = "scene")]
    light: Option<LightArg>,
    /// Seed of every random number [default: 1].
    #[arg(long)]
    seed: Option<u32>,
    /// Time of the water simulation, s [default: 0].
    #[arg(long, allow_negative_numbers = true, value_parser = parse_time)]
    time: Option<f32>,
    /// Exposure applied before tone mapping (PNG only).
    #[arg(long, default_value_t = 1.0)]
    exposure: f32,
    /// Run with the validation layer and synchronization validation; print
    /// the number of messages and fail if there was any.
    #[arg(long)]
    validate: bool,
    /// Write the frame's statistics and timings as JSON.
    #[arg(long)]
    stats: Option<PathBuf>,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum GatherArg {
    Naive,
    Sorted,
    Grid,
}

impl GatherArg {
    pub fn mode(self) -> GatherMode {
        match self {
            GatherArg::Naive => GatherMode::Naive,
            GatherArg::Sorted => GatherMode::Sorted,
            GatherArg::Grid => GatherMode::Grid,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
pub enum Pass2Arg {
    Fused,
    Staged,
}

impl Pass2Arg {
    pub fn form(self) -> Pass2 {
        match self {
            Pass2Arg::Fused => Pass2::Fused,
            Pass2Arg::Staged => Pass2::Staged,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
pub enum SortArg {
    Cpu,
    Gpu,
}

impl SortArg {
    pub fn mode(self) -> SortMode {
        match self {
            SortArg::Cpu => SortMode::Cpu,
            SortArg::Gpu => SortMode::Gpu,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
pub enum EmitArg {
    Uniform,
    Aimed,
}

impl EmitArg {
    pub fn mode(self) -> Emission {
        match self {
            EmitArg::Uniform => Emission::Uniform,
            EmitArg::Aimed => Emission::Aimed,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum KernelArg {
    Box,
    Cone,
}

#[derive(Clone, Copy, ValueEnum)]
enum AovArg {
    Radiance,
    Irradiance,
}

#[derive(Clone, Copy, ValueEnum)]
enum DirectArg {
    Rays,
    Photons,
}

#[derive(Clone, Copy, ValueEnum)]
pub enum LightArg {
    Point,
    Rect,
}

pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let parse = |v: &str| {
        v.trim()
            .parse::<u32>()
            .ok()
            .filter(|&n| n > 0)
            .ok_or_else(|| {
                format!(
                    "{s:?} is not a size; use W or WxH with positive integers, e.g. 512 or 640x480"
                )
            })
    };
    match s.split_once(['x', 'X']) {
        Some((w, h)) => Ok((parse(w)?, parse(h)?)),
        None => parse(s).map(|w| (w, w)),
    }
}

pub fn parse_epsilon(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(e) if e.is_finite() && e > 0.0 => Ok(e),
        _ => Err(format!(
            "{s:?} is not a valid gather radius; use a positive number, e.g. 0.015 (1.5 % of the scene size)"
        )),
    }
}

pub fn parse_time(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(t) if t.is_finite() => Ok(t),
        _ => Err(format!("{s:?} is not a time; use a number of seconds")),
    }
}

/// A scene file, or the built-in pool under the chosen light.
pub fn load_scene(
    path: Option<&Path>,
    light: Option<LightArg>,
) -> Result<(Scene, RenderDefaults), caustics::Error> {
    Ok(match path {
        Some(path) => {
            let loaded = caustics::scene::file::load(path)?;
            (loaded.scene, loaded.render)
        }
        None => (
            Scene::pool(match light {
                Some(LightArg::Rect) => LightChoice::Rect,
                _ => LightChoice::Point,
            }),
            RenderDefaults::default(),
        ),
    })
}

/// The scene and the settings: flags over the scene file's `[render]`
/// section over the defaults.
fn scene_and_settings(args: &RenderArgs) -> anyhow::Result<(Scene, Settings)> {
    let (scene, file) = load_scene(args.scene.as_deref(), args.light)?;
    let defaults = Settings::default();
    let (width, height) = args
        .size
        .or(file.size)
        .unwrap_or((defaults.width, defaults.height));
    let kernel = match args.kernel {
        Some(KernelArg::Box) => Kernel::Box,
        Some(KernelArg::Cone) => Kernel::Cone,
        None if file.kernel.as_deref() == Some("cone") => Kernel::Cone,
        None => Kernel::Box,
    };
    let settings = Settings {
        photon_map_side: args
            .photons
            .or(file.photons)
            .unwrap_or(defaults.photon_map_side),
        width,
        height,
        trace_depth: args.depth.or(file.depth).unwrap_or(defaults.trace_depth),
        gather_radius_fraction: args
            .epsilon
            .or(file.epsilon)
            .unwrap_or(defaults.gather_radius_fraction),
        gather: args.gather.mode(),
        sort: args.sort.mode(),
        emit: args.emit.mode(),
        kernel,
        output: match args.aov {
            AovArg::Radiance => Output::Radiance,
            AovArg::Irradiance => Output::Irradiance,
        },
        direct: match args.direct {
            DirectArg::Rays => DirectLight::ShadowRays,
            DirectArg::Photons => DirectLight::Photons,
        },
        pass2: args.pass2.form(),
        seed: args.seed.or(file.seed).unwrap_or(defaults.seed),
        time: args.time.or(file.time).unwrap_or(defaults.time),
        ..defaults
    };
    settings.validate()?;
    Ok((scene, settings))
}

pub fn render(args: &RenderArgs) -> anyhow::Result<ExitCode> {
    let (scene, settings) = scene_and_settings(args)?;
    // Claim the outputs first: an unwritable path fails now, not after the render.
    let (image_out, format) = PendingOutput::image(&args.out)?;
    let stats_out = args.stats.as_deref().map(PendingOutput::new).transpose()?;

    let ctx = Context::new(&ContextOptions {
        validation: args.validate,
        device_name: None,
    })?;
    let log = ctx.validation_log();
    let frame = {
        let mut renderer = Renderer::new(&ctx, &scene, &settings)?;
        renderer.render()?
    };
    drop(ctx); // Destroy the device now, so leak reports are counted below.

    image_out.commit_image(
        format,
        frame.width,
        frame.height,
        &frame.radiance,
        args.exposure,
    )?;
    if let Some(stats_out) = stats_out {
        let json = serde_json::to_vec_pretty(&frame.stats)?;
        stats_out.commit(&json)?;
    }
    eprintln!("{}", frame.stats);
    eprintln!("wrote {}", args.out.display());
    Ok(super::validation_verdict(args.validate, &log))
}
