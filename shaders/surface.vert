#version 430
// The subdivided surface by vertex pulling: no vertex attributes.  The index buffer holds, per
// triangle corner, a draw vertex: one distinct (level-L vertex, normal slot) pair of the drawn face
// corners (the face corners of a vertex share it unless they read different slots, at a sharp
// vertex), so each pair is shaded once per cache window instead of once per face corner.
// gl_VertexID is that draw vertex; draw_vertex[] and draw_slot[] give its vertex and slot
// (viewer/gpu/render.py draw_vertices; faces fan-triangulated on the CPU).
//
// POSITIONS_BINDING holds the limit positions or the level-L positions (the host binds the one
// that Options.positions asks for).  SURFACE_MODE (MODE_*) is compiled in; but for the normals
// mode, which shows world-space normals, N_L and N_S go out in view space (the view's rotation is
// linear, so it commutes with the interpolation and the normalizations of surface.frag).
#include "common.glsl"

#ifndef SURFACE_MODE
#define SURFACE_MODE MODE_SHADED
#endif
#if SURFACE_MODE != MODE_NORMALS
#define VIEW_SPACE_NORMALS
#endif

layout(std430, binding = POSITIONS_BINDING) readonly buffer Positions { float positions[]; };
layout(std430, binding = LIMIT_NORMALS_BINDING) readonly buffer LimitNormals { float limit_normals[]; };
layout(std430, binding = SUBDIVIDED_NORMALS_BINDING) readonly buffer SubdividedNormals { float subdivided_normals[]; };
layout(std430, binding = BLEND_WEIGHTS_BINDING) readonly buffer BlendWeights { float blend_weights[]; };
layout(std430, binding = CORNER_VERTEX_BINDING) readonly buffer DrawVertex { int draw_vertex[]; };
layout(std430, binding = CORNER_SLOT_BINDING) readonly buffer DrawSlot { int draw_slot[]; };

uniform mat4 view;
uniform mat4 projection;

out vec3 v_view_position;       // view space
out vec3 v_limit_normal;        // N_L, view space (world space in the normals mode)
out vec3 v_subdivided_normal;   // N_S, likewise
out float v_blend_weight;       // b

void main()
{
    int vertex = draw_vertex[gl_VertexID];
    int slot = draw_slot[gl_VertexID];
    vec4 view_position = view * vec4(LOAD3(positions, vertex), 1.0);
    v_view_position = view_position.xyz;
#ifdef VIEW_SPACE_NORMALS
    v_limit_normal = mat3(view) * LOAD3(limit_normals, slot);
    v_subdivided_normal = mat3(view) * LOAD3(subdivided_normals, slot);
#else
    v_limit_normal = LOAD3(limit_normals, slot);
    v_subdivided_normal = LOAD3(subdivided_normals, slot);
#endif
    v_blend_weight = blend_weights[vertex];
    gl_Position = projection * view_position;
}
