#version 430
// Cage edge colours: smooth edges dark grey; sharp ones green (just above 0) through yellow to red
// (10 = infinitely sharp, SPEC section 1).  `strength` < 1 draws the parts hidden behind the
// surface dimmed (blended); the fragment's depth is moved by the edge's slack (behind.glsl), so that the depth test
// decides visibility as picking does.
#include "common.glsl"

uniform mat4 projection;
uniform float strength;

flat in float v_sharpness;
flat in float v_slack;
in float v_depth;
out vec4 frag_color;

#include "behind.glsl"

void main()
{
    vec3 color;
    if (v_sharpness <= 0.0) {
        color = vec3(0.22);
    } else {
        float t = clamp(v_sharpness / 10.0, 0.0, 1.0);
        vec3 green = vec3(0.05, 0.70, 0.15), yellow = vec3(0.95, 0.80, 0.05), red = vec3(0.90, 0.05, 0.05);
        color = t < 0.5 ? mix(green, yellow, t * 2.0) : mix(yellow, red, t * 2.0 - 1.0);
    }
    frag_color = vec4(color, strength);
    gl_FragDepth = slackened_depth(v_depth, v_slack);
}
