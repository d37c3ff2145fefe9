#version 430
// Depth only (surface_depth.vert): the framebuffer's colour writes are masked off meanwhile.
#include "common.glsl"

void main()
{
}
