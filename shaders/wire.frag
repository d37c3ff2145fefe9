#version 430
// The level-L wireframe's colour (with alpha: thin and dim, blended over the surface).
#include "common.glsl"

uniform vec4 color;
out vec4 frag_color;

void main()
{
    frag_color = color;
}
