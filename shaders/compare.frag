#version 430
// The difference heat map of the split comparison: per pixel, each half's normal field as that
// half's options choose it (N_L, N_S or N_B = normalize((1 - b^p) N_L + b^p N_S) with its own p,
// as surface.frag forms it), and the angle between the two as the heat map (colormap.glsl, blue
// 0 .. red at difference_range degrees), shaded by the left half's normal.
#include "common.glsl"
#include "colormap.glsl"

in vec3 v_view_position;
in vec3 v_limit_normal[2];
in vec3 v_subdivided_normal[2];
in float v_blend_weight[2];

uniform mat4 view;
uniform int normal_field[2];        // FIELD_LIMIT, FIELD_SUBDIVIDED, FIELD_BLENDED
uniform float p[2];                // the blend exponent p of b^p per half (Options.p)
uniform float difference_range;     // degrees shown as full red
uniform vec3 light_direction;       // unit, view space

out vec4 frag_color;

vec3 field_normal(int half_index)
{
    vec3 n_l = safe_normalize(v_limit_normal[half_index]);
    vec3 n_s = safe_normalize(v_subdivided_normal[half_index]);
    float b = clamp(v_blend_weight[half_index], 0.0, 1.0);   // [0, 1]; clamped against rounding above 1
    float bp = b > 0.0 ? pow(b, p[half_index]) : 0.0;
    vec3 n_b = safe_normalize((1.0 - bp) * n_l + bp * n_s);
    int f = normal_field[half_index];
    return f == FIELD_LIMIT ? n_l : f == FIELD_SUBDIVIDED ? n_s : n_b;
}

void main()
{
    vec3 a = field_normal(0);
    vec3 b = field_normal(1);
    float angle = degrees(atan(length(cross(a, b)), dot(a, b)));
    vec3 n = safe_normalize(mat3(view) * a);
    if (!gl_FrontFacing)
        n = -n;
    float diffuse = max(dot(n, light_direction), 0.0);
    frag_color = vec4(heat(angle / difference_range) * (0.55 + 0.45 * diffuse), 1.0);
}
