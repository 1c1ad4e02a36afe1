//! Triangle meshes: the user's own objects, read from OBJ or PLY
//! ([`load`]), placed in the scene by a transform, checked, given shading
//! normals, and ordered by their BVH ([`bvh`]) as the shaders trace them
//! (glsl/mesh.glsl; the reference: `reference::tracer`).

pub mod bvh;
pub mod load;
pub mod make;

use crate::abi::{GpuBvhNode, GpuTriangle, GpuTriangleNormals};
use glam::{Affine3A, Mat3, Vec3};

/// The most triangles of all meshes together: indices and texel offsets
/// stay in 32 bits, and a mesh stays under ~4 GiB on the device.
pub const MAX_TRIANGLES: usize = 1 << 25;

/// A mesh in world space, its triangles in BVH order.
#[derive(Clone, PartialEq)]
pub struct Mesh {
    /// The file it came from, for messages.
    pub name: String,
    pub triangles: Vec<[Vec3; 3]>,
    /// Unit shading normals at each triangle's corners; `None`: flat.
    pub normals: Option<Vec<[Vec3; 3]>>,
    /// Node 0 is the root; leaves index `triangles`.
    pub nodes: Vec<GpuBvhNode>,
    /// Every edge is shared by exactly two faces of opposite windings: the
    /// mesh encloses a volume and its faces agree on which side is out.
    pub closed: bool,
    /// FNV-1a of the triangles and normals, which `Debug` shows for them
    /// (a film's fingerprint is the scene's `Debug`: a million triangles as
    /// text would be 100 MB of it).
    pub content_hash: u64,
}

impl std::fmt::Debug for Mesh {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Mesh")
            .field("name", &self.name)
            .field("triangles", &self.triangles.len())
            .field("smooth", &self.normals.is_some())
            .field("closed", &self.closed)
            .field("content_hash", &format_args!("{:016x}", self.content_hash))
            .finish()
    }
}

/// What is wrong with a mesh's data, naming the element.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct MeshError(pub String);

/// A mesh as a file holds it: indexed vertices, optional vertex normals.
#[derive(Clone, Debug, Default)]
pub struct RawMesh {
    pub positions: Vec<Vec3>,
    pub normals: Option<Vec<Vec3>>,
    pub faces: Vec<[u32; 3]>,
}

/// How the shading normals are made.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shading {
    /// The geometric normal of each face.
    Flat,
    /// The file's vertex normals, or else angle-weighted from the faces
    /// around each vertex.
    Smooth,
}

impl Mesh {
    /// Places `raw` by `transform`, checks it and builds its BVH.
    pub fn new(
        name: &str,
        raw: RawMesh,
        transform: Affine3A,
        shading: Shading,
    ) -> Result<Self, MeshError> {
        let bad = |m: String| MeshError(m);
        if raw.faces.is_empty() {
            return Err(bad("it has no faces".into()));
        }
        if raw.faces.len() > MAX_TRIANGLES {
            return Err(bad(format!(
                "it has {} triangles; at most {MAX_TRIANGLES} are supported",
                raw.faces.len()
            )));
        }
        for (i, p) in raw.positions.iter().enumerate() {
            if !p.is_finite() {
                return Err(bad(format!("vertex {i} is not finite ({p})")));
            }
        }
        let vertices = raw.positions.len();
        for (f, face) in raw.faces.iter().enumerate() {
            if let Some(&v) = face.iter().find(|&&v| v as usize >= vertices) {
                return Err(bad(format!(
                    "triangle {f} uses vertex {v}, but there are {vertices} vertices"
                )));
            }
        }
        let linear = Mat3::from(transform.matrix3);
        let det = linear.determinant();
        if det == 0.0 || !det.is_finite() {
            return Err(bad("the transform is singular (a zero scale?)".into()));
        }
        let positions: Vec<Vec3> = raw
            .positions
            .iter()
            .map(|&p| transform.transform_point3(p))
            .collect();
        if let Some(p) = positions.iter().find(|p| !p.is_finite()) {
            return Err(bad(format!("a placed vertex is not finite ({p})")));
        }
        // A mirroring transform turns the windings over; turn them back so
        // that the geometric normal keeps pointing out.
        let mut faces = raw.faces.clone();
        if det < 0.0 {
            faces.iter_mut().for_each(|f| f.swap(1, 2));
        }
        for (f, face) in faces.iter().enumerate() {
            let [a, b, c] = face.map(|v| positions[v as usize]);
            let area2 = (b - a).cross(c - a).length();
            if area2 <= 0.0 || !area2.is_finite() {
                return Err(bad(format!(
                    "triangle {f} has zero area (vertices {}, {}, {}); remove it from the file",
                    face[0], face[1], face[2]
                )));
            }
        }
        let welded = weld(&positions);
        let (closed, volume) = closedness(&faces, &welded, &positions);
        if closed && volume < 0.0 {
            // Closed but wound inward throughout: out is the other side.
            faces.iter_mut().for_each(|f| f.swap(1, 2));
        }
        let corner_normals = match shading {
            Shading::Flat => None,
            Shading::Smooth => Some(match &raw.normals {
                Some(normals) => file_normals(normals, &faces, &linear)?,
                None => angle_weighted_normals(&faces, &welded, &positions),
            }),
        };
        let triangles: Vec<[Vec3; 3]> = faces
            .iter()
            .map(|f| f.map(|v| positions[v as usize]))
            .collect();
        let built = bvh::build(&triangles);
        let triangles: Vec<[Vec3; 3]> =
            built.order.iter().map(|&i| triangles[i as usize]).collect();
        let normals: Option<Vec<[Vec3; 3]>> =
            corner_normals.map(|n| built.order.iter().map(|&i| n[i as usize]).collect());
        let mut content: Vec<u8> = bytemuck::cast_slice(&triangles).to_vec();
        if let Some(n) = &normals {
            content.extend_from_slice(bytemuck::cast_slice(n));
        }
        Ok(Mesh {
            name: name.to_string(),
            triangles,
            normals,
            nodes: built.nodes,
            closed,
            content_hash: crate::hash::fnv1a(&content),
        })
    }

    pub fn bounds(&self) -> (Vec3, Vec3) {
        let root = &self.nodes[0];
        (Vec3::from(root.lo), Vec3::from(root.hi))
    }

    /// The texels this mesh takes on the device: its nodes, its triangles
    /// and (smooth) their normals.
    pub fn texels(&self) -> usize {
        let normals = if self.normals.is_some() { 3 } else { 0 };
        2 * self.nodes.len() + (3 + normals) * self.triangles.len()
    }
}

/// Where each of a scene's meshes sits in the mesh texels (one texel
/// buffer): all BVH nodes, then all triangles, then their normals (where
/// any mesh is smooth); each mesh's node and triangle indices moved by the
/// ones before.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MeshLayout {
    /// Each mesh's root node, in the order given.
    pub roots: Vec<u32>,
    /// Each mesh's first triangle.
    pub first_triangles: Vec<u32>,
    pub triangles_texel: u32,
    pub normals_texel: u32,
    /// Whether the normals are there.
    pub smooth: bool,
}

impl MeshLayout {
    pub fn of<'a>(meshes: impl IntoIterator<Item = &'a Mesh>) -> Self {
        let mut layout = MeshLayout::default();
        let (mut nodes, mut triangles) = (0u32, 0u32);
        for mesh in meshes {
            layout.roots.push(nodes);
            layout.first_triangles.push(triangles);
            nodes += mesh.nodes.len() as u32;
            triangles += mesh.triangles.len() as u32;
            layout.smooth |= mesh.normals.is_some();
        }
        layout.triangles_texel = 2 * nodes;
        layout.normals_texel = layout.triangles_texel + 3 * triangles;
        layout
    }

    /// The texels of the buffer, at least one (a buffer cannot be empty).
    pub fn texel_count(&self) -> u64 {
        let triangles = (self.normals_texel - self.triangles_texel) as u64;
        (self.normals_texel as u64 + if self.smooth { triangles } else { 0 }).max(1)
    }
}

/// The meshes' texels, laid out by [`MeshLayout`].
pub fn pack<'a>(meshes: impl IntoIterator<Item = &'a Mesh> + Clone) -> Vec<u8> {
    let layout = MeshLayout::of(meshes.clone());
    let mut bytes = Vec::with_capacity(layout.texel_count() as usize * 16);
    for (mesh, (&node_base, &tri_base)) in meshes
        .clone()
        .into_iter()
        .zip(layout.roots.iter().zip(&layout.first_triangles))
    {
        use crate::abi::{BVH_END, BVH_INTERIOR, BVH_NEXT_MASK};
        let moved = |next: u32| {
            if next == BVH_END {
                next
            } else {
                next + node_base
            }
        };
        for node in &mesh.nodes {
            let mut n = *node;
            if n.count & BVH_INTERIOR != 0 {
                n.first = moved(n.first);
            } else {
                n.first += tri_base;
                n.count = (n.count & !BVH_NEXT_MASK) | moved(n.count & BVH_NEXT_MASK);
            }
            bytes.extend_from_slice(bytemuck::bytes_of(&n));
        }
    }
    for mesh in meshes.clone() {
        for t in &mesh.triangles {
            let g = GpuTriangle {
                v0: t[0].into(),
                v1: t[1].into(),
                v2: t[2].into(),
                ..Default::default()
            };
            bytes.extend_from_slice(bytemuck::bytes_of(&g));
        }
    }
    if layout.smooth {
        for mesh in meshes {
            for i in 0..mesh.triangles.len() {
                // A flat mesh's are never read.
                let g = mesh
                    .normals
                    .as_ref()
                    .map_or(GpuTriangleNormals::default(), |n| GpuTriangleNormals {
                        n0: n[i][0].into(),
                        n1: n[i][1].into(),
                        n2: n[i][2].into(),
                        ..Default::default()
                    });
                bytes.extend_from_slice(bytemuck::bytes_of(&g));
            }
        }
    }
    bytes.resize(layout.texel_count() as usize * 16, 0);
    bytes
}

/// Each vertex's first vertex at the same position: faces that share a
/// corner by position share it, whatever the file's indexing (OBJ files
/// split vertices at texture seams). By sorting, not hashing: ~10x faster
/// on a million vertices.
fn weld(positions: &[Vec3]) -> Vec<u32> {
    // -0.0 and 0.0 are one position.
    let key = |i: u32| {
        (positions[i as usize] + Vec3::ZERO)
            .to_array()
            .map(f32::to_bits)
    };
    let mut order: Vec<u32> = (0..positions.len() as u32).collect();
    order.sort_unstable_by_key(|&i| (key(i), i));
    let mut welded = vec![0u32; positions.len()];
    let mut first = 0;
    for (k, &i) in order.iter().enumerate() {
        if k == 0 || key(i) != key(order[k - 1]) {
            first = i;
        }
        welded[i as usize] = first;
    }
    welded
}

/// Whether every edge (by welded vertices) is used once in each direction,
/// and the signed volume the faces enclose.
fn closedness(faces: &[[u32; 3]], welded: &[u32], positions: &[Vec3]) -> (bool, f64) {
    // Each edge as (low, high) and whether it runs low to high.
    let mut edges: Vec<(u64, bool)> = Vec::with_capacity(faces.len() * 3);
    let mut volume = 0.0f64;
    for f in faces {
        let w = f.map(|v| welded[v as usize]);
        for k in 0..3 {
            let (a, b) = (w[k], w[(k + 1) % 3]);
            edges.push((((a.min(b) as u64) << 32) | a.max(b) as u64, a < b));
        }
        let [a, b, c] = f.map(|v| positions[v as usize].as_dvec3());
        volume += a.dot(b.cross(c)) / 6.0;
    }
    edges.sort_unstable();
    let closed = edges.len().is_multiple_of(2)
        && edges
            .chunks_exact(2)
            .all(|pair| pair[0].0 == pair[1].0 && pair[0].1 != pair[1].1)
        && edges
            .windows(3)
            .all(|w| !(w[0].0 == w[1].0 && w[1].0 == w[2].0));
    (closed, volume)
}

/// The file's vertex normals at each face's corners, in world space (the
/// inverse transpose), unit length.
fn file_normals(
    normals: &[Vec3],
    faces: &[[u32; 3]],
    linear: &Mat3,
) -> Result<Vec<[Vec3; 3]>, MeshError> {
    let to_world = linear.inverse().transpose();
    let mut world = Vec::with_capacity(normals.len());
    for (i, n) in normals.iter().enumerate() {
        let w = to_world * *n;
        if !w.is_finite() || w.length_squared() == 0.0 {
            return Err(MeshError(format!(
                "vertex {i}'s normal {n} is zero or not finite; fix it or set smooth = false"
            )));
        }
        world.push(w.normalize());
    }
    Ok(faces.iter().map(|f| f.map(|v| world[v as usize])).collect())
}

/// Vertex normals as the faces around each (welded) vertex weight them by
/// their angle there (Thürmer and Wüthrich 1998), at each face's corners.
fn angle_weighted_normals(
    faces: &[[u32; 3]],
    welded: &[u32],
    positions: &[Vec3],
) -> Vec<[Vec3; 3]> {
    let mut sums = vec![Vec3::ZERO; positions.len()];
    for f in faces {
        let p = f.map(|v| positions[v as usize]);
        let n = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
        for k in 0..3 {
            let (a, b) = (p[(k + 1) % 3] - p[k], p[(k + 2) % 3] - p[k]);
            let angle = a.angle_between(b);
            if angle.is_finite() {
                sums[welded[f[k] as usize] as usize] += angle * n;
            }
        }
    }
    faces
        .iter()
        .map(|f| {
            let p = f.map(|v| positions[v as usize]);
            let face = (p[1] - p[0]).cross(p[2] - p[0]).normalize();
            f.map(|v| {
                sums[welded[v as usize] as usize]
                    .try_normalize()
                    .unwrap_or(face)
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tetrahedron() -> RawMesh {
        RawMesh {
            positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z],
            normals: None,
            faces: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        }
    }

    #[test]
    fn a_tetrahedron_is_closed_and_outward() {
        let m = Mesh::new("t", tetrahedron(), Affine3A::IDENTITY, Shading::Flat).unwrap();
        assert!(m.closed);
        let centre = Vec3::splat(0.25);
        for t in &m.triangles {
            let n = (t[1] - t[0]).cross(t[2] - t[0]);
            assert!(n.dot(t[0] - centre) > 0.0, "face wound inward: {t:?}");
        }
    }

    #[test]
    fn inward_and_mirrored_meshes_are_turned_outward() {
        let mut inward = tetrahedron();
        inward.faces.iter_mut().for_each(|f| f.swap(1, 2));
        let mirror = Affine3A::from_scale(Vec3::new(-1.0, 1.0, 1.0));
        for (raw, transform) in [(inward, Affine3A::IDENTITY), (tetrahedron(), mirror)] {
            let m = Mesh::new("t", raw, transform, Shading::Flat).unwrap();
            let centre: Vec3 = m.triangles.iter().flatten().sum::<Vec3>() / 12.0;
            for t in &m.triangles {
                let n = (t[1] - t[0]).cross(t[2] - t[0]);
                assert!(n.dot(t[0] - centre) > 0.0);
            }
        }
    }

    #[test]
    fn an_open_mesh_is_not_closed() {
        let mut raw = tetrahedron();
        raw.faces.pop();
        let m = Mesh::new("t", raw, Affine3A::IDENTITY, Shading::Smooth).unwrap();
        assert!(!m.closed);
        let normals = m.normals.unwrap();
        assert!(normals
            .iter()
            .flatten()
            .all(|n| (n.length() - 1.0).abs() < 1e-5));
    }

    /// The generated assets are closed, outward, and their file normals
    /// agree with their faces.
    #[test]
    fn the_made_meshes_are_closed_solids() {
        for (name, raw) in [
            ("icosphere", make::icosphere(3)),
            ("wine glass", make::wine_glass(64)),
            ("ring", make::ring(64)),
            ("gem", make::gem(16)),
        ] {
            let m = Mesh::new(name, raw, Affine3A::IDENTITY, Shading::Smooth).unwrap();
            assert!(m.closed, "{name} is not closed");
            let mut disagree = 0;
            for (t, n) in m.triangles.iter().zip(m.normals.as_ref().unwrap()) {
                let g = (t[1] - t[0]).cross(t[2] - t[0]).normalize();
                disagree += n.iter().filter(|n| n.dot(g) < 0.0).count();
            }
            assert_eq!(disagree, 0, "{name}: shading normals against the faces");
        }
    }

    /// `Debug` (what a film's fingerprint reads) is short and changes with
    /// the content.
    #[test]
    fn debug_is_short_and_follows_the_content() {
        let a = Mesh::new("t", tetrahedron(), Affine3A::IDENTITY, Shading::Flat).unwrap();
        let mut moved = tetrahedron();
        moved.positions[3].z = 1.5;
        let b = Mesh::new("t", moved, Affine3A::IDENTITY, Shading::Flat).unwrap();
        let (da, db) = (format!("{a:?}"), format!("{b:?}"));
        assert_ne!(da, db);
        assert!(da.len() < 200, "{da}");
    }

    #[test]
    fn bad_meshes_name_the_element() {
        let mut raw = tetrahedron();
        raw.faces[2] = [0, 3, 9];
        let e = Mesh::new("t", raw, Affine3A::IDENTITY, Shading::Flat).unwrap_err();
        assert!(e.0.contains("triangle 2 uses vertex 9"), "{e}");
        let mut raw = tetrahedron();
        raw.positions[1].y = f32::NAN;
        let e = Mesh::new("t", raw, Affine3A::IDENTITY, Shading::Flat).unwrap_err();
        assert!(e.0.contains("vertex 1"), "{e}");
        let mut raw = tetrahedron();
        raw.faces[1] = [0, 1, 1];
        let e = Mesh::new("t", raw, Affine3A::IDENTITY, Shading::Flat).unwrap_err();
        assert!(e.0.contains("triangle 1 has zero area"), "{e}");
        let e = Mesh::new(
            "t",
            tetrahedron(),
            Affine3A::from_scale(Vec3::ZERO),
            Shading::Flat,
        )
        .unwrap_err();
        assert!(e.0.contains("singular"), "{e}");
    }
}
