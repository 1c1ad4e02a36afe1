// Triangle meshes: a ray through a mesh's BVH (src/scene/mesh/bvh.rs), the
// nodes and triangles read from the asset texels (nodes from 0,
// triangles from scene.mesh_triangles_texel, smooth normals from
// scene.mesh_normals_texel), threaded: no stack (src/scene/mesh/bvh.rs).
// The triangle test is watertight (Woop, Benthin and Wald 2013): a ray
// through an edge or a vertex that triangles share hits one of them, so a
// closed glass leaks no light through its seams. Its twin is
// `reference::mesh`.
// A part of scene.glsl, which includes it after the scene's data.

#ifndef CAUSTICS_MESH_GLSL
#define CAUSTICS_MESH_GLSL

vec3 mesh_vec3(uint texel) {
    return uintBitsToFloat(texelFetch(asset_texels, int(texel)).xyz);
}

// The shear that takes the ray to the +z axis through the origin: with
// kz the axis of |d|'s largest component, rows e_kx - Sx e_kz,
// e_ky - Sy e_kz, Sz e_kz (kx, ky swapped where d[kz] < 0, keeping the
// winding). By selects, not by indexing with kz: on lavapipe a vector
// indexed by a per-lane value goes through memory.
mat3 ray_shear(vec3 d) {
    vec3 a = abs(d);
    vec3 ex, ey, ez;
    if (a.x >= a.y && a.x >= a.z) {
        ex = vec3(0.0, 1.0, 0.0);
        ey = vec3(0.0, 0.0, 1.0);
        ez = vec3(1.0, 0.0, 0.0);
    } else if (a.y >= a.z) {
        ex = vec3(0.0, 0.0, 1.0);
        ey = vec3(1.0, 0.0, 0.0);
        ez = vec3(0.0, 1.0, 0.0);
    } else {
        ex = vec3(1.0, 0.0, 0.0);
        ey = vec3(0.0, 1.0, 0.0);
        ez = vec3(0.0, 0.0, 1.0);
    }
    // Dot products with unit axes are exact: the components themselves.
    float dz = dot(d, ez);
    if (dz < 0.0) {
        vec3 e = ex;
        ex = ey;
        ey = e;
    }
    float sz = 1.0 / dz;
    vec3 r0 = ex - (dot(d, ex) * sz) * ez;
    vec3 r1 = ey - (dot(d, ey) * sz) * ez;
    vec3 r2 = sz * ez;
    return transpose(mat3(r0, r1, r2));
}

// Triangle `tri` against the sheared ray: its t in (0, t_best) and the
// barycentric weights of its corners.
bool intersect_triangle(mat3 shear, vec3 o, uint tri, uint triangles_texel, float t_best,
                        out float t, out vec3 weights) {
    uint at = triangles_texel + TRIANGLE_TEXELS * tri;
    // `precise`: no fused operations, so that a vertex two triangles share
    // lands on the same point for both, and an edge's function is the
    // same number with the opposite sign.
    precise vec3 a = shear * (mesh_vec3(at) - o);
    precise vec3 b = shear * (mesh_vec3(at + 1u) - o);
    precise vec3 c = shear * (mesh_vec3(at + 2u) - o);
    precise float u = c.x * b.y - c.y * b.x;
    precise float v = a.x * c.y - a.y * c.x;
    precise float w = b.x * a.y - b.y * a.x;
    t = t_best;
    weights = vec3(0.0);
    if ((u < 0.0 || v < 0.0 || w < 0.0) && (u > 0.0 || v > 0.0 || w > 0.0)) {
        return false;
    }
    float det = u + v + w;
    if (det == 0.0) {
        return false;
    }
    float th = (u * a.z + v * b.z + w * c.z) / det;
    if (!(th > 0.0 && th < t_best)) {
        return false;
    }
    t = th;
    weights = vec3(u, v, w) / det;
    return true;
}

// [t_enter, t_exit] of the box, the exit moved out by 2 gamma(3) (pbrt-v4)
// so that rounding never lets a ray slip between a box and its triangles.
vec2 node_span(vec3 o, vec3 inv, vec3 lo, vec3 hi) {
    vec3 t0 = (lo - o) * inv;
    vec3 t1 = (hi - o) * inv;
    vec3 tmin = min(t0, t1);
    vec3 tmax = max(t0, t1);
    return vec2(max(max(tmin.x, tmin.y), tmin.z),
                min(min(tmax.x, tmax.y), tmax.z) * (1.0 + 2.0 * 1.8e-7));
}

// The mesh's nearest triangle in (0, t_best), or with `any_hit` the first
// one found (a shadow ray's answer): the threaded BVH walked from its root,
// into a node's first child where its box is hit, else to its next node.
bool intersect_mesh(Primitive prim, vec3 o, vec3 d, float t_best, bool any_hit, out float t,
                    out uint triangle, out vec3 weights) {
    t = t_best;
    triangle = 0u;
    weights = vec3(0.0);
    vec3 inv = 1.0 / d;
    mat3 shear = ray_shear(d);
    uint triangles_texel = scene.mesh_triangles_texel;
    uint node = prim.planes;
    bool found = false;
    // One loop whose every step tests either one node or one triangle of
    // the leaf in hand, so that the lanes of a SIMD device that are in
    // leaves and those still descending advance together (a leaf's loop
    // inside the node loop would run to the longest leaf at every step).
    uint tri = 0u;
    uint tri_end = 0u;
    while (tri < tri_end || node != BVH_END) {
        if (tri < tri_end) {
            float th;
            vec3 w;
            if (intersect_triangle(shear, o, tri, triangles_texel, t, th, w)) {
                t = th;
                triangle = tri;
                weights = w;
                found = true;
                if (any_hit) {
                    return true;
                }
            }
            ++tri;
            continue;
        }
        uvec4 na = texelFetch(asset_texels, int(BVH_NODE_TEXELS * node));
        uvec4 nb = texelFetch(asset_texels, int(BVH_NODE_TEXELS * node + 1u));
        vec2 span = node_span(o, inv, uintBitsToFloat(na.xyz), uintBitsToFloat(nb.xyz));
        bool hit = span.x <= span.y && span.y > 0.0 && span.x < t;
        bool interior = (nb.w & BVH_INTERIOR) != 0u;
        if (hit && !interior) {
            tri = na.w;
            tri_end = na.w + (nb.w >> BVH_LEAF_SHIFT);
        }
        node = hit && interior ? node + 1u : (interior ? na.w : nb.w & BVH_NEXT_MASK);
    }
    return found;
}

// The triangle's geometric normal: outward for a closed mesh (the loader
// winds every face so).
vec3 triangle_normal(uint tri) {
    uint at = scene.mesh_triangles_texel + TRIANGLE_TEXELS * tri;
    vec3 a = mesh_vec3(at);
    return normalize(cross(mesh_vec3(at + 1u) - a, mesh_vec3(at + 2u) - a));
}

// The shading normal at `weights` of a smooth triangle: its corners'
// normals interpolated.
vec3 triangle_shading_normal(uint tri, vec3 weights) {
    uint at = scene.mesh_normals_texel + TRIANGLE_NORMALS_TEXELS * tri;
    vec3 n = weights.x * mesh_vec3(at) + weights.y * mesh_vec3(at + 1u) +
             weights.z * mesh_vec3(at + 2u);
    return normalize(n);
}

#endif
