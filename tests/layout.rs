//! Structs shared with GLSL agree with the shaders' std430 layout, by
//! construction: every struct `abi` defines (`abi::struct_layouts`) is held,
//! member by member and in size, against every compiled shader that
//! declares it (read from the SPIR-V's Offset / ArrayStride decorations),
//! and each is declared by at least one. The specialization constants' ids
//! are `GatherConstants`' field order (generated), checked in every shader;
//! every shader's workgroup size is one of abi's; push-constant blocks are
//! as large as their Rust structs.

use caustics::abi::{self, GatherConstants};
use caustics::gpu::reflect::{Module, OP_TYPE_RUNTIME_ARRAY};
use caustics::photon::Photon;
use caustics::scene::{GpuLight, GpuMaterial, GpuPrimitive, GpuScene, GpuWave, SCENE_TEXEL_BYTES};
use caustics::shaders;
use std::collections::HashMap;
use std::mem::{offset_of, size_of};

fn module(spirv: &[u8]) -> Module {
    Module::parse(spirv).expect("SPIR-V")
}

fn modules() -> Vec<(&'static str, Module)> {
    shaders::ALL
        .iter()
        .map(|&(name, spirv)| (name, module(spirv)))
        .collect()
}

#[test]
fn every_shared_struct_matches_every_shader_that_declares_it() {
    let modules = modules();
    let layouts = abi::struct_layouts();
    assert!(layouts.len() >= 22, "{} structs", layouts.len());
    for rust in &layouts {
        let mut declared_by = 0;
        for (shader, module) in &modules {
            if module.find_struct(rust.glsl_name).is_none() {
                continue;
            }
            declared_by += 1;
            let (fields, size) = module.layout(rust.glsl_name);
            let rust_fields: Vec<(String, u32)> = rust
                .fields
                .iter()
                .map(|(n, o)| (n.to_string(), *o))
                .collect();
            assert_eq!(
                fields, rust_fields,
                "{shader}: {}: member names and offsets (GLSL vs Rust)",
                rust.glsl_name
            );
            assert_eq!(
                size, rust.size,
                "{shader}: {}: size (GLSL vs Rust)",
                rust.glsl_name
            );
        }
        assert!(declared_by > 0, "no shader declares {}", rust.glsl_name);
    }
}

/// The photon pass stores a photon as whole texels (glsl/photon_encoding.glsl's
/// `photon_texel`: position and flags, then power and direction), which the
/// gathers and the host's sort read as `Photon`: its members must lie where
/// those texels put them, and the pass's array must stride by a texel.
#[test]
fn the_photon_pass_writes_photons_as_their_texels() {
    assert_eq!(offset_of!(Photon, position), 0);
    assert_eq!(offset_of!(Photon, flags), 12);
    assert_eq!(offset_of!(Photon, power), 16);
    assert_eq!(offset_of!(Photon, direction), 28);
    assert_eq!(size_of::<Photon>(), 2 * 16);
    assert!(abi::glsl_scene_texels().contains("#define PHOTON_TEXELS 2u\n"));
    let module = module(shaders::PHOTON_TRACE);
    let map = module.struct_id("PhotonMap");
    let array = module.types[&map][1];
    assert_eq!(module.types[&array][0], OP_TYPE_RUNTIME_ARRAY);
    assert_eq!(module.array_strides[&array], 16);
}

#[test]
fn push_constant_blocks_are_their_rust_structs() {
    let layouts = abi::struct_layouts();
    let mut shared = 0;
    for (shader, module) in modules() {
        let blocks = module.push_constant_blocks();
        assert!(blocks.len() <= 1, "{shader}: {} push blocks", blocks.len());
        // The pipeline reads the block's size; where the block holds one of
        // abi's structs, that is the struct the host pushes.
        let held = blocks.first().and_then(|block| {
            let members = &module.types[block][1..];
            let name = module.names.get(&members[0])?;
            (members.len() == 1).then_some(name)
        });
        if let Some(rust) = held.and_then(|n| layouts.iter().find(|l| l.glsl_name == n)) {
            assert_eq!(module.push_constant_bytes(), rust.size, "{shader}");
            shared += 1;
        }
    }
    assert!(shared >= 10, "{shared} shaders push abi structs");
}

#[test]
fn every_workgroup_size_is_one_of_abis() {
    let side = abi::WORKGROUP_SIDE;
    let sizes = [
        [side, side, 1],
        [abi::LINEAR_GROUP, 1, 1],
        [abi::SCAN_GROUP, 1, 1],
        [abi::HIT_GROUP_SIZE, 1, 1],
    ];
    for (shader, module) in modules() {
        let size = module.local_size().expect("a workgroup size");
        assert!(sizes.contains(&size), "{shader}: {size:?}");
    }
    // And no kernel spells one by hand.
    for entry in std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/glsl")).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        for line in text.lines().filter(|l| l.contains("local_size_")) {
            assert!(
                !line.chars().any(|c| c.is_ascii_digit()),
                "{}: {line}",
                path.display()
            );
        }
    }
}

/// Every specialization constant of a shader by name, with its id.
fn spec_constants(module: &Module) -> HashMap<String, u32> {
    module
        .spec_ids
        .iter()
        .map(|(id, spec)| (module.names[id].clone(), *spec))
        .collect()
}

#[test]
fn specialization_constants_are_gather_constants_fields() {
    let expected: HashMap<String, u32> = GatherConstants::GLSL_NAMES
        .iter()
        .enumerate()
        .map(|(i, n)| (n.to_string(), i as u32))
        .collect();
    assert_eq!(
        size_of::<GatherConstants>(),
        4 * expected.len(),
        "every field is one constant"
    );
    assert_eq!(spec_constants(&module(shaders::GATHER_FUSED)), expected);
    for (shader, module) in modules() {
        for (name, id) in spec_constants(&module) {
            assert_eq!(expected.get(&name), Some(&id), "{shader}: {name}");
        }
    }
    // The photon pass has the scene's constants and nothing else.
    let mut photon: Vec<String> = spec_constants(&module(shaders::PHOTON_TRACE))
        .into_keys()
        .collect();
    photon.sort();
    assert_eq!(
        photon,
        [
            "LIGHT_COUNT",
            "PRIMITIVE_COUNT",
            "SCENE_FEATURES",
            "WAVE_COUNT"
        ]
    );
}

/// `#define NAME VALUEu` in the generated abi.glsl.
fn glsl_define(name: &str) -> usize {
    // Generated from the structs by build.rs (abi.glsl): the test holds the
    // arrays to whole texels, which the texel reads need.
    let header = caustics::abi::glsl_scene_texels();
    let line = header
        .lines()
        .find(|l| l.split_whitespace().take(2).eq(["#define", name]))
        .unwrap_or_else(|| panic!("abi.glsl defines {name}"));
    let value = line.split_whitespace().nth(2).unwrap();
    value.trim_end_matches('u').parse().unwrap()
}

#[test]
fn the_scene_texels_the_shaders_read_are_where_the_arrays_lie() {
    let texel = |offset: usize| {
        assert!(offset.is_multiple_of(SCENE_TEXEL_BYTES));
        offset / SCENE_TEXEL_BYTES
    };
    for (name, offset) in [
        ("SCENE_LIGHTS_TEXEL", offset_of!(GpuScene, lights)),
        ("SCENE_MATERIALS_TEXEL", offset_of!(GpuScene, materials)),
        ("SCENE_PRIMITIVES_TEXEL", offset_of!(GpuScene, primitives)),
        ("SCENE_WAVES_TEXEL", offset_of!(GpuScene, waves)),
    ] {
        assert_eq!(glsl_define(name), texel(offset), "{name}");
    }
    for (name, size) in [
        ("LIGHT_TEXELS", size_of::<GpuLight>()),
        ("MATERIAL_TEXELS", size_of::<GpuMaterial>()),
        ("PRIMITIVE_TEXELS", size_of::<GpuPrimitive>()),
    ] {
        assert_eq!(glsl_define(name), texel(size), "{name}");
    }
    assert_eq!(
        size_of::<GpuWave>(),
        SCENE_TEXEL_BYTES,
        "a wave is one texel"
    );
    // The texel view covers the whole struct.
    assert!(size_of::<GpuScene>().is_multiple_of(SCENE_TEXEL_BYTES));
}
