#version 430
// The subdivided surface by vertex pulling: no vertex attributes.  The index buffer holds, per
// triangle corner, a face corner of the drawn faces (fan-triangulated on the CPU); gl_VertexID is
// that corner, draw_corner.glsl gives its vertex, slot and its face's area vector.  N_L and N_S are turned to the
// face's side per corner (draw_corner.glsl face_side) before they are interpolated, so a face that
// straddles a fold of the surface, or whose subdivided normal lags behind a sharp turn, is not lit
// from behind.
//
// POSITIONS_BINDING holds the limit positions or the level-L positions (the host binds the one
// that Options.positions asks for).  N_L and N_S go out in view space (the view's rotation is
// linear, so it commutes with the interpolation and the normalizations of surface.frag), but in
// world space for a mode that shows them so (WORLD_SPACE_NORMALS, viewer.picture_modes: normals).
#include "common.glsl"

#ifndef WORLD_SPACE_NORMALS
#define VIEW_SPACE_NORMALS
#endif

layout(std430, binding = POSITIONS_BINDING) readonly buffer Positions { float positions[]; };
layout(std430, binding = LIMIT_NORMALS_BINDING) readonly buffer LimitNormals { float limit_normals[]; };
layout(std430, binding = SUBDIVIDED_NORMALS_BINDING) readonly buffer SubdividedNormals { float subdivided_normals[]; };
layout(std430, binding = BLEND_WEIGHTS_BINDING) readonly buffer BlendWeights { float blend_weights[]; };
#include "draw_corner.glsl"

uniform mat4 view;
uniform mat4 projection;

out vec3 v_view_position;       // view space
out vec3 v_limit_normal;        // N_L, view space (world space in the normals mode)
out vec3 v_subdivided_normal;   // N_S, likewise
out float v_blend_weight;       // b

void main()
{
    int corner = gl_VertexID;
    int vertex = AT(draw_vertex, corner);
    int slot = AT(draw_slot, corner);
    vec4 view_position = view * vec4(LOAD3(positions, vertex), 1.0);
    v_view_position = view_position.xyz;
    vec3 area = corner_face_area(corner);
    vec3 n_l = face_side(LOAD3(limit_normals, slot), area);
    vec3 n_s = face_side(LOAD3(subdivided_normals, slot), area);
#ifdef VIEW_SPACE_NORMALS
    v_limit_normal = mat3(view) * n_l;
    v_subdivided_normal = mat3(view) * n_s;
#else
    v_limit_normal = n_l;
    v_subdivided_normal = n_s;
#endif
    v_blend_weight = AT(blend_weights, vertex);
    gl_Position = projection * view_position;
}
