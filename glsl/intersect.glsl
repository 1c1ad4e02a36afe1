// Ray against the scene: primitives, the water, the nearest hit, and
// occlusion for shadow rays.
// A part of scene.glsl, which includes it after the scene's data.

#ifndef CAUSTICS_INTERSECT_GLSL
#define CAUSTICS_INTERSECT_GLSL

// A convex polyhedron: the ray clipped by each half-space (Haines 1991);
// the entry if the ray starts outside, else the exit.
bool intersect_convex(Primitive prim, vec3 o, vec3 d, float t_best, out float t, out vec3 n) {
    t = t_best;
    n = vec3(0.0, 0.0, 1.0);
    vec2 span = box_interval(o, d, prim.a, prim.b);
    if (span.x > span.y || span.y <= 0.0 || span.x >= t_best) {
        return false;
    }
    float t_in = -INF;
    float t_out = INF;
    vec3 n_in = vec3(0.0, 0.0, 1.0);
    vec3 n_out = vec3(0.0, 0.0, 1.0);
    uint first = prim.planes & 0xffffu;
    uint count = prim.planes >> 16;
    for (uint k = 0u; k < count; ++k) {
        Plane pl = plane_at(first + k);
        float denom = dot(pl.normal, d);
        float dist = pl.offset - dot(pl.normal, o);  // > 0: o inside this plane
        if (abs(denom) < 1.0e-12) {
            if (dist < 0.0) {
                return false;
            }
            continue;
        }
        float th = dist / denom;
        if (denom < 0.0) {
            if (th > t_in) {
                t_in = th;
                n_in = pl.normal;
            }
        } else if (th < t_out) {
            t_out = th;
            n_out = pl.normal;
        }
    }
    if (t_in > t_out) {
        return false;
    }
    float th = t_in > 0.0 ? t_in : t_out;
    if (th <= 0.0 || th >= t_best) {
        return false;
    }
    t = th;
    n = t_in > 0.0 ? n_in : n_out;
    return true;
}

// The nearest t in (0, t_best) where the ray meets the primitive, with the
// geometric normal there; false if none. Meshes are intersect_mesh's.
bool intersect_primitive(Primitive prim, vec3 o, vec3 d, float t_best, out float t, out vec3 n) {
    t = t_best;
    n = vec3(0.0, 0.0, 1.0);
    if (is_shape(prim, SHAPE_RECT) || is_shape(prim, SHAPE_PLANE)) {
        float denom = dot(d, prim.n);
        if (abs(denom) < 1.0e-12) {
            return false;
        }
        float th = dot(prim.a - o, prim.n) / denom;
        if (th <= 0.0 || th >= t_best) {
            return false;
        }
        if (is_shape(prim, SHAPE_RECT)) {
            vec3 q = o + th * d - prim.a;
            float u = dot(q, prim.b);
            float v = dot(q, prim.c);
            if (abs(u) > 0.5 || abs(v) > 0.5) {
                return false;
            }
        }
        t = th;
        n = prim.n;
        return true;
    }
    if (is_shape(prim, SHAPE_BOX)) {
        vec2 span = box_interval(o, d, prim.a, prim.b);
        if (span.x > span.y) {
            return false;
        }
        float th = span.x > 0.0 ? span.x : span.y;
        if (th <= 0.0 || th >= t_best) {
            return false;
        }
        // The face hit: the axis where the point sits on the box's boundary.
        vec3 p = o + th * d;
        vec3 centre = 0.5 * (prim.a + prim.b);
        vec3 half_size = 0.5 * (prim.b - prim.a);
        vec3 rel = (p - centre) / half_size;
        vec3 a = abs(rel);
        int axis = a.x >= a.y && a.x >= a.z ? 0 : (a.y >= a.z ? 1 : 2);
        t = th;
        n = vec3(0.0);
        n[axis] = rel[axis] >= 0.0 ? 1.0 : -1.0;
        return true;
    }
    if (is_shape(prim, SHAPE_CONVEX)) {
        return intersect_convex(prim, o, d, t_best, t, n);
    }
    if (!is_shape(prim, SHAPE_SPHERE)) {
        return false;
    }
    vec3 oc = o - prim.a;
    float b = dot(oc, d);
    float c = dot(oc, oc) - prim.radius * prim.radius;
    float disc = b * b - c;
    if (disc < 0.0) {
        return false;
    }
    float s = sqrt(disc);
    float th = -b - s > 0.0 ? -b - s : -b + s;
    if (th <= 0.0 || th >= t_best) {
        return false;
    }
    t = th;
    n = (o + th * d - prim.a) / prim.radius;
    return true;
}

Hit intersect_scene(vec3 o, vec3 d, float t_max) {
    Hit hit;
    hit.t = t_max;
    hit.material = HIT_NONE;
    hit.position = vec3(0.0);
    hit.normal = vec3(0.0, 0.0, 1.0);
    // The mesh triangle hit (~0u: none), its weights, and whether smooth.
    uint triangle = ~0u;
    vec3 weights = vec3(0.0);
    bool smooth_mesh = false;
    [[unroll]] for (uint i = 0u; i < primitive_count(); ++i) {
        Primitive prim = primitive(i);
        float t;
        if (is_shape(prim, SHAPE_MESH)) {
            uint tri;
            vec3 w;
            if (intersect_mesh(prim, o, d, hit.t, false, t, tri, w)) {
                hit.t = t;
                hit.material = prim.material;
                triangle = tri;
                weights = w;
                smooth_mesh = prim.radius > 0.0;
            }
            continue;
        }
        vec3 n;
        if (intersect_primitive(prim, o, d, hit.t, t, n)) {
            hit.t = t;
            hit.normal = n;
            hit.material = prim.material;
            triangle = ~0u;
        }
    }
    float t_water;
    if (intersect_water(o, d, hit.t, t_water)) {
        hit.t = t_water;
        hit.material = HIT_WATER;
        triangle = ~0u;
    }
    hit.shading = hit.normal;
    if (hit.material != HIT_NONE) {
        hit.position = o + hit.t * d;
        if (scene_has(FEATURE_WATER) && hit.material == HIT_WATER) {
            hit.normal = water_normal(hit.position.xy);
            hit.shading = hit.normal;
        }
        if (scene_has(FEATURE_SHAPE(SHAPE_MESH)) && triangle != ~0u) {
            hit.normal = triangle_normal(triangle);
            hit.shading = hit.normal;
            if (smooth_mesh) {
                vec3 s = triangle_shading_normal(triangle, weights);
                hit.shading = dot(s, hit.normal) < 0.0 ? -s : s;
            }
        }
    }
    return hit;
}

// Whether the water blocks the segment [0, t_max] of the ray: whether phi
// changes sign along it. It needs no phi at all when the segment crosses the
// slab from its bottom to its top face (phi <= 0 below the slab, >= 0 above
// it).
bool water_occludes(vec3 o, vec3 d, float t_max) {
    if (!has_water()) {
        return false;
    }
    vec2 span = water_span(o, d, t_max);
    if (span.x >= span.y) {
        return false;
    }
    // Halfway between the surface's bounds and the slab's faces (1e-4 out),
    // so rounding of the entry and exit points cannot matter.
    float reach = water_amplitude() + 0.5e-4;
    float z0 = o.z + span.x * d.z;
    float z1 = o.z + span.y * d.z;
    float bottom = scene.water_rest_height - reach;
    float top = scene.water_rest_height + reach;
    if (min(z0, z1) <= bottom && max(z0, z1) >= top) {
        return true;
    }
    float t_root;
    return water_root(o, d, span, true, t_root);
}

// Whether anything lies on the segment from `from` to `to` (a shadow ray).
bool occluded(vec3 from, vec3 to) {
    vec3 d = to - from;
    float dist = length(d);
    d /= dist;
    float t_max = dist * (1.0 - 1.0e-4);
    if (water_occludes(from, d, t_max)) {
        return true;
    }
    [[unroll]] for (uint i = 0u; i < primitive_count(); ++i) {
        Primitive prim = primitive(i);
        float t;
        if (is_shape(prim, SHAPE_MESH)) {
            uint tri;
            vec3 w;
            if (intersect_mesh(prim, from, d, t_max, true, t, tri, w)) {
                return true;
            }
            continue;
        }
        vec3 n;
        if (intersect_primitive(prim, from, d, t_max, t, n)) {
            return true;
        }
    }
    return false;
}

#endif
