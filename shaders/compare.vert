#version 430
// The difference view of the split comparison: the surface of the left half, by vertex pulling as
// in surface.vert, carrying the normal fields of both halves, each turned to the face's side per
// corner as there.  Both plans have the same level-L vertices, faces and normal slots (the host
// checks it), so one face corner (draw_corner.glsl) addresses both.  The triangle corners are pulled
// too (the renderer's index buffer bound as a storage buffer: gl_VertexID -> face corner), so that
// the program needs no vertex array per plan.
#include "common.glsl"

layout(std430, binding = POSITIONS_BINDING) readonly buffer Positions { float positions[]; };
layout(std430, binding = LIMIT_NORMALS_BINDING) readonly buffer LimitNormals { float limit_normals[]; };
layout(std430, binding = SUBDIVIDED_NORMALS_BINDING) readonly buffer SubdividedNormals { float subdivided_normals[]; };
layout(std430, binding = BLEND_WEIGHTS_BINDING) readonly buffer BlendWeights { float blend_weights[]; };
#include "draw_corner.glsl"
layout(std430, binding = RIGHT_LIMIT_NORMALS_BINDING) readonly buffer RightLimitNormals { float right_limit_normals[]; };
layout(std430, binding = RIGHT_SUBDIVIDED_NORMALS_BINDING) readonly buffer RightSubdividedNormals { float right_subdivided_normals[]; };
layout(std430, binding = RIGHT_BLEND_WEIGHTS_BINDING) readonly buffer RightBlendWeights { float right_blend_weights[]; };
layout(std430, binding = TRIANGLE_CORNERS_BINDING) readonly buffer TriangleCorners { int triangle_corners[]; };

uniform mat4 view;
uniform mat4 projection;

out vec3 v_view_position;
out vec3 v_limit_normal[2];         // N_L of the left (0) and right (1) half, world space
out vec3 v_subdivided_normal[2];    // N_S
out float v_blend_weight[2];        // b

void main()
{
    int corner = AT(triangle_corners, gl_VertexID);
    int vertex = AT(draw_vertex, corner);
    int slot = AT(draw_slot, corner);
    vec4 view_position = view * vec4(LOAD3(positions, vertex), 1.0);
    v_view_position = view_position.xyz;
    vec3 area = corner_face_area(corner);
    v_limit_normal[0] = face_side(LOAD3(limit_normals, slot), area);
    v_subdivided_normal[0] = face_side(LOAD3(subdivided_normals, slot), area);
    v_blend_weight[0] = AT(blend_weights, vertex);
    v_limit_normal[1] = face_side(LOAD3(right_limit_normals, slot), area);
    v_subdivided_normal[1] = face_side(LOAD3(right_subdivided_normals, slot), area);
    v_blend_weight[1] = AT(right_blend_weights, vertex);
    gl_Position = projection * view_position;
}
