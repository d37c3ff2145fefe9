#version 430
// Per pixel: the blended normal N_B = normalize((1 - b^p) N_L + b^p N_S) (BBK18, SPEC section 5)
// from the interpolated N_L, N_S and b, then one of the picture modes (SPEC section 6).
// MODE_* and FIELD_* are defined by the host (viewer/gpu/render.py) from viewer.picture_modes and
// viewer.options, and so are the picture's SURFACE_MODE and SURFACE_FIELD: one program per mode and
// normal field, so that each draws only what it shows (what a mode does not use is compiled away,
// varyings too).  A mode is one branch of main() below and one record of viewer.picture_modes,
// which lists the uniforms the branch reads and whether it wants WORLD_SPACE_NORMALS.
#include "common.glsl"
#include "colormap.glsl"

#ifndef SURFACE_MODE
#define SURFACE_MODE MODE_SHADED
#endif
#ifndef SURFACE_FIELD
#define SURFACE_FIELD FIELD_BLENDED
#endif
#ifndef WORLD_SPACE_NORMALS
#define VIEW_SPACE_NORMALS      // as surface.vert: N_L and N_S arrive in view space
#endif

in vec3 v_view_position;
in vec3 v_limit_normal;
in vec3 v_subdivided_normal;
in float v_blend_weight;

uniform float p;                   // the blend exponent p of b^p (Options.p)
uniform float isophote_frequency;   // stripes per unit of dot(N, D)
uniform float difference_range;     // degrees shown as full red in the difference mode

out vec4 frag_color;

// Light and isophote direction, unit, in view space (so a picture does not depend on the orbit);
// the host's default comes from the upper left, in front (viewer/gpu/render.py DEFAULT_LIGHT).
uniform vec3 light_direction;
const vec3 MATERIAL = vec3(0.70, 0.76, 0.86);   // light grey-blue

float diffuse_term(vec3 n)
{
    return max(dot(n, light_direction), 0.0);
}

// x^48, the specular exponent, by squaring (x^32 x^16): pow() is exp2(48 log2(x)) per pixel
float pow48(float x)
{
    float x2 = x * x, x4 = x2 * x2, x8 = x4 * x4, x16 = x8 * x8;
    return x16 * x16 * x16;
}

vec3 blinn_phong(vec3 n, vec3 to_eye)
{
    vec3 h = normalize(light_direction + to_eye);
    float spec = pow48(max(dot(n, h), 0.0));
    return MATERIAL * (0.16 + 0.78 * diffuse_term(n)) + vec3(0.30 * spec);
}

void main()
{
    vec3 n_l = safe_normalize(v_limit_normal);
    vec3 n_s = safe_normalize(v_subdivided_normal);
    float b = clamp(v_blend_weight, 0.0, 1.0);   // [0, 1]; clamped against rounding above 1
    float bp = b > 0.0 ? pow(b, p) : 0.0;
    vec3 n_b = safe_normalize((1.0 - bp) * n_l + bp * n_s);
#if SURFACE_FIELD == FIELD_LIMIT
    vec3 n_field = n_l;
#elif SURFACE_FIELD == FIELD_SUBDIVIDED
    vec3 n_field = n_s;
#else
    vec3 n_field = n_b;
#endif

#ifdef VIEW_SPACE_NORMALS
    // in view space, unit (or zero) already; both sides shaded: a back face (open meshes) is lit
    // as seen from the front
    vec3 n = gl_FrontFacing ? n_field : -n_field;
#endif

    vec3 color;
#if SURFACE_MODE == MODE_SHADED
    color = blinn_phong(n, normalize(-v_view_position));
#elif SURFACE_MODE == MODE_ISOPHOTES
    // black and white bands of dot(N, D), antialiased over one pixel's change of the value
    float t = dot(n, light_direction) * isophote_frequency;
    float tri = abs(fract(t) - 0.5) * 2.0;          // 0 .. 1 .. 0 per period
    float w = max(fwidth(t) * 2.0, 1e-4);
    float band = smoothstep(0.5 - w, 0.5 + w, tri);
    color = mix(vec3(0.05), vec3(1.0), band) * (0.55 + 0.45 * diffuse_term(n));
#elif SURFACE_MODE == MODE_WEIGHTS
    color = heat(bp) * (0.55 + 0.45 * diffuse_term(n));
#elif SURFACE_MODE == MODE_NORMALS
    color = 0.5 + 0.5 * n_field;          // world space (surface.vert)
#elif SURFACE_MODE == MODE_DIFFERENCE  // the angle between N_B and N_L (the same in view space)
    float angle = degrees(atan(length(cross(n_b, n_l)), dot(n_b, n_l)));
    color = heat(angle / difference_range) * (0.55 + 0.45 * diffuse_term(n));
#else
#error "surface.frag: SURFACE_MODE names no picture mode (viewer.picture_modes)"
#endif
    frag_color = vec4(color, 1.0);
}
