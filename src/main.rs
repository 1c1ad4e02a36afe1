//! The `caustics` command line: parse, call the library, map errors to exit
//! codes (2: bad input, 1: the machine or the device).

use caustics::gpu::{Context, ContextOptions, GpuError};
use caustics::output::PendingOutput;
use caustics::{DirectLight, GatherMode, Kernel, LightChoice, Output, Renderer, Scene, Settings};
use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "caustics",
    version,
    about = "Caustics by hybrid CPU/GPU photon mapping on Vulkan"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// List the Vulkan devices found, their type and the limits that matter here.
    Devices,
    /// Render a scene (the built-in water pool, or a scene file) to PNG or EXR.
    Render(RenderArgs),
}

#[derive(clap::Args)]
struct RenderArgs {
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
    /// naive: scan every photon; sorted: binary-search the CPU-sorted map.
    #[arg(long, value_enum, default_value_t = GatherArg::Sorted)]
    gather: GatherArg,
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
enum GatherArg {
    Naive,
    Sorted,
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
enum LightArg {
    Point,
    Rect,
}

fn parse_size(s: &str) -> Result<(u32, u32), String> {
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

fn parse_epsilon(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(e) if e.is_finite() && e > 0.0 => Ok(e),
        _ => Err(format!(
            "{s:?} is not a valid gather radius; use a positive number, e.g. 0.015 (1.5 % of the scene size)"
        )),
    }
}

fn parse_time(s: &str) -> Result<f32, String> {
    match s.parse::<f32>() {
        Ok(t) if t.is_finite() => Ok(t),
        _ => Err(format!("{s:?} is not a time; use a number of seconds")),
    }
}

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "warn".into()),
        )
        .with_writer(std::io::stderr)
        .init();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => e.exit(), // --help, --version
        Err(e) => {
            // One line naming the problem; clap's usage block is noise here.
            let rendered = e.to_string();
            eprintln!(
                "{}",
                rendered
                    .lines()
                    .next()
                    .unwrap_or("error: invalid arguments")
            );
            eprintln!("(see `caustics --help`)");
            return ExitCode::from(2);
        }
    };
    match cli.command {
        Command::Devices => devices(),
        Command::Render(args) => match render(&args) {
            Ok(code) => code,
            Err(e) => {
                let code = match e.downcast_ref::<caustics::Error>() {
                    Some(err) if err.is_usage_error() => 2,
                    _ => 1,
                };
                eprintln!("error: {e:#}");
                ExitCode::from(code)
            }
        },
    }
}

/// The scene and the settings: flags over the scene file's `[render]`
/// section over the defaults.
fn scene_and_settings(args: &RenderArgs) -> anyhow::Result<(Scene, Settings)> {
    let (scene, file) = match &args.scene {
        Some(path) => {
            let loaded = caustics::scene::file::load(path).map_err(caustics::Error::from)?;
            (loaded.scene, loaded.render)
        }
        None => (
            Scene::pool(match args.light {
                Some(LightArg::Rect) => LightChoice::Rect,
                _ => LightChoice::Point,
            }),
            Default::default(),
        ),
    };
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
        gather: match args.gather {
            GatherArg::Naive => GatherMode::Naive,
            GatherArg::Sorted => GatherMode::Sorted,
        },
        kernel,
        output: match args.aov {
            AovArg::Radiance => Output::Radiance,
            AovArg::Irradiance => Output::Irradiance,
        },
        direct: match args.direct {
            DirectArg::Rays => DirectLight::ShadowRays,
            DirectArg::Photons => DirectLight::Photons,
        },
        seed: args.seed.or(file.seed).unwrap_or(defaults.seed),
        time: args.time.or(file.time).unwrap_or(defaults.time),
        ..defaults
    };
    settings.validate()?;
    Ok((scene, settings))
}

fn render(args: &RenderArgs) -> anyhow::Result<ExitCode> {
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
    if args.validate {
        let messages = log.messages();
        eprintln!("validation: {} message(s)", messages.len());
        for m in &messages {
            eprintln!("  {m}");
        }
        if !messages.is_empty() {
            return Ok(ExitCode::from(1));
        }
    }
    Ok(ExitCode::SUCCESS)
}

fn devices() -> ExitCode {
    let list = match Context::list_devices() {
        Ok(list) if !list.is_empty() => list,
        Ok(_) => return fail(&GpuError::NoDevice),
        Err(e) => return fail(&e),
    };
    for (i, d) in list.iter().enumerate() {
        println!("device {i}: {} ({})", d.name, d.device_type);
        println!("  driver: {}", d.driver);
        println!("  Vulkan: {}", d.api_version);
        println!(
            "  max storage buffer range: {} MiB",
            d.max_storage_buffer_range >> 20
        );
        println!(
            "  max memory allocation: {} MiB",
            d.max_memory_allocation_size >> 20
        );
        println!(
            "  max workgroup invocations: {}, max workgroup count: {:?}",
            d.max_workgroup_invocations, d.max_workgroup_count
        );
        println!("  subgroup size: {}", d.subgroup_size);
        println!("  max push constants: {} bytes", d.max_push_constants_size);
        println!("  timestamp period: {} ns", d.timestamp_period_ns);
        println!(
            "  non-coherent atom size: {} bytes",
            d.non_coherent_atom_size
        );
        println!("  memory types:");
        for t in &d.memory_types {
            println!("    {t}");
        }
        match &d.unsupported {
            None => println!("  usable by caustics: yes"),
            Some(why) => println!("  usable by caustics: no ({why})"),
        }
    }
    ExitCode::SUCCESS
}

fn fail(error: &GpuError) -> ExitCode {
    eprintln!("error: {error}");
    ExitCode::from(1)
}
