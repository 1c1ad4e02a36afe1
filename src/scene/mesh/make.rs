//! Meshes made from their definitions, for the example scenes'
//! assets (`cargo run --example meshes` writes them) and the tests: an
//! icosphere, solids of revolution (the wine glass, the ring) and a faceted
//! gem; and a binary PLY writer.

use super::RawMesh;
use glam::{Vec2, Vec3};
use std::f32::consts::TAU;
use std::io::Write;

/// The unit sphere by `subdivisions` halvings of an icosahedron's edges:
/// 20·4ⁿ triangles, the vertices' normals exact.
pub fn icosphere(subdivisions: u32) -> RawMesh {
    let phi = (1.0 + 5f32.sqrt()) / 2.0;
    let mut positions: Vec<Vec3> = [
        (-1.0, phi, 0.0),
        (1.0, phi, 0.0),
        (-1.0, -phi, 0.0),
        (1.0, -phi, 0.0),
        (0.0, -1.0, phi),
        (0.0, 1.0, phi),
        (0.0, -1.0, -phi),
        (0.0, 1.0, -phi),
        (phi, 0.0, -1.0),
        (phi, 0.0, 1.0),
        (-phi, 0.0, -1.0),
        (-phi, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
    .collect();
    let mut faces: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        let mut midpoints = std::collections::HashMap::new();
        let mut midpoint = |a: u32, b: u32, positions: &mut Vec<Vec3>| {
            *midpoints.entry((a.min(b), a.max(b))).or_insert_with(|| {
                let p = ((positions[a as usize] + positions[b as usize]) * 0.5).normalize();
                positions.push(p);
                positions.len() as u32 - 1
            })
        };
        let mut next = Vec::with_capacity(faces.len() * 4);
        for [a, b, c] in faces {
            let ab = midpoint(a, b, &mut positions);
            let bc = midpoint(b, c, &mut positions);
            let ca = midpoint(c, a, &mut positions);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        faces = next;
    }
    RawMesh {
        normals: Some(positions.clone()),
        positions,
        faces,
    }
}

/// The solid swept by turning `profile` (radius, height) about the z axis
/// in `segments` steps. A profile that starts and ends on the axis (radius
/// 0) closes at its two poles; any other is taken as a closed loop (a
/// ring). Its vertices' normals are the profile's, turned: smooth along
/// the sweep and wherever the profile is.
pub fn lathe(profile: &[Vec2], segments: u32) -> RawMesh {
    let n = profile.len();
    let poles = profile[0].x == 0.0 && profile[n - 1].x == 0.0;
    // The profile's normal at each point: its tangent turned right (the
    // solid to the left of the direction of travel).
    let point_normal = |i: usize| {
        let (before, after) = if poles {
            (profile[i.saturating_sub(1)], profile[(i + 1).min(n - 1)])
        } else {
            (profile[(i + n - 1) % n], profile[(i + 1) % n])
        };
        let t = (after - before).normalize();
        Vec2::new(t.y, -t.x)
    };
    let mut raw = RawMesh::default();
    let mut normals = Vec::new();
    let ring = |raw: &mut RawMesh, normals: &mut Vec<Vec3>, i: usize| {
        let (p, m) = (profile[i], point_normal(i));
        let first = raw.positions.len() as u32;
        if p.x == 0.0 {
            raw.positions.push(Vec3::new(0.0, 0.0, p.y));
            normals.push(Vec3::new(0.0, 0.0, m.y.signum()));
            return first;
        }
        for s in 0..segments {
            let a = TAU * s as f32 / segments as f32;
            let (sin, cos) = a.sin_cos();
            raw.positions.push(Vec3::new(p.x * cos, p.x * sin, p.y));
            normals.push(Vec3::new(m.x * cos, m.x * sin, m.y).normalize());
        }
        first
    };
    let starts: Vec<u32> = (0..n).map(|i| ring(&mut raw, &mut normals, i)).collect();
    let pairs = if poles { n - 1 } else { n };
    for i in 0..pairs {
        let j = (i + 1) % n;
        let (a, b) = (starts[i], starts[j]);
        for s in 0..segments {
            let t = (s + 1) % segments;
            // Wound so that the normal points to the right of the profile.
            match (profile[i].x == 0.0, profile[j].x == 0.0) {
                (true, false) => raw.faces.push([a, b + t, b + s]),
                (false, true) => raw.faces.push([a + s, a + t, b]),
                (false, false) => {
                    raw.faces.push([a + s, a + t, b + t]);
                    raw.faces.push([a + s, b + t, b + s]);
                }
                (true, true) => {}
            }
        }
    }
    raw.normals = Some(normals);
    raw
}

/// A wine glass (m): a foot 70 mm across, a stem, a bowl 80 mm across and
/// 110 mm deep with a 2 mm wall, 190 mm tall, as one closed solid of
/// revolution (the bowl's inside is part of its surface).
pub fn wine_glass(segments: u32) -> RawMesh {
    let mut p = vec![Vec2::new(0.0, 0.0)];
    // The foot's underside and rim.
    p.extend([(0.035, 0.0), (0.0355, 0.0015), (0.035, 0.003)].map(|(r, z)| Vec2::new(r, z)));
    // The foot's top, rising into the stem.
    for k in 1..=8 {
        let s = k as f32 / 8.0;
        let r = 0.035 - (0.035 - 0.005) * s.powf(0.6);
        p.push(Vec2::new(r, 0.003 + 0.007 * s * s));
    }
    p.push(Vec2::new(0.004, 0.06));
    // The bowl's outside: a half-ellipse from the stem's top to the rim.
    let (bowl_base, depth, radius, wall) = (0.075, 0.11, 0.04, 0.002);
    for k in 0..=32 {
        let a = k as f32 / 32.0 * std::f32::consts::FRAC_PI_2;
        let r = (radius * a.sin()).max(0.005);
        let z = bowl_base + depth * (1.0 - a.cos()) * 0.92;
        p.push(Vec2::new(r, z));
    }
    // The rim: a half-round from the outside over to the inside.
    let rim = bowl_base + depth * 0.92;
    for k in 1..6 {
        let a = k as f32 / 6.0 * std::f32::consts::PI;
        p.push(Vec2::new(
            radius - 0.5 * wall * (1.0 - a.cos()),
            rim + 0.5 * wall * a.sin(),
        ));
    }
    // The inside, back down to the bowl's bottom on the axis.
    for k in (0..=32).rev() {
        let a = k as f32 / 32.0 * std::f32::consts::FRAC_PI_2;
        let r = (radius - wall) * a.sin();
        let z = bowl_base + wall * 2.5 + (depth - wall * 2.5) * (1.0 - a.cos()) * 0.92;
        if r > 0.0 {
            p.push(Vec2::new(r, z));
        }
    }
    p.push(Vec2::new(0.0, bowl_base + wall * 2.5));
    lathe(&p, segments)
}

/// A ring (m): a band of 42 mm inner radius, 3 mm thick and 12 mm tall,
/// its edges rounded by 1 mm, standing on z = 0.
pub fn ring(segments: u32) -> RawMesh {
    let (inner, outer, height, round) = (0.042, 0.045, 0.012, 0.001);
    let mut p = Vec::new();
    // Counter-clockwise in (r, z), so that the right of the travel is out.
    let corners = [
        (
            Vec2::new(outer - round, round),
            -std::f32::consts::FRAC_PI_2,
        ),
        (Vec2::new(outer - round, height - round), 0.0),
        (
            Vec2::new(inner + round, height - round),
            std::f32::consts::FRAC_PI_2,
        ),
        (Vec2::new(inner + round, round), std::f32::consts::PI),
    ];
    for (centre, start) in corners {
        for k in 0..=6 {
            let a = start + k as f32 / 6.0 * std::f32::consts::FRAC_PI_2;
            p.push(centre + round * Vec2::new(a.cos(), a.sin()));
        }
    }
    lathe(&p, segments)
}

/// A round gem (m): `facets` sides, 10 mm across the girdle, a table half
/// as wide, a crown 1.6 mm and a pavilion 4.3 mm high (a brilliant's
/// proportions), flat faces.
pub fn gem(facets: u32) -> RawMesh {
    let r = 0.005;
    let mut raw = RawMesh::default();
    let ring = |raw: &mut RawMesh, radius: f32, z: f32, offset: f32| {
        let first = raw.positions.len() as u32;
        for s in 0..facets {
            let a = TAU * (s as f32 + offset) / facets as f32;
            raw.positions
                .push(Vec3::new(radius * a.cos(), radius * a.sin(), z));
        }
        first
    };
    let culet = 0u32;
    raw.positions.push(Vec3::ZERO);
    let girdle_low = ring(&mut raw, r, 0.0043, 0.0);
    let girdle_high = ring(&mut raw, r, 0.0048, 0.0);
    let table = ring(&mut raw, 0.5 * r, 0.0048 + 0.0016, 0.5);
    let top = raw.positions.len() as u32;
    raw.positions.push(Vec3::new(0.0, 0.0, 0.0048 + 0.0016));
    for s in 0..facets {
        let t = (s + 1) % facets;
        raw.faces.push([culet, girdle_low + t, girdle_low + s]);
        raw.faces
            .push([girdle_low + s, girdle_low + t, girdle_high + t]);
        raw.faces
            .push([girdle_low + s, girdle_high + t, girdle_high + s]);
        // Crown: a kite between two girdle points and the table's corners.
        raw.faces
            .push([girdle_high + s, girdle_high + t, table + s]);
        raw.faces.push([table + s, girdle_high + t, table + t]);
        raw.faces.push([table + s, table + t, top]);
    }
    raw
}

/// `raw` as a binary little-endian PLY file: positions, normals when it
/// has them, triangles.
pub fn write_ply(raw: &RawMesh, out: &mut impl Write) -> std::io::Result<()> {
    let mut header = format!(
        "ply\nformat binary_little_endian 1.0\ncomment made by caustics (src/scene/mesh/make.rs)\n\
         element vertex {}\nproperty float x\nproperty float y\nproperty float z\n",
        raw.positions.len()
    );
    if raw.normals.is_some() {
        header.push_str("property float nx\nproperty float ny\nproperty float nz\n");
    }
    header.push_str(&format!(
        "element face {}\nproperty list uchar uint vertex_indices\nend_header\n",
        raw.faces.len()
    ));
    let mut bytes = header.into_bytes();
    for (i, p) in raw.positions.iter().enumerate() {
        for v in p.to_array() {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        if let Some(normals) = &raw.normals {
            for v in normals[i].to_array() {
                bytes.extend_from_slice(&v.to_le_bytes());
            }
        }
    }
    for f in &raw.faces {
        bytes.push(3);
        for v in f {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
    }
    out.write_all(&bytes)
}

/// `raw` as an ASCII OBJ file (with `vn` lines when it has normals).
pub fn write_obj(raw: &RawMesh, out: &mut impl Write) -> std::io::Result<()> {
    let mut text = String::from("# made by caustics (src/scene/mesh/make.rs)\n");
    for p in &raw.positions {
        text.push_str(&format!("v {} {} {}\n", p.x, p.y, p.z));
    }
    if let Some(normals) = &raw.normals {
        for n in normals {
            text.push_str(&format!("vn {} {} {}\n", n.x, n.y, n.z));
        }
    }
    for f in &raw.faces {
        let [a, b, c] = f.map(|v| v + 1);
        if raw.normals.is_some() {
            text.push_str(&format!("f {a}//{a} {b}//{b} {c}//{c}\n"));
        } else {
            text.push_str(&format!("f {a} {b} {c}\n"));
        }
    }
    out.write_all(text.as_bytes())
}

/// The example scenes' meshes, by file name (scenes/meshes/).
pub fn assets() -> Vec<(&'static str, RawMesh)> {
    vec![
        ("wine-glass.ply", wine_glass(256)),
        ("ring.ply", ring(256)),
        ("gem.ply", gem(16)),
    ]
}
