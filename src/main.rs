//! The `caustics` command line: parse, call the library, map errors to exit
//! codes (2: bad input, 1: the machine or the device).

use caustics::gpu::{Context, ContextOptions, GpuError};
use caustics::output::{tone_map, PendingOutput};
use caustics::{GatherMode, LightChoice, Renderer, Scene, Settings};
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
    /// Render the water pool to a PNG.
    Render(RenderArgs),
}

#[derive(clap::Args)]
struct RenderArgs {
    /// Output image (.png).
    #[arg(long)]
    out: PathBuf,
    /// Photon-map side N: N×N photons are emitted.
    #[arg(long, default_value_t = 256, value_parser = clap::value_parser!(u32).range(1..))]
    photons: u32,
    /// Image size, W (square) or WxH.
    #[arg(long, default_value = "512", value_parser = parse_size)]
    size: (u32, u32),
    /// Trace depth: specular bounces followed along a camera path (1 to 4).
    #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u32).range(1..=4))]
    depth: u32,
    /// Gather radius ε as a fraction of the scene size (> 0).
    #[arg(long, default_value_t = 0.015, allow_negative_numbers = true, value_parser = parse_epsilon)]
    epsilon: f32,
    /// naive: scan every photon; sorted: binary-search the CPU-sorted map.
    #[arg(long, value_enum, default_value_t = GatherArg::Sorted)]
    gather: GatherArg,
    #[arg(long, value_enum, default_value_t = LightArg::Point)]
    light: LightArg,
    /// Seed of every random number.
    #[arg(long, default_value_t = 1)]
    seed: u32,
    /// Time of the water simulation, s.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true, value_parser = parse_time)]
    time: f32,
    /// Exposure applied before tone mapping.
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

fn render(args: &RenderArgs) -> anyhow::Result<ExitCode> {
    let settings = Settings {
        photon_map_side: args.photons,
        width: args.size.0,
        height: args.size.1,
        trace_depth: args.depth,
        gather_radius_fraction: args.epsilon,
        gather: match args.gather {
            GatherArg::Naive => GatherMode::Naive,
            GatherArg::Sorted => GatherMode::Sorted,
        },
        seed: args.seed,
        time: args.time,
        ..Settings::default()
    };
    settings.validate()?;
    // Claim the outputs first: an unwritable path fails now, not after the render.
    let image_out = PendingOutput::png(&args.out)?;
    let stats_out = args.stats.as_deref().map(PendingOutput::new).transpose()?;
    let scene = Scene::pool(match args.light {
        LightArg::Point => LightChoice::Point,
        LightArg::Rect => LightChoice::Rect,
    });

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

    let rgb = tone_map(&frame.radiance, args.exposure);
    image_out.commit_png(frame.width, frame.height, &rgb)?;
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
