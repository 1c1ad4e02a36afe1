//! Structs shared with GLSL agree with the shaders' std430 layout: every
//! member's offset and every struct's size, read from the compiled SPIR-V's
//! Offset / ArrayStride decorations and compared with the Rust definition;
//! and the specialization constants' ids against `GatherConstants`.

use caustics::gpu::reflect::{Module, OP_TYPE_RUNTIME_ARRAY};
use caustics::photon::Photon;
use caustics::render::params::{
    AccumulateParams, DirectResult, GatherConstants, GatherParams, GatherResult, HitQueue,
    PhotonPassParams, PixelPath, ShadingPoint, SortCount, SortParams,
};
use caustics::scene::{
    GpuCamera, GpuLight, GpuMaterial, GpuPrimitive, GpuScene, GpuWave, SCENE_TEXEL_BYTES,
};
use caustics::shaders;
use std::collections::HashMap;
use std::mem::{offset_of, size_of};

fn module(spirv: &[u8]) -> Module {
    Module::parse(spirv).expect("SPIR-V")
}

macro_rules! rust_layout {
    ($t:ty { $($field:ident),* $(,)? }) => {
        (
            vec![$((stringify!($field).to_string(), offset_of!($t, $field) as u32)),*],
            size_of::<$t>() as u32,
        )
    };
}

fn check(module: &Module, name: &str, rust: (Vec<(String, u32)>, u32)) {
    let glsl = module.layout(name);
    assert_eq!(
        glsl.0, rust.0,
        "{name}: member names and offsets (GLSL vs Rust)"
    );
    assert_eq!(glsl.1, rust.1, "{name}: size (GLSL vs Rust)");
}

#[test]
fn photon_matches_glsl() {
    let module = module(shaders::PHOTON_TRACE);
    check(
        &module,
        "Photon",
        rust_layout!(Photon {
            position,
            flags,
            power,
            direction
        }),
    );
    // The stride of the photon array is the struct's size.
    let id = module.struct_id("Photon");
    let stride = module
        .types
        .iter()
        .find(|(_, t)| t[0] == OP_TYPE_RUNTIME_ARRAY && t[1] == id)
        .map(|(array, _)| module.array_strides[array])
        .expect("runtime array of Photon");
    assert_eq!(stride as usize, size_of::<Photon>());
}

#[test]
fn scene_structs_match_glsl() {
    for module in [module(shaders::PHOTON_TRACE), module(shaders::GATHER_FUSED)] {
        check(
            &module,
            "Camera",
            rust_layout!(GpuCamera {
                origin,
                kind,
                forward,
                half_width,
                right,
                half_height,
                up,
                _pad0
            }),
        );
        check(
            &module,
            "Light",
            rust_layout!(GpuLight {
                position,
                kind,
                edge_u,
                photon_begin,
                edge_v,
                photon_end,
                normal,
                area,
                emission,
                emit_cell_offset,
                photon_power,
                emit_cell_count
            }),
        );
        check(
            &module,
            "Material",
            rust_layout!(GpuMaterial {
                color,
                kind,
                tile_color,
                tile_size,
                grout_color,
                grout_width,
                ior,
                dispersion,
                _pad1,
                _pad2
            }),
        );
        check(
            &module,
            "Primitive",
            rust_layout!(GpuPrimitive {
                a,
                shape,
                b,
                material,
                c,
                radius,
                n,
                planes
            }),
        );
        check(
            &module,
            "Wave",
            rust_layout!(GpuWave {
                amplitude,
                kx,
                ky,
                phase
            }),
        );
        check(
            &module,
            "Scene",
            rust_layout!(GpuScene {
                camera,
                bounds_min,
                light_count,
                bounds_max,
                primitive_count,
                sky_radiance,
                ambient_irradiance,
                water_min,
                water_max,
                water_rest_height,
                water_ior,
                water_amplitude_sum,
                water_slope_bound,
                wave_count,
                has_water,
                water_dispersion,
                water_grid_side,
                lights,
                materials,
                primitives,
                waves,
                dispersions,
                spectrum,
                planes,
            }),
        );
    }
}

/// Pass 2's shaders: the fused kernel and the four stages.
const PASS_2: [&[u8]; 5] = [
    shaders::GATHER_FUSED,
    shaders::GATHER_WALK,
    shaders::GATHER_DIRECT,
    shaders::GATHER_PHOTONS,
    shaders::GATHER_RESOLVE,
];

#[test]
fn pass_2_stage_records_match_glsl() {
    // Each record in the stage that writes it (the stages after it read it
    // as uvec4 texels, common.glsl's `*_at`: every record is whole texels).
    let walk = module(shaders::GATHER_WALK);
    let direct = module(shaders::GATHER_DIRECT);
    let photons = module(shaders::GATHER_PHOTONS);
    for bytes in [
        size_of::<PixelPath>(),
        size_of::<ShadingPoint>(),
        size_of::<DirectResult>(),
        size_of::<GatherResult>(),
    ] {
        assert_eq!(
            bytes % 16,
            0,
            "a record of {bytes} bytes is not whole texels"
        );
    }
    check(
        &walk,
        "PixelPath",
        rust_layout!(PixelPath {
            sky,
            first_hit,
            hit_count,
            loop_limit,
            _pad0,
            _pad1
        }),
    );
    check(
        &walk,
        "ShadingPoint",
        rust_layout!(ShadingPoint {
            position,
            _pad0,
            normal,
            _pad1,
            weight,
            _pad2
        }),
    );
    check(
        &direct,
        "DirectResult",
        rust_layout!(DirectResult {
            irradiance,
            loop_limit
        }),
    );
    check(
        &photons,
        "GatherResult",
        rust_layout!(GatherResult {
            radiance,
            visited,
            contributing,
            loop_limit,
            _pad0,
            _pad1
        }),
    );
    for module in [&walk, &direct, &photons] {
        check(
            module,
            "HitQueue",
            rust_layout!(HitQueue {
                groups_x,
                groups_y,
                groups_z,
                count
            }),
        );
    }
    // The indirect dispatch reads the queue's first three words.
    assert_eq!(offset_of!(HitQueue, groups_x), 0);
    assert_eq!(offset_of!(HitQueue, groups_z), 8);
}

#[test]
fn push_constants_match_glsl() {
    check(
        &module(shaders::ACCUMULATE),
        "AccumulateParams",
        rust_layout!(AccumulateParams {
            width,
            height,
            first_pass,
            _pad0
        }),
    );
    check(
        &module(shaders::PHOTON_TRACE),
        "PhotonPassParams",
        rust_layout!(PhotonPassParams {
            map_side,
            seed,
            max_bounces,
            store_direct,
            loop_probe,
            _pad0,
            _pad1,
            _pad2
        }),
    );
    for spirv in PASS_2 {
        check(
            &module(spirv),
            "GatherParams",
            rust_layout!(GatherParams {
                width,
                height,
                photon_count,
                sort_axis,
                gather_radius,
                loop_probe,
                band_first_row,
                band_rows,
                grid_min,
                grid_reach,
                cell_size,
                pass_index,
                inv_cell_size,
                pass_seed,
                grid_dims,
                seed,
            }),
        );
    }
    check(
        &module(shaders::RADIX_SCAN),
        "SortCount",
        rust_layout!(SortCount {
            entries,
            blocks,
            block_groups_x,
            block_groups_y,
            block_groups_z,
            entry_groups_x,
            entry_groups_y,
            entry_groups_z
        }),
    );
    for spirv in [
        shaders::RADIX_KEYS,
        shaders::RADIX_HISTOGRAM,
        shaders::RADIX_SCAN,
        shaders::RADIX_SCATTER,
        shaders::PHOTON_PERMUTE,
    ] {
        check(
            &module(spirv),
            "SortParams",
            rust_layout!(SortParams {
                grid_min,
                photon_count,
                inv_cell_size,
                key_kind,
                grid_dims,
                sort_axis,
                shift,
                cell_count,
                grid_reach,
                scan_length,
            }),
        );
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
fn specialization_constants_match_gather_constants() {
    // Field i of GatherConstants specializes constant_id i.
    let word = |offset: usize| (offset / 4) as u32;
    let expected: HashMap<String, u32> = [
        (
            "SCENE_FEATURES",
            word(offset_of!(GatherConstants, scene_features)),
        ),
        (
            "GATHER_MODE",
            word(offset_of!(GatherConstants, gather_mode)),
        ),
        ("KERNEL", word(offset_of!(GatherConstants, kernel))),
        (
            "OUTPUT_KIND",
            word(offset_of!(GatherConstants, output_kind)),
        ),
        (
            "DIRECT_FROM_PHOTONS",
            word(offset_of!(GatherConstants, direct_from_photons)),
        ),
        (
            "TRACE_DEPTH",
            word(offset_of!(GatherConstants, trace_depth)),
        ),
        (
            "LIGHT_COUNT",
            word(offset_of!(GatherConstants, light_count)),
        ),
        (
            "PRIMITIVE_COUNT",
            word(offset_of!(GatherConstants, primitive_count)),
        ),
        ("WAVE_COUNT", word(offset_of!(GatherConstants, wave_count))),
    ]
    .into_iter()
    .map(|(n, i)| (n.to_string(), i))
    .collect();
    assert_eq!(spec_constants(&module(shaders::GATHER_FUSED)), expected);
    // The stages declare the constants they use, with the same ids.
    for spirv in &PASS_2[1..] {
        for (name, id) in spec_constants(&module(spirv)) {
            assert_eq!(expected.get(&name), Some(&id), "{name}");
        }
    }
    assert_eq!(
        size_of::<GatherConstants>(),
        4 * expected.len(),
        "every field is one constant"
    );
    // The photon pass shares the scene's constants, and nothing else.
    let photon = spec_constants(&module(shaders::PHOTON_TRACE));
    let scene: HashMap<String, u32> = [
        "SCENE_FEATURES",
        "LIGHT_COUNT",
        "PRIMITIVE_COUNT",
        "WAVE_COUNT",
    ]
    .into_iter()
    .map(|n| (n.to_string(), expected[n]))
    .collect();
    assert_eq!(photon, scene);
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
