//! SPIR-V compiled from `glsl/` by build.rs, embedded in the library: a
//! constant per kernel, named after its file (`glsl/photon_trace.comp` is
//! `PHOTON_TRACE`), and [`ALL`], every kernel by name. build.rs writes the
//! list, so a new kernel needs no line here.
//!
//! The kernels by what they do: the photon pass (`PHOTON_TRACE`); pass 2 as
//! one kernel (`GATHER_FUSED`) or as four stages (`GATHER_WALK`,
//! `GATHER_DIRECT`, `GATHER_PHOTONS`, `GATHER_RESOLVE`: render/gather_pass.rs);
//! the GPU sort (`RADIX_*`, `PHOTON_PERMUTE`, `CELL_TABLE_SCAN`); progressive
//! rendering's sums (`ACCUMULATE`); the viewer's frame (`DISPLAY`); the
//! water simulation (`WATER_STEP`, `WATER_DROP`, `WATER_BOUNDS`:
//! render/water_sim.rs); and patterns for tests
//! and the transfer study (`TEST_FILL`, `TEST_IMAGE`).

include!(concat!(env!("OUT_DIR"), "/shaders.rs"));
