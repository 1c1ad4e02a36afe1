//! The ranges that work, shared by the settings, the command line and the
//! scene files (docs/limits.md lists them with where each is enforced).

/// The largest image side.
pub const MAX_IMAGE_SIDE: u32 = 16384;
/// The gather radius ε as a fraction of the scene size: below the least,
/// ε² and the grid's cells near f32's smallest normal numbers; above the
/// most, a disc larger than the scene.
pub const MIN_GATHER_RADIUS_FRACTION: f32 = 1.0e-5;
pub const MAX_GATHER_RADIUS_FRACTION: f32 = 1.0;
/// The largest |time| of the water, s: the waves' phases ω t stay exact
/// enough in f32 well below it.
pub const MAX_TIME: f32 = 1.0e6;

/// The largest magnitude of any number in a scene file (metres, W, …):
/// beyond it, the products the renderer forms (areas, powers, squared
/// distances) would leave f32's range.
pub const MAX_MAGNITUDE: f32 = 1.0e5;
/// The smallest positive length or value a scene file takes: below it,
/// squares and reciprocals would underflow or overflow.
pub const MIN_POSITIVE: f32 = 1.0e-5;

/// A value as an error message shows it: short, whatever its size.
pub fn shown(v: f64) -> String {
    if v.is_finite() && (v == 0.0 || (1e-4..1e6).contains(&v.abs())) {
        format!("{}", v as f32)
    } else {
        format!("{:.3e}", v)
    }
}
