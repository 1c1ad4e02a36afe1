// What a hit is made of: material kinds, Fresnel at a dielectric, the
// normal facing a ray, and the diffuse albedo (tiles and grout).
// A part of scene.glsl, which includes it after the scene's data.

#ifndef CAUSTICS_MATERIALS_GLSL
#define CAUSTICS_MATERIALS_GLSL

uint material_kind(uint material) {
    return material == HIT_WATER ? MATERIAL_DIELECTRIC : material_at(material).kind;
}

// Whether a hit's material is of `kind` (never, if the scene has none).
bool is_material(uint kind, uint hit_kind) {
    return scene_has(FEATURE_MATERIAL(kind)) && hit_kind == kind;
}

// Unpolarised Fresnel reflectance of a dielectric interface.
// cos_i > 0 on the incident side, eta = n_incident / n_transmitted.
float fresnel_dielectric(float cos_i, float eta) {
    float sin2_t = eta * eta * max(0.0, 1.0 - cos_i * cos_i);
    if (sin2_t >= 1.0) {
        return 1.0;  // total internal reflection
    }
    float cos_t = sqrt(1.0 - sin2_t);
    float rs = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    float rp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    return 0.5 * (rs * rs + rp * rp);
}

// A dielectric interface (the water, or a glass surface in air) as seen by a
// ray travelling along d.
struct Interface {
    vec3 normal;     // facing the incoming ray: the shading normal where it holds
    vec3 geometric;  // the geometric normal facing the incoming ray (offsets go along it)
    float eta;       // n_incident / n_transmitted
    float cos_i;
    float reflectance;
};

// Whether the shading normal `ns` (on the side of `ng`, the geometric normal
// facing the ray) can scatter the ray: it faces the ray, and the reflection
// stays on the ray's side of the surface and the refraction (eta > 0) goes
// through it. Where it cannot, the geometric normal scatters, so that a
// smooth mesh never leaks light through its triangles.
bool shading_holds(vec3 d, vec3 ng, vec3 ns, float eta) {
    if (!scene_has(FEATURE_SHAPE(SHAPE_MESH))) {
        return true;
    }
    if (dot(d, ns) >= 0.0 || dot(reflect(d, ns), ng) <= 0.0) {
        return false;
    }
    if (eta <= 0.0) {
        return true;
    }
    vec3 t = refract(d, ns, eta);
    return t == vec3(0.0) || dot(t, ng) < 0.0;
}

// A mirror's normal facing the ray: the shading normal where it holds.
vec3 mirror_normal(vec3 d, Hit hit) {
    vec3 ng = dot(d, hit.normal) < 0.0 ? hit.normal : -hit.normal;
    vec3 ns = dot(d, hit.normal) < 0.0 ? hit.shading : -hit.shading;
    return shading_holds(d, ng, ns, 0.0) ? ns : ng;
}

// The shading normal on the side the ray came from (by the geometric
// normal): a diffuse surface's.
vec3 diffuse_normal(vec3 d, Hit hit) {
    return dot(d, hit.normal) < 0.0 ? hit.shading : -hit.shading;
}

// The geometric normal on the side the ray came from.
vec3 facing_geometric(vec3 d, Hit hit) {
    return dot(d, hit.normal) < 0.0 ? hit.normal : -hit.normal;
}

// At the wavelength `lambda` (nm) where the material is dispersive and a
// wavelength has been picked (lambda > 0), else at its one index.
Interface dielectric_interface(vec3 d, Hit hit, float lambda) {
    float ior = hit.material == HIT_WATER ? scene.water_ior : material_at(hit.material).ior;
    if (scene_has(FEATURE_DISPERSION) && lambda > 0.0) {
        uint dispersion = dispersion_of(hit.material);
        if (dispersion != 0u) {
            ior = sellmeier_ior(dispersion_at(dispersion - 1u), lambda);
        }
    }
    Interface f;
    // Inside or outside by the geometric normal: only it is the surface.
    bool entering = dot(d, hit.normal) < 0.0;
    f.geometric = entering ? hit.normal : -hit.normal;
    f.eta = entering ? 1.0 / ior : ior;
    vec3 shading = entering ? hit.shading : -hit.shading;
    f.normal = shading_holds(d, f.geometric, shading, f.eta) ? shading : f.geometric;
    f.cos_i = clamp(-dot(d, f.normal), 0.0, 1.0);
    f.reflectance = fresnel_dielectric(f.cos_i, f.eta);
    return f;
}

vec3 diffuse_albedo(Hit hit) {
    Material m = material_at(hit.material);
    if (!scene_has(FEATURE_TILES) || m.tile_size <= 0.0) {
        return m.color;
    }
    // Tiles with grout lines on the two axes across the normal, so
    // refraction shows as bent lines.
    vec3 a = abs(hit.normal);
    vec2 q = a.z >= a.x && a.z >= a.y ? hit.position.xy
                                      : (a.x >= a.y ? hit.position.yz : hit.position.xz);
    vec2 cell = q / m.tile_size;
    vec2 f = fract(cell);
    float edge = m.grout_width / m.tile_size;
    if (any(lessThan(f, vec2(edge * 0.5))) || any(greaterThan(f, vec2(1.0 - edge * 0.5)))) {
        return m.grout_color;
    }
    ivec2 c = ivec2(floor(cell));
    return ((c.x + c.y) & 1) == 0 ? m.color : m.tile_color;
}

#endif
