//! Compiles every `glsl/*.comp` to SPIR-V in `OUT_DIR` with shaderc (glslang).
//!
//! `#include "x.glsl"` resolves against `glsl/`. A compile error fails the
//! build with glslang's own message, which names the file and the line.

use std::path::{Path, PathBuf};

fn main() {
    let glsl_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("glsl");
    let out_dir = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    println!("cargo:rerun-if-changed={}", glsl_dir.display());

    let mut sources: Vec<PathBuf> = std::fs::read_dir(&glsl_dir)
        .unwrap_or_else(|e| panic!("cannot read {}: {e}", glsl_dir.display()))
        .map(|entry| entry.expect("readable glsl/ entry").path())
        .collect();
    sources.sort();
    for path in &sources {
        println!("cargo:rerun-if-changed={}", path.display());
    }

    let compiler = shaderc::Compiler::new().expect("shaderc compiler");
    let mut failures = Vec::new();
    for path in sources
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "comp"))
    {
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let source = std::fs::read_to_string(path)
            .unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
        let mut options = shaderc::CompileOptions::new().expect("shaderc options");
        options.set_target_env(
            shaderc::TargetEnv::Vulkan,
            shaderc::EnvVersion::Vulkan1_3 as u32,
        );
        options.set_target_spirv(shaderc::SpirvVersion::V1_6);
        options.set_optimization_level(shaderc::OptimizationLevel::Zero);
        options.set_warnings_as_errors();
        let include_dir = glsl_dir.clone();
        options.set_include_callback(move |requested, _kind, requester, _depth| {
            let file = include_dir.join(requested);
            std::fs::read_to_string(&file)
                .map(|content| shaderc::ResolvedInclude {
                    resolved_name: file.display().to_string(),
                    content,
                })
                .map_err(|e| format!("{requester}: cannot include {requested}: {e}"))
        });
        // Name the input by its full path so glslang's messages point at it.
        let input_name = path.display().to_string();
        match compiler.compile_into_spirv(
            &source,
            shaderc::ShaderKind::Compute,
            &input_name,
            "main",
            Some(&options),
        ) {
            Ok(artifact) => {
                let spv = out_dir.join(format!("{name}.spv"));
                std::fs::write(&spv, artifact.as_binary_u8())
                    .unwrap_or_else(|e| panic!("cannot write {}: {e}", spv.display()));
            }
            Err(error) => failures.push(error.to_string()),
        }
    }
    if !failures.is_empty() {
        for failure in &failures {
            eprintln!("{failure}");
        }
        panic!(
            "{} GLSL shader(s) failed to compile:\n{}",
            failures.len(),
            failures.join("\n")
        );
    }
}
