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
    /// Measure: the paper's tables (a sweep of photon-map sizes × trace
    /// depths × gathers), or with --transfer the bus round trip alone.
    Bench(cli::bench::BenchArgs),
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
    let result = match cli.command {
        Command::Devices => return cli::devices::devices(),
        Command::Render(args) => cli::render::render(&args),
        Command::Bench(args) => cli::bench::bench(&args),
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
