#version 430
// Depth only (surface_depth.vert): a transparent colour, which the blending the overlays are drawn
// with (SRC_ALPHA, ONE_MINUS_SRC_ALPHA) leaves the picture unchanged by (moderngl applies a
// framebuffer's colour mask only when it is bound again, which would reset the viewport).
#include "common.glsl"

out vec4 frag_color;

void main()
{
    frag_color = vec4(0.0);
}
