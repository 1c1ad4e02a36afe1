//! SPIR-V compiled from `glsl/` by build.rs, embedded in the library.

macro_rules! spirv {
    ($name:literal) => {
        include_bytes!(concat!(env!("OUT_DIR"), "/", $name, ".spv"))
    };
}

pub const PHOTON_TRACE: &[u8] = spirv!("photon_trace.comp");
pub const GATHER_TRACE: &[u8] = spirv!("gather_trace.comp");
/// An SSBO pattern (tests, and the transfer study's zero-copy write) and a
/// storage-image pattern (tests).
pub const TEST_FILL: &[u8] = spirv!("test_fill.comp");
pub const TEST_IMAGE: &[u8] = spirv!("test_image.comp");
