#version 430
// The level-L wireframe: the edges of the drawn faces as GL_LINES by vertex pulling from the drawn
// positions (limit or level L).  Vertex 2e + k is end k of edge e.  The lines lie on the surface's
// own triangle edges; the surface is drawn with a polygon offset while they are shown, so that the
// depth test (LEQUAL) keeps the ones in front of it and hides the others (wire.frag colours them).
#include "common.glsl"

layout(std430, binding = POSITIONS_BINDING) readonly buffer Positions { float positions[]; };   // drawn positions
layout(std430, binding = CAGE_EDGES_BINDING) readonly buffer Edges { int edges[]; };           // (E, 2)

uniform mat4 view;
uniform mat4 projection;

void main()
{
    gl_Position = projection * (view * vec4(LOAD3(positions, AT(edges, gl_VertexID)), 1.0));
}
