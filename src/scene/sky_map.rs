//! The sky as an equirectangular map (an OpenEXR file): its texels, checked,
//! and the tables that importance-sample it by luminance, packed as the
//! device reads them (glsl/sky_map.glsl; the CPU reference reads the same
//! texels through [`sample`] and [`lookup`]).
//!
//! Texel (column c, row r) of a W × H map (W = 2H) is the patch of
//! directions with polar angle θ in π[r, r + 1]/H from the zenith (+z) and
//! azimuth φ in π(1 − 2[c + 1, c]/W) + rotation: the image's centre column
//! looks toward azimuth `rotation` (0: +x, counter-clockwise seen from
//! above, as a sun's azimuth), its left edge away from it, so the map is
//! seen as the image shows, not mirrored. Radiance is constant over a patch
//! (the nearest texel): what lights the scene is what the camera sees.

use crate::abi::SKY_MAP_HEADER_TEXELS;
use glam::{DVec3, Vec2, Vec3};
use std::f32::consts::PI;
use std::path::Path;

/// The first bytes of every OpenEXR file.
const EXR_MAGIC: [u8; 4] = [0x76, 0x2f, 0x31, 0x01];

/// What is wrong with a sky map, naming the texel where one is to blame.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct SkyMapError(pub String);

/// An environment map's radiance, row 0 at the zenith.
#[derive(Clone, PartialEq)]
pub struct SkyMap {
    pub width: u32,
    pub height: u32,
    /// W/(m²·sr) per channel, row-major.
    pub radiance: Vec<Vec3>,
}

impl std::fmt::Debug for SkyMap {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "SkyMap({} × {})", self.width, self.height)
    }
}

impl SkyMap {
    /// Checks the texels: twice as wide as high, every value finite and
    /// non-negative.
    pub fn new(width: u32, height: u32, radiance: Vec<Vec3>) -> Result<Self, SkyMapError> {
        let bad = |m: String| Err(SkyMapError(m));
        if height == 0 || width != 2 * height {
            return bad(format!(
                "it is {width} × {height} texels, not an equirectangular map twice as wide as \
                 high; give a 2:1 latitude-longitude map"
            ));
        }
        assert_eq!(radiance.len(), (width * height) as usize);
        for (i, l) in radiance.iter().enumerate() {
            let (x, y) = (i as u32 % width, i as u32 / width);
            if !l.is_finite() {
                return bad(format!(
                    "texel ({x}, {y}) is {l}, not a finite radiance; mend the map"
                ));
            }
            if l.min_element() < 0.0 {
                return bad(format!(
                    "texel ({x}, {y}) is {l}, a negative radiance; mend the map"
                ));
            }
        }
        Ok(Self {
            width,
            height,
            radiance,
        })
    }

    /// Reads an OpenEXR file's RGB (its alpha is ignored).
    pub fn load(path: &Path) -> Result<Self, SkyMapError> {
        crate::files::check_input(path).map_err(|m| SkyMapError(format!("the sky map {m}")))?;
        let open = |e: std::io::Error| SkyMapError(format!("cannot open it ({e}); check the path"));
        let mut magic = [0u8; 4];
        let head = std::fs::File::open(path).and_then(|mut f| {
            use std::io::Read;
            f.read(&mut magic)
        });
        if head.map_err(open)? < 4 || magic != EXR_MAGIC {
            return Err(SkyMapError(
                "it is not an OpenEXR file; give the sky as an equirectangular .exr".into(),
            ));
        }
        let mut reader = image::ImageReader::open(path).map_err(open)?;
        reader.set_format(image::ImageFormat::OpenExr);
        let image = reader
            .decode()
            .map_err(|e| SkyMapError(format!("cannot read it as OpenEXR ({e}); mend the file")))?
            .into_rgb32f();
        let (width, height) = image.dimensions();
        let radiance = image.pixels().map(|p| Vec3::from(p.0)).collect();
        Self::new(width, height, radiance)
    }

    /// ∫ L dω over the sphere per channel, W/(m²·sr)·sr: each texel's
    /// radiance times its patch's solid angle, exactly.
    pub fn integral(&self) -> Vec3 {
        let mut sum = DVec3::ZERO;
        for r in 0..self.height {
            let omega = self.patch_solid_angle(r);
            let row = &self.radiance[(r * self.width) as usize..][..self.width as usize];
            sum += row.iter().map(|l| l.as_dvec3()).sum::<DVec3>() * omega;
        }
        sum.as_vec3()
    }

    /// The solid angle of a texel of row `r`: Δφ (cos θ₀ − cos θ₁).
    pub fn patch_solid_angle(&self, r: u32) -> f64 {
        let h = self.height as f64;
        let (t0, t1) = (
            std::f64::consts::PI * r as f64 / h,
            std::f64::consts::PI * (r + 1) as f64 / h,
        );
        2.0 * std::f64::consts::PI / self.width as f64 * (t0.cos() - t1.cos())
    }

    /// The texels [`pack`](Self::pack) writes.
    pub fn texel_count(&self) -> u64 {
        let (w, h) = (self.width as u64, self.height as u64);
        SKY_MAP_HEADER_TEXELS as u64 + w * h + (h + 1 + h * (w + 1)).div_ceil(4)
    }

    /// The map as the device reads it, turned by `rotation` (radians about
    /// +z): a header (width, height, cos and sin of the rotation), then per
    /// texel its radiance and its density over the unit square (luminance
    /// times the sine of its row's polar angle, normalised), then the
    /// cumulative tables, four floats a texel: the rows' (H + 1 values from
    /// 0 to 1), then each row's columns (W + 1 values).
    pub fn pack(&self, rotation: f32) -> Vec<u8> {
        let (w, h) = (self.width as usize, self.height as usize);
        let mut words: Vec<u32> = Vec::with_capacity(self.texel_count() as usize * 4);
        words.extend([
            self.width,
            self.height,
            rotation.cos().to_bits(),
            rotation.sin().to_bits(),
        ]);
        let weight: Vec<f64> = (0..w * h)
            .map(|i| {
                let theta = std::f64::consts::PI * ((i / w) as f64 + 0.5) / h as f64;
                luminance(self.radiance[i]) * theta.sin()
            })
            .collect();
        let total: f64 = weight.iter().sum();
        let scale = if total > 0.0 {
            (w * h) as f64 / total
        } else {
            0.0
        };
        for (l, f) in self.radiance.iter().zip(&weight) {
            words.extend([l.x, l.y, l.z, (f * scale) as f32].map(f32::to_bits));
        }
        let mut cdfs: Vec<f32> = Vec::with_capacity(h + 1 + h * (w + 1));
        let row_sums: Vec<f64> = weight.chunks(w).map(|row| row.iter().sum()).collect();
        cumulative(&row_sums, &mut cdfs);
        for row in weight.chunks(w) {
            cumulative(row, &mut cdfs);
        }
        cdfs.resize(cdfs.len().next_multiple_of(4), 1.0);
        words.extend(cdfs.iter().map(|c| c.to_bits()));
        debug_assert_eq!(words.len() as u64, 4 * self.texel_count());
        bytemuck::cast_slice(&words).to_vec()
    }
}

/// An illustrative clear sky, not a physical model (the example scenes'
/// `scenes/skies/clear-sky.exr`, written by `cargo run --example skies`
/// from [`assets`]):
/// W/(m²·sr) of a bright afternoon, blue at the zenith, paler toward the
/// horizon, a glow around the sun at `sun_elevation` (radians) toward the
/// centre column (azimuth 0 before any rotation), below it a ground of
/// albedo 0.2 in the sun and the sky.
/// The sun itself is not in it: give it as a sun light, whose sharp disc a
/// map's texels could not hold.
pub fn clear_sky(width: u32, sun_elevation: f32) -> SkyMap {
    let height = width / 2;
    let sun = Vec3::new(sun_elevation.cos(), 0.0, sun_elevation.sin());
    let zenith = Vec3::new(8.0, 16.0, 38.0);
    let horizon = Vec3::new(30.0, 34.0, 40.0);
    let ground = Vec3::new(14.0, 13.0, 11.0);
    let radiance = (0..width * height)
        .map(|i| {
            let (c, r) = (i % width, i / width);
            let theta = PI * (r as f32 + 0.5) / height as f32;
            let phi = PI * (1.0 - 2.0 * (c as f32 + 0.5) / width as f32);
            let d = Vec3::new(
                theta.sin() * phi.cos(),
                theta.sin() * phi.sin(),
                theta.cos(),
            );
            if d.z < 0.0 {
                return ground;
            }
            let gamma = d.dot(sun).clamp(-1.0, 1.0).acos();
            let sky = horizon.lerp(zenith, d.z.sqrt());
            let glow = Vec3::new(1.0, 0.92, 0.8)
                * (160.0 * (-gamma / 0.12).exp() + 20.0 * (-gamma / 0.6).exp());
            sky + glow
        })
        .collect();
    SkyMap {
        width,
        height,
        radiance,
    }
}

/// The example scenes' sky maps and their names in scenes/skies (the clear
/// sky's sun at scenes/windowsill.toml's 22°).
pub fn assets() -> Vec<(&'static str, SkyMap)> {
    vec![("clear-sky.exr", clear_sky(256, 22f32.to_radians()))]
}

impl SkyMap {
    /// The map as an OpenEXR file's bytes (32-bit float RGB).
    pub fn to_exr(&self) -> Vec<u8> {
        let floats: Vec<f32> = self.radiance.iter().flat_map(|l| l.to_array()).collect();
        let image = image::Rgb32FImage::from_raw(self.width, self.height, floats)
            .expect("width × height texels");
        let mut bytes = std::io::Cursor::new(Vec::new());
        image
            .write_to(&mut bytes, image::ImageFormat::OpenExr)
            .expect("an EXR in memory");
        bytes.into_inner()
    }
}

/// Rec. 709 luminance, the weight a texel is sampled by.
fn luminance(l: Vec3) -> f64 {
    0.2126 * l.x as f64 + 0.7152 * l.y as f64 + 0.0722 * l.z as f64
}

/// Appends the n + 1 values of the cumulative distribution of `weights`,
/// from exactly 0 to exactly 1 (uniform where all are zero).
fn cumulative(weights: &[f64], out: &mut Vec<f32>) {
    let total: f64 = weights.iter().sum();
    let n = weights.len();
    out.push(0.0);
    let mut sum = 0.0;
    for (i, w) in weights.iter().enumerate() {
        sum += w;
        let c = if i + 1 == n {
            1.0
        } else if total > 0.0 {
            sum / total
        } else {
            (i + 1) as f64 / n as f64
        };
        out.push(c as f32);
    }
}

/// A direction drawn from a map: toward the sky, the texel's radiance and
/// its density per steradian (0 at a pole, where it cannot be used).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SkySample {
    pub direction: Vec3,
    pub radiance: Vec3,
    pub pdf: f32,
}

/// The map's texels starting at `at` of the asset texels, read as
/// glsl/sky_map.glsl reads them.
struct Texels<'a> {
    texels: &'a [[u32; 4]],
    at: u32,
    width: u32,
    height: u32,
    rotation: Vec2,
}

impl<'a> Texels<'a> {
    fn new(texels: &'a [[u32; 4]], at: u32) -> Self {
        let head = texels[at as usize];
        Self {
            texels,
            at,
            width: head[0],
            height: head[1],
            rotation: Vec2::new(f32::from_bits(head[2]), f32::from_bits(head[3])),
        }
    }

    /// Texel (column, row): radiance and density over the unit square.
    fn texel(&self, c: u32, r: u32) -> (Vec3, f32) {
        let t = self.texels[(self.at + SKY_MAP_HEADER_TEXELS + r * self.width + c) as usize];
        let f = t.map(f32::from_bits);
        (Vec3::new(f[0], f[1], f[2]), f[3])
    }

    fn cdf(&self, i: u32) -> f32 {
        let base = self.at + SKY_MAP_HEADER_TEXELS + self.width * self.height;
        f32::from_bits(self.texels[(base + i / 4) as usize][(i % 4) as usize])
    }

    /// `sky_map_search`: in the table of n + 1 values from `first`, the bin
    /// holding u and where in it u falls.
    fn search(&self, first: u32, n: u32, u: f32) -> (u32, f32) {
        let (mut lo, mut hi) = (0u32, n);
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            if self.cdf(first + mid) <= u {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let (c0, c1) = (self.cdf(first + lo), self.cdf(first + lo + 1));
        let along = if c1 > c0 { (u - c0) / (c1 - c0) } else { 0.5 };
        (lo, along.clamp(0.0, 1.0))
    }
}

/// `sky_map_sample` in glsl/sky_map.glsl: a direction by the map's
/// luminance at u in [0, 1)².
pub fn sample(texels: &[[u32; 4]], at: u32, u: Vec2) -> SkySample {
    let m = Texels::new(texels, at);
    let (r, dv) = m.search(0, m.height, u.y);
    let (c, du) = m.search(m.height + 1 + r * (m.width + 1), m.width, u.x);
    let theta = PI * (r as f32 + dv) / m.height as f32;
    let phi = PI * (1.0 - 2.0 * (c as f32 + du) / m.width as f32);
    let (sin_t, cos_t) = (theta.sin(), theta.cos());
    let local = Vec2::new(phi.cos(), phi.sin()) * sin_t;
    let turned = Vec2::new(
        m.rotation.x * local.x - m.rotation.y * local.y,
        m.rotation.y * local.x + m.rotation.x * local.y,
    );
    let (radiance, density) = m.texel(c, r);
    SkySample {
        direction: Vec3::new(turned.x, turned.y, cos_t),
        radiance,
        pdf: solid_angle_pdf(density, sin_t),
    }
}

/// `sky_map_lookup` in glsl/sky_map.glsl: the radiance toward `d` (unit) and
/// the density `sample` draws it with, per steradian.
pub fn lookup(texels: &[[u32; 4]], at: u32, d: Vec3) -> (Vec3, f32) {
    let m = Texels::new(texels, at);
    let local = Vec2::new(
        m.rotation.x * d.x + m.rotation.y * d.y,
        -m.rotation.y * d.x + m.rotation.x * d.y,
    );
    let phi = if local == Vec2::ZERO {
        0.0
    } else {
        local.y.atan2(local.x)
    };
    let u = (PI - phi) / (2.0 * PI);
    let z = d.z.clamp(-1.0, 1.0);
    let v = z.acos() / PI;
    let c = ((u * m.width as f32) as u32).min(m.width - 1);
    let r = ((v * m.height as f32) as u32).min(m.height - 1);
    let (radiance, density) = m.texel(c, r);
    (
        radiance,
        solid_angle_pdf(density, (1.0 - z * z).max(0.0).sqrt()),
    )
}

/// A density over the unit square as one per steradian: dω = 2π² sin θ du dv.
fn solid_angle_pdf(density: f32, sin_theta: f32) -> f32 {
    if sin_theta > 0.0 {
        density / (2.0 * PI * PI * sin_theta)
    } else {
        0.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A map with a bright patch, a gradient and a black row.
    fn test_map() -> SkyMap {
        let (w, h) = (16u32, 8u32);
        let radiance = (0..w * h)
            .map(|i| {
                let (x, y) = (i % w, i / w);
                if y == 6 {
                    Vec3::ZERO
                } else if (x, y) == (3, 2) {
                    Vec3::new(50.0, 40.0, 30.0)
                } else {
                    Vec3::new(1.0 + x as f32 * 0.1, 0.5, 2.0 - y as f32 * 0.2)
                }
            })
            .collect();
        SkyMap::new(w, h, radiance).unwrap()
    }

    fn texels(map: &SkyMap, rotation: f32) -> Vec<[u32; 4]> {
        bytemuck::cast_slice(&map.pack(rotation)).to_vec()
    }

    /// Every sample's radiance and density are what a lookup of its
    /// direction finds, and the directions are unit.
    #[test]
    fn samples_agree_with_lookups() {
        let map = test_map();
        for rotation in [0.0f32, 1.0, -2.5] {
            let t = texels(&map, rotation);
            let mut seen_black = 0;
            for i in 0..4096u32 {
                let u = Vec2::new(
                    (i % 64) as f32 / 64.0 + 0.007,
                    (i / 64) as f32 / 64.0 + 0.003,
                );
                let s = sample(&t, 0, u);
                assert!((s.direction.length() - 1.0).abs() < 1e-5);
                let (l, pdf) = lookup(&t, 0, s.direction);
                assert!(s.pdf > 0.0, "{u}: no density");
                assert!(
                    (pdf - s.pdf).abs() <= 1e-3 * s.pdf,
                    "{u}: {pdf} against {}",
                    s.pdf
                );
                assert_eq!(l, s.radiance, "{u}");
                seen_black += (l == Vec3::ZERO) as u32;
            }
            assert_eq!(seen_black, 0, "a black texel was drawn");
        }
    }

    /// The density integrates to 1 over the sphere, and is proportional to
    /// luminance where the sine of a row's centre is the texel's.
    #[test]
    fn the_density_integrates_to_one() {
        let map = test_map();
        let t = texels(&map, 0.3);
        let m = Texels::new(&t, 0);
        let mut total = 0.0f64;
        for r in 0..map.height {
            for c in 0..map.width {
                // The density per unit square over the texel's 1/(W H) of it.
                total += m.texel(c, r).1 as f64 / (map.width * map.height) as f64;
            }
        }
        assert!((total - 1.0).abs() < 1e-5, "{total}");
    }

    /// The centre column looks toward azimuth `rotation`, the left edge
    /// away from it; row 0 is the zenith.
    #[test]
    fn the_centre_column_looks_toward_the_rotation() {
        let map = test_map();
        let rotation = 0.7f32;
        let t = texels(&map, rotation);
        let toward = Vec3::new(rotation.cos(), rotation.sin(), 0.0);
        let (l, _) = lookup(&t, 0, (toward + Vec3::Z * 0.38).normalize());
        // Just above the horizon (row 3), just right of the centre (column 8).
        assert_eq!(l, map.radiance[(3 * 16 + 8) as usize]);
        // A little counter-clockwise (to the left seen from inside): column 7.
        let left = Vec3::new((rotation + 0.1).cos(), (rotation + 0.1).sin(), 0.38).normalize();
        assert_eq!(lookup(&t, 0, left).0, map.radiance[(3 * 16 + 7) as usize]);
        assert_eq!(lookup(&t, 0, Vec3::Z).0, map.radiance[8]);
    }

    #[test]
    fn the_integral_sums_the_patches() {
        let map = SkyMap::new(4, 2, vec![Vec3::ONE; 8]).unwrap();
        let i = map.integral();
        assert!((i.x - 4.0 * PI).abs() < 1e-5, "{i}");
    }

    #[test]
    fn bad_maps_are_refused() {
        let e = SkyMap::new(6, 2, vec![Vec3::ONE; 12]).unwrap_err();
        assert!(e.0.contains("6 × 2"), "{e}");
        let mut texels = vec![Vec3::ONE; 8];
        texels[5] = Vec3::new(1.0, f32::NAN, 0.0);
        assert!(SkyMap::new(4, 2, texels.clone())
            .unwrap_err()
            .0
            .contains("texel (1, 1)"));
        texels[5] = Vec3::new(1.0, -0.5, 0.0);
        assert!(SkyMap::new(4, 2, texels)
            .unwrap_err()
            .0
            .contains("negative"));
    }
}
