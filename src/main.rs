//! The `caustics` command line: parse, call the library, map errors to exit
//! codes (2: bad input, 1: the machine or the device).

mod cli;

use clap::{Parser, Subcommand};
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
    Render(cli::render::RenderArgs),
    /// Render frames at a given rate to a numbered PNG/EXR sequence (the
    /// water moving between them), optionally an animated GIF.
    Animate(cli::animate::AnimateArgs),
    /// Measure: the paper's tables (a sweep of photon-map sizes × trace
    /// depths × gathers), or with --transfer the bus round trip alone.
    Bench(cli::bench::BenchArgs),
    /// Add the films of a render's parts (`render --part K/N --film F`)
    /// into one image (and, for complete pppm parts, one film).
    Merge(cli::merge::MergeArgs),
    /// Open a window that shows the render refining: orbit and zoom with
    /// the mouse, Space plays the water, P a screenshot, Esc quits.
    View(cli::view::ViewArgs),
}

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| "warn,winit=error".into()),
        )
        .with_writer(std::io::stderr)
        .init();
    // clap's own errors whole: the argument, the suggestion, the possible
    // values and the usage line (exit code 2); --help and --version exit 0.
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => e.exit(),
        Err(e) => {
            eprint!("{}", clip_quoted_values(&e.render().to_string()));
            return ExitCode::from(2);
        }
    };
    let result = match cli.command {
        Command::Devices => return cli::devices::devices(),
        Command::Render(args) => cli::render::render(&args),
        Command::Bench(args) => cli::bench::bench(&args),
        Command::Animate(args) => cli::animate::animate(&args),
        Command::Merge(args) => cli::merge::merge(&args),
        Command::View(args) => cli::view::view(&args),
    };
    result.unwrap_or_else(|e| {
        let code = match e.downcast_ref::<caustics::Error>() {
            Some(err) if err.is_usage_error() => 2,
            _ => 1,
        };
        eprintln!("error: {e:#}");
        ExitCode::from(code)
    })
}

/// clap quotes a rejected value whole ("invalid value '…' for"): past 40
/// characters, only its start.
fn clip_quoted_values(message: &str) -> String {
    const MARK: &str = "invalid value '";
    let Some(start) = message.find(MARK).map(|i| i + MARK.len()) else {
        return message.to_string();
    };
    let Some(length) = message[start..].find("' for ") else {
        return message.to_string();
    };
    let value = &message[start..start + length];
    if value.chars().count() <= 40 {
        return message.to_string();
    }
    let clipped: String = value.chars().take(40).collect();
    format!(
        "{}{clipped}…{}",
        &message[..start],
        &message[start + length..]
    )
}
