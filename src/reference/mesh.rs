//! `glsl/mesh.glsl` on the CPU: a ray through a mesh's BVH, read from the
//! same texels the device reads, the same watertight triangle test.

use super::*;
use crate::abi::{
    GpuBvhNode, GpuTriangle, GpuTriangleNormals, BVH_END, BVH_INTERIOR, BVH_LEAF_SHIFT,
    BVH_NEXT_MASK,
};

/// Texels of 16 bytes, as abi.glsl's `*_TEXELS`.
const NODE_TEXELS: u32 = (std::mem::size_of::<GpuBvhNode>() / 16) as u32;
const TRIANGLE_TEXELS: u32 = (std::mem::size_of::<GpuTriangle>() / 16) as u32;
const NORMALS_TEXELS: u32 = (std::mem::size_of::<GpuTriangleNormals>() / 16) as u32;

/// `ray_shear` in glsl/mesh.glsl: the rows of the shear.
pub(super) fn ray_shear(d: Vec3) -> [Vec3; 3] {
    let a = d.abs();
    let (mut ex, mut ey, ez) = if a.x >= a.y && a.x >= a.z {
        (Vec3::Y, Vec3::Z, Vec3::X)
    } else if a.y >= a.z {
        (Vec3::Z, Vec3::X, Vec3::Y)
    } else {
        (Vec3::X, Vec3::Y, Vec3::Z)
    };
    let dz = d.dot(ez);
    if dz < 0.0 {
        std::mem::swap(&mut ex, &mut ey);
    }
    let sz = 1.0 / dz;
    [
        ex - (d.dot(ex) * sz) * ez,
        ey - (d.dot(ey) * sz) * ez,
        sz * ez,
    ]
}

/// `node_span` in glsl/mesh.glsl.
fn node_span(o: Vec3, inv: Vec3, lo: Vec3, hi: Vec3) -> (f32, f32) {
    let (t0, t1) = ((lo - o) * inv, (hi - o) * inv);
    (
        t0.min(t1).max_element(),
        t0.max(t1).min_element() * (1.0 + 2.0 * 1.8e-7),
    )
}

impl SceneTracer<'_> {
    fn mesh_vec3(&self, texel: u32) -> Vec3 {
        let t = self.assets[texel as usize];
        Vec3::new(
            f32::from_bits(t[0]),
            f32::from_bits(t[1]),
            f32::from_bits(t[2]),
        )
    }

    /// `intersect_triangle` in glsl/mesh.glsl: (t, corner weights).
    pub(super) fn intersect_triangle(
        &self,
        shear: &[Vec3; 3],
        o: Vec3,
        tri: u32,
        t_best: f32,
    ) -> Option<(f32, Vec3)> {
        let at = self.scene.mesh_triangles_texel + TRIANGLE_TEXELS * tri;
        let sheared = |p: Vec3| {
            let q = p - o;
            Vec3::new(shear[0].dot(q), shear[1].dot(q), shear[2].dot(q))
        };
        let a = sheared(self.mesh_vec3(at));
        let b = sheared(self.mesh_vec3(at + 1));
        let c = sheared(self.mesh_vec3(at + 2));
        let u = c.x * b.y - c.y * b.x;
        let v = a.x * c.y - a.y * c.x;
        let w = b.x * a.y - b.y * a.x;
        if (u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0) {
            return None;
        }
        let det = u + v + w;
        if det == 0.0 {
            return None;
        }
        let t = (u * a.z + v * b.z + w * c.z) / det;
        (t > 0.0 && t < t_best).then(|| (t, Vec3::new(u, v, w) / det))
    }

    /// `intersect_mesh` in glsl/mesh.glsl: (t, triangle, corner weights)
    /// of the nearest hit in (0, t_best), or with `any_hit` the first found.
    pub fn intersect_mesh(
        &self,
        prim: &GpuPrimitive,
        o: Vec3,
        d: Vec3,
        t_best: f32,
        any_hit: bool,
    ) -> Option<(f32, u32, Vec3)> {
        let inv = d.recip();
        let shear = ray_shear(d);
        let mut t = t_best;
        let mut found = None;
        let mut node = prim.planes;
        let bits = |t: [u32; 4]| {
            Vec3::new(
                f32::from_bits(t[0]),
                f32::from_bits(t[1]),
                f32::from_bits(t[2]),
            )
        };
        while node != BVH_END {
            let (na, nb) = (
                self.assets[(NODE_TEXELS * node) as usize],
                self.assets[(NODE_TEXELS * node + 1) as usize],
            );
            let (enter, exit) = node_span(o, inv, bits(na), bits(nb));
            let hit = enter <= exit && exit > 0.0 && enter < t;
            let interior = nb[3] & BVH_INTERIOR != 0;
            if hit && !interior {
                let first = na[3];
                for tri in first..first + (nb[3] >> BVH_LEAF_SHIFT) {
                    if let Some((th, w)) = self.intersect_triangle(&shear, o, tri, t) {
                        t = th;
                        found = Some((th, tri, w));
                    }
                }
                if any_hit && found.is_some() {
                    return found;
                }
            }
            node = if hit && interior {
                node + 1
            } else if interior {
                na[3]
            } else {
                nb[3] & BVH_NEXT_MASK
            };
        }
        found
    }

    /// The nearest of the triangles `range` (of the mesh texels) in
    /// (0, t_best), every one tested: what the BVH must find.
    pub fn intersect_triangles(
        &self,
        range: std::ops::Range<u32>,
        o: Vec3,
        d: Vec3,
        t_best: f32,
    ) -> Option<(f32, u32, Vec3)> {
        let shear = ray_shear(d);
        let mut found = None;
        let mut t = t_best;
        for tri in range {
            if let Some((th, w)) = self.intersect_triangle(&shear, o, tri, t) {
                t = th;
                found = Some((th, tri, w));
            }
        }
        found
    }

    /// `triangle_normal` in glsl/mesh.glsl.
    pub(super) fn triangle_normal(&self, tri: u32) -> Vec3 {
        let at = self.scene.mesh_triangles_texel + TRIANGLE_TEXELS * tri;
        let a = self.mesh_vec3(at);
        (self.mesh_vec3(at + 1) - a)
            .cross(self.mesh_vec3(at + 2) - a)
            .normalize()
    }

    /// `triangle_shading_normal` in glsl/mesh.glsl.
    pub(super) fn triangle_shading_normal(&self, tri: u32, w: Vec3) -> Vec3 {
        let at = self.scene.mesh_normals_texel + NORMALS_TEXELS * tri;
        (w.x * self.mesh_vec3(at) + w.y * self.mesh_vec3(at + 1) + w.z * self.mesh_vec3(at + 2))
            .normalize()
    }
}
