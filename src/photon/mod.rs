//! The photon map: its layout (shared with GLSL), the CPU sorts between the
//! passes (by one coordinate, or by grid cell), the GPU-resident radix sort,
//! and the sorted-range search the gather does.

mod grid;
pub mod radix;
mod sort;

pub use grid::{gather_reach, max_cells_for, ordered_bits, Grid, MAX_CELLS};
pub use sort::{qsort_photon_map, sort_photon_map, sorted_range};

pub use crate::abi::Photon;

/// The coordinate every sentinel slot holds: beyond any scene, so it sorts
/// last on every axis and is never within ε of a gather point.
pub const SENTINEL_COORD: f32 = crate::abi::SENTINEL_COORD;

/// What became of a photon; only `Stored` slots are photons the gather counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u32)]
pub enum PhotonFate {
    /// Landed on a diffuse surface after at least one specular event.
    Stored = crate::abi::PHOTON_STORED,
    /// Left the scene.
    Escaped = crate::abi::PHOTON_ESCAPED,
    /// Hit a diffuse surface straight from the light: pass 2's direct light.
    Direct = crate::abi::PHOTON_DIRECT,
    /// Ran out of bounces.
    Exhausted = crate::abi::PHOTON_EXHAUSTED,
}

impl PhotonFate {
    pub const ALL: [PhotonFate; 4] = [Self::Stored, Self::Escaped, Self::Direct, Self::Exhausted];
}

impl Photon {
    pub fn direction(&self) -> glam::Vec3 {
        decode_direction(self.direction)
    }

    /// Which half of the map the photon is in (0 or 1): `photon_half` in
    /// glsl/photon_encoding.glsl, a bit of its position and direction that
    /// does not depend on where it is (SPPM picks a first radius from one
    /// half and gathers from the other; light tracing bins them apart).
    pub fn half(&self) -> u32 {
        let [x, y, z] = self.position.map(f32::to_bits);
        (x ^ y ^ z ^ self.direction) & 1
    }

    /// Whether the photon travelled against `n`: arrived at the side `n`
    /// faces (`arrives_against` in glsl/photon_encoding.glsl).
    pub fn arrives_against(&self, n: glam::Vec3) -> bool {
        octahedral_scaled(self.direction).dot(n) < 0.0
    }

    pub fn fate(&self) -> Option<PhotonFate> {
        PhotonFate::ALL.get(self.flags as usize).copied()
    }

    pub fn is_stored(&self) -> bool {
        self.flags == PhotonFate::Stored as u32
    }
}

/// GLSL's packSnorm2x16.
fn pack_snorm2x16(v: glam::Vec2) -> u32 {
    let q = |c: f32| ((c.clamp(-1.0, 1.0) * 32767.0).round() as i16) as u16 as u32;
    q(v.x) | (q(v.y) << 16)
}

fn sign_not_zero(v: glam::Vec2) -> glam::Vec2 {
    glam::Vec2::new(
        if v.x >= 0.0 { 1.0 } else { -1.0 },
        if v.y >= 0.0 { 1.0 } else { -1.0 },
    )
}

/// Octahedral encoding of a unit vector in 32 bits (`encode_direction` in
/// glsl/photon_encoding.glsl): two snorm16, about 1e-4 rad of error.
pub fn encode_direction(d: glam::Vec3) -> u32 {
    let mut p = glam::Vec2::new(d.x, d.y) / (d.x.abs() + d.y.abs() + d.z.abs());
    if d.z < 0.0 {
        p = (1.0 - glam::Vec2::new(p.y, p.x).abs()) * sign_not_zero(p);
    }
    pack_snorm2x16(p)
}

/// The octahedral vector of `bits` before normalisation, times 32767 (the
/// snorm16 components unscaled): its components are integers, so it is
/// exact. The gather's normal test needs only the sign of a dot product with
/// it, which saves a division per component and a normalisation per photon
/// visited; `decode_direction` normalises it.
fn octahedral_scaled(bits: u32) -> glam::Vec3 {
    let q = |b: u32| ((b as u16 as i16) as f32).clamp(-32767.0, 32767.0);
    let (x, y) = (q(bits & 0xffff), q(bits >> 16));
    let z = 32767.0 - x.abs() - y.abs();
    if z < 0.0 {
        let xy = (32767.0 - glam::Vec2::new(y, x).abs()) * sign_not_zero(glam::Vec2::new(x, y));
        glam::Vec3::new(xy.x, xy.y, z)
    } else {
        glam::Vec3::new(x, y, z)
    }
}

/// The unit vector of an `encode_direction` encoding.
pub fn decode_direction(bits: u32) -> glam::Vec3 {
    octahedral_scaled(bits).normalize()
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn direction_round_trips() {
        for d in [
            Vec3::X,
            -Vec3::Z,
            Vec3::new(0.3, -0.8, 0.1).normalize(),
            Vec3::new(-0.2, 0.1, -0.97).normalize(),
        ] {
            let back = decode_direction(encode_direction(d));
            assert!(back.angle_between(d) < 2e-4, "{d} -> {back}");
            let scaled = octahedral_scaled(encode_direction(d));
            assert!(
                scaled.normalize().angle_between(back) < 1e-6,
                "{d}: {scaled}"
            );
        }
    }
}
