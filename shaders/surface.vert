#version 430
// The subdivided surface by vertex pulling: no vertex attributes.  The index buffer holds, per
// triangle corner, the id of a drawn face corner (faces fan-triangulated on the CPU: quads in 2
// triangles, n-gons of level 0 in n - 2), so gl_VertexID is that face-corner id; the face CSR
// gives its vertex and plan.corner_slot its normal slot.
//
// POSITIONS_BINDING holds the limit positions or the level-L positions (the host binds the one
// that Options.positions asks for).
#include "common.glsl"

layout(std430, binding = POSITIONS_BINDING) readonly buffer Positions { float positions[]; };
layout(std430, binding = LIMIT_NORMALS_BINDING) readonly buffer LimitNormals { float limit_normals[]; };
layout(std430, binding = SUBDIVIDED_NORMALS_BINDING) readonly buffer SubdividedNormals { float subdivided_normals[]; };
layout(std430, binding = BLEND_WEIGHTS_BINDING) readonly buffer BlendWeights { float blend_weights[]; };
layout(std430, binding = CORNER_VERTEX_BINDING) readonly buffer CornerVertex { int corner_vertex[]; };
layout(std430, binding = CORNER_SLOT_BINDING) readonly buffer CornerSlot { int corner_slot[]; };

uniform mat4 view;
uniform mat4 projection;

out vec3 v_view_position;       // view space
out vec3 v_limit_normal;        // N_L, world space
out vec3 v_subdivided_normal;   // N_S, world space
out float v_blend_weight;       // b

void main()
{
    int corner = gl_VertexID;
    int vertex = corner_vertex[corner];
    int slot = corner_slot[corner];
    vec4 view_position = view * vec4(LOAD3(positions, vertex), 1.0);
    v_view_position = view_position.xyz;
    v_limit_normal = LOAD3(limit_normals, slot);
    v_subdivided_normal = LOAD3(subdivided_normals, slot);
    v_blend_weight = blend_weights[vertex];
    gl_Position = projection * view_position;
}
