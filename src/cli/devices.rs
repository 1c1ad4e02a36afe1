//! `caustics devices`: what Vulkan devices there are and the limits that
//! matter here.

use caustics::gpu::{Context, GpuError};
use std::process::ExitCode;

pub fn devices() -> ExitCode {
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
        println!(
            "  subgroup size: {}{}",
            d.subgroup_size,
            if d.subgroup_arithmetic {
                ""
            } else {
                " (no subgroup arithmetic: --pass2 fused only)"
            }
        );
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
