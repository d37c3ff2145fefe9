#version 430
// The control cage: level-0 edges as GL_LINES by vertex pulling.  Vertex 2e + k of the draw is end
// k of edge e; its sharpness goes to the fragment shader unchanged, with the edge's view depth and
// the slack it may lie behind the surface and still count as visible (behind.glsl): visible_behind
// times the edge's length, as picking measures it.
#include "common.glsl"

layout(std430, binding = POSITIONS_BINDING) readonly buffer Positions { float positions[]; };   // control positions
layout(std430, binding = CAGE_EDGES_BINDING) readonly buffer CageEdges { int edges[]; };       // (E, 2)
layout(std430, binding = CAGE_SHARPNESS_BINDING) readonly buffer CageSharpness { float sharpness[]; };

uniform mat4 view;
uniform mat4 projection;
uniform float visible_behind;

flat out float v_sharpness;
flat out float v_slack;
out float v_depth;

void main()
{
    int e = gl_VertexID / 2;
    vec3 a = LOAD3(positions, AT(edges, 2 * e)), b = LOAD3(positions, AT(edges, 2 * e + 1));
    v_sharpness = AT(sharpness, e);
    v_slack = visible_behind * length(b - a);          // the view matrix is rigid: world lengths
    vec4 eye = view * vec4((gl_VertexID % 2) == 0 ? a : b, 1.0);
    v_depth = -eye.z;
    gl_Position = projection * eye;
}
