//! SPIR-V compiled from `glsl/` by build.rs, embedded in the library.

macro_rules! spirv {
    ($name:literal) => {
        include_bytes!(concat!(env!("OUT_DIR"), "/", $name, ".spv"))
    };
}

pub const PHOTON_TRACE: &[u8] = spirv!("photon_trace.comp");
/// Pass 2 in one kernel, and as four stages (src/render/gather_pass.rs).
pub const GATHER_FUSED: &[u8] = spirv!("gather_fused.comp");
pub const GATHER_WALK: &[u8] = spirv!("gather_walk.comp");
pub const GATHER_DIRECT: &[u8] = spirv!("gather_direct.comp");
pub const GATHER_PHOTONS: &[u8] = spirv!("gather_photons.comp");
pub const GATHER_RESOLVE: &[u8] = spirv!("gather_resolve.comp");
/// The GPU-resident sort (glsl/radix_*.comp) and the permute / cell-table pass.
pub const RADIX_COUNT: &[u8] = spirv!("radix_count.comp");
pub const RADIX_KEYS: &[u8] = spirv!("radix_keys.comp");
pub const RADIX_HISTOGRAM: &[u8] = spirv!("radix_histogram.comp");
pub const RADIX_SCAN: &[u8] = spirv!("radix_scan.comp");
pub const RADIX_SCATTER: &[u8] = spirv!("radix_scatter.comp");
pub const PHOTON_PERMUTE: &[u8] = spirv!("photon_permute.comp");
pub const CELL_TABLE_SCAN: &[u8] = spirv!("cell_table_scan.comp");
/// An SSBO pattern (tests, and the transfer study's zero-copy write) and a
/// storage-image pattern (tests).
pub const TEST_FILL: &[u8] = spirv!("test_fill.comp");
pub const TEST_IMAGE: &[u8] = spirv!("test_image.comp");
/// Progressive rendering: a pass added into the sums over passes.
pub const ACCUMULATE: &[u8] = spirv!("accumulate.comp");
/// The water simulation (src/render/water_sim.rs): a step, a drop, the bounds.
pub const WATER_STEP: &[u8] = spirv!("water_step.comp");
pub const WATER_DROP: &[u8] = spirv!("water_drop.comp");
pub const WATER_BOUNDS: &[u8] = spirv!("water_bounds.comp");
