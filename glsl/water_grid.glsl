// The simulated water surface: the uniform bicubic B-spline over the grid's
// control points (src/scene/simulation.rs), C2 so that caustics show no
// creases, with its analytic gradient, and the bounds the root finder needs
// (the device computes them after every step: glsl/water_bounds.comp). The
// grid's nodes sit at the cells' centres over the water's extent; past the
// edges the grid is mirrored, as the reflecting walls of the simulation.
// A part of water.glsl.

#ifndef CAUSTICS_WATER_GRID_GLSL
#define CAUSTICS_WATER_GRID_GLSL

layout(binding = BINDING_WATER_GRID) uniform usamplerBuffer water_grid;

float water_grid_word(uint i) {
    return uintBitsToFloat(texelFetch(water_grid, int(i)).x);
}

int mirrored(int i, int n) {
    return i < 0 ? -i - 1 : (i >= n ? 2 * n - 1 - i : i);
}

float control_point(int i, int j, int n) {
    return water_grid_word(WATER_GRID_HEADER + uint(mirrored(j, n) * n + mirrored(i, n)));
}

vec2 grid_spacing() {
    return (scene.water_max - scene.water_min) / float(scene.water_grid_side);
}

// The weights of nodes -1..2 at t in [0, 1) (`simulation::bspline_weights`).
vec4 bspline_weights(float t) {
    float s = 1.0 - t;
    float t2 = t * t;
    float t3 = t2 * t;
    return vec4(s * s * s, 3.0 * t3 - 6.0 * t2 + 4.0, -3.0 * t3 + 3.0 * t2 + 3.0 * t + 1.0, t3) / 6.0;
}

vec4 bspline_derivatives(float t) {
    float s = 1.0 - t;
    float t2 = t * t;
    return vec4(-s * s, 3.0 * t2 - 4.0 * t, -3.0 * t2 + 2.0 * t + 1.0, t2) * 0.5;
}

// The spline's height above rest at p and its gradient (x, y).
vec3 grid_surface(vec2 p) {
    int n = int(scene.water_grid_side);
    vec2 spacing = grid_spacing();
    vec2 u = (p - scene.water_min) / spacing - 0.5;
    vec2 cell = floor(u);
    vec2 t = u - cell;
    ivec2 c = ivec2(cell);
    vec4 wx = bspline_weights(t.x);
    vec4 wy = bspline_weights(t.y);
    vec4 dx = bspline_derivatives(t.x);
    vec4 dy = bspline_derivatives(t.y);
    vec3 r = vec3(0.0);
    [[unroll]] for (int b = 0; b < 4; ++b) {
        vec3 row = vec3(0.0);  // sum over a of (wx, dx, wx) times the point
        [[unroll]] for (int a = 0; a < 4; ++a) {
            float v = control_point(c.x - 1 + a, c.y - 1 + b, n);
            row += vec3(wx[a], dx[a], wx[a]) * v;
        }
        r += row * vec3(wy[b], wy[b], dy[b]);
    }
    return vec3(r.x, r.y / spacing.x, r.z / spacing.y);
}

float grid_height(vec2 p) {
    return grid_surface(p).x;
}

vec2 grid_gradient(vec2 p) {
    return grid_surface(p).yz;
}

// |h - rest| <= max |c|: the spline is a convex combination of its points.
float grid_amplitude_bound() {
    return water_grid_word(0u);
}

// |dh/dx| <= max |c[i+1] - c[i]| / dx (the derivative is the quadratic
// spline of the differences), and so in y: a bound on |grad h|.
float grid_slope_bound() {
    vec2 s = vec2(water_grid_word(1u), water_grid_word(2u)) / grid_spacing();
    return length(s);
}

#endif
