#version 430
// The control cage: level-0 edges as GL_LINES by vertex pulling.  Vertex 2e + k of the draw is end
// k of edge e; its sharpness goes to the fragment shader unchanged.
#include "common.glsl"

layout(std430, binding = POSITIONS_BINDING) readonly buffer Positions { float positions[]; };   // control positions
layout(std430, binding = CAGE_EDGES_BINDING) readonly buffer CageEdges { int edges[]; };       // (E, 2)
layout(std430, binding = CAGE_SHARPNESS_BINDING) readonly buffer CageSharpness { float sharpness[]; };

uniform mat4 view;
uniform mat4 projection;

flat out float v_sharpness;

void main()
{
    int vertex = edges[gl_VertexID];
    v_sharpness = sharpness[gl_VertexID / 2];
    gl_Position = projection * (view * vec4(LOAD3(positions, vertex), 1.0));
}
