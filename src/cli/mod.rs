//! The subcommands, one module each.

pub mod bench;
pub mod devices;
pub mod render;
