#version 430
// The surface's depth alone (no colour): the triangles of surface.vert, each vertex computed by the
// same expression, so that the depth is the one surface.vert gives.  Drawn after the level-L
// wireframe, for which the surface was pushed back by a polygon offset, to put the surface's own
// depth back into the buffer (picking reads it: viewer/app/picking.py).
#include "common.glsl"

layout(std430, binding = POSITIONS_BINDING) readonly buffer Positions { float positions[]; };
layout(std430, binding = CORNER_VERTEX_BINDING) readonly buffer DrawVertex { int draw_vertex[]; };

uniform mat4 view;
uniform mat4 projection;

void main()
{
    vec4 view_position = view * vec4(LOAD3(positions, AT(draw_vertex, gl_VertexID)), 1.0);
    gl_Position = projection * view_position;
}
