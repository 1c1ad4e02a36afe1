//! Convex polyhedra given by their bounding planes: exact, closed and cheap
//! to intersect (a ray clips against each half-space), the shape of a prism.

use crate::abi::MAX_CONVEX_PLANES;
use crate::limits::shown;
use glam::{Vec3, Vec4};

/// The points p with dot(n, p) <= d for every plane (n, d), n unit and
/// outward; built only when they enclose a bounded, non-empty volume.
#[derive(Clone, Debug, PartialEq)]
pub struct Convex {
    planes: Vec<Vec4>,
    bounds: (Vec3, Vec3),
}

impl Convex {
    /// From planes (normal, offset): normals need not be unit. Refused with
    /// the reason when they are too few or too many, or leave the volume
    /// empty or unbounded.
    pub fn new(planes: &[(Vec3, f32)]) -> Result<Self, String> {
        if planes.len() < 4 || planes.len() > MAX_CONVEX_PLANES as usize {
            return Err(format!(
                "a convex shape needs 4 to {MAX_CONVEX_PLANES} planes, got {}",
                planes.len()
            ));
        }
        let mut unit = Vec::with_capacity(planes.len());
        for (i, &(n, d)) in planes.iter().enumerate() {
            let len = n.length();
            if len.is_nan() || len <= 1e-6 {
                return Err(format!(
                    "plane {i}'s normal [{}, {}, {}] is too short to have a direction (length \
                     {}): give each plane a normal of length 1e-6 or more, pointing outward",
                    shown(n.x as f64),
                    shown(n.y as f64),
                    shown(n.z as f64),
                    shown(len as f64)
                ));
            }
            unit.push((n / len).extend(d / len));
        }
        // The vertices: every triple of planes meeting at one point inside
        // all the others.
        let inside = |p: Vec3| unit.iter().all(|q| q.truncate().dot(p) <= q.w + 1e-4);
        let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
        let mut vertices = 0;
        for i in 0..unit.len() {
            for j in i + 1..unit.len() {
                for k in j + 1..unit.len() {
                    let (a, b, c) = (unit[i], unit[j], unit[k]);
                    let (na, nb, nc) = (a.truncate(), b.truncate(), c.truncate());
                    let det = na.dot(nb.cross(nc));
                    if det.abs() < 1e-6 {
                        continue;
                    }
                    let p = (a.w * nb.cross(nc) + b.w * nc.cross(na) + c.w * na.cross(nb)) / det;
                    if inside(p) {
                        lo = lo.min(p);
                        hi = hi.max(p);
                        vertices += 1;
                    }
                }
            }
        }
        if vertices < 4 || (hi - lo).min_element() <= 1e-5 {
            return Err(
                "the planes enclose no closed volume: give planes that bound it \
                        on every side, each normal pointing outward (the shape is where \
                        dot(normal, p) <= offset for all of them)"
                    .into(),
            );
        }
        // Bounded: no direction is inside every half-space's recession cone.
        // A vertex's bounds suffice when the polyhedron is bounded; test a
        // point just beyond them along every axis to catch the unbounded.
        let centre = 0.5 * (lo + hi);
        let reach = (hi - lo).max_element() * 4.0 + 1.0;
        for dir in [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z] {
            if inside(centre + reach * dir) {
                return Err("the planes leave the shape open (unbounded); add planes \
                            that close it"
                    .into());
            }
        }
        Ok(Self {
            planes: unit,
            bounds: (lo, hi),
        })
    }

    /// Unit outward normals (xyz) and offsets (w).
    pub fn planes(&self) -> &[Vec4] {
        &self.planes
    }

    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.bounds
    }

    /// A triangular prism: the triangle `a, b, c` (counter-clockwise or not)
    /// swept along `axis` from the triangle's plane.
    pub fn prism(a: Vec3, b: Vec3, c: Vec3, axis: Vec3) -> Result<Self, String> {
        let n = (b - a).cross(c - a);
        if n.length_squared() < 1e-12 || axis.length_squared() < 1e-12 {
            return Err("the triangle or the axis is degenerate".into());
        }
        // An axis in the triangle's plane sweeps no volume (its side
        // faces would have no normal).
        if n.normalize().dot(axis.normalize()).abs() < 1e-3 {
            return Err(
                "the axis lies in the triangle's plane, so the prism has no volume: give an \
                 axis out of the triangle's plane (e.g. along its normal)"
                    .into(),
            );
        }
        let centroid = (a + b + c) / 3.0 + 0.5 * axis;
        let mut planes = Vec::new();
        let mut outward = |normal: Vec3, point: Vec3| {
            let normal = if normal.dot(point - centroid) < 0.0 {
                -normal
            } else {
                normal
            };
            planes.push((normal, normal.dot(point)));
        };
        outward(n, a);
        outward(-n, a + axis);
        for (p, q) in [(a, b), (b, c), (c, a)] {
            outward((q - p).cross(axis), p);
        }
        Self::new(&planes)
    }
}
