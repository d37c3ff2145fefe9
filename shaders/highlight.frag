#version 430
// One colour (with alpha: faces are filled translucently) for a highlight layer.
#include "common.glsl"

uniform vec4 color;
out vec4 frag_color;

void main()
{
    frag_color = color;
}
