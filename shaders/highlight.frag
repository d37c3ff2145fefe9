#version 430
// One colour (with alpha: faces are filled translucently) for a highlight layer, times `strength`
// (< 1: the parts hidden behind the surface, dimmed); the fragment's depth is moved by the
// element's slack (behind.glsl) so that the depth test decides visibility as picking does.
#include "common.glsl"

uniform mat4 projection;
uniform vec4 color;
uniform float strength;

flat in float v_slack;
in float v_depth;
out vec4 frag_color;

#include "behind.glsl"

void main()
{
    frag_color = vec4(color.rgb, color.a * strength);
    gl_FragDepth = slackened_depth(v_depth, v_slack);
}
