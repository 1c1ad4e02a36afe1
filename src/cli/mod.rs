//! The subcommands, one module each.

pub mod animate;
pub mod bench;
pub mod devices;
pub mod interrupt;
pub mod merge;
pub mod render;
pub mod view;

use caustics::gpu::ValidationLog;
use std::process::ExitCode;

/// With `--validate`, after the device is gone (so leaks at its destruction
/// count): print the messages and fail on any.
pub fn validation_verdict(validate: bool, log: &ValidationLog) -> ExitCode {
    if !validate {
        return ExitCode::SUCCESS;
    }
    let messages = log.messages();
    eprintln!("validation: {} message(s)", messages.len());
    for m in &messages {
        eprintln!("  {m}");
    }
    if messages.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}
