// Vertex pulling by face corner, shared by surface.vert and compare.vert.  gl_VertexID-addressed
// corner c of the drawn faces (plan.faces): draw_vertex[c] its level-L vertex, draw_slot[c] its
// normal slot, corner_area[c] the area vector of its face at the drawn positions (written by
// start_vectors.comp, START_AREA, when the positions change: viewer/gpu/render.py).
//
// Face side (SPEC: a face corner's N_L, N_S and N_B lie on its face's side): a corner's normal n
// that points away from its face's area vector a (dot(n, a) < 0) is reflected across the face's
// plane, n - 2 dot(n, a) / dot(a, a) a, as viewer.shading.evaluate.face_side does; a blend of two
// normals on the face's side stays on it.

layout(std430, binding = CORNER_VERTEX_BINDING) readonly buffer DrawVertex { int draw_vertex[]; };
layout(std430, binding = CORNER_SLOT_BINDING) readonly buffer DrawSlot { int draw_slot[]; };
layout(std430, binding = CORNER_AREA_BINDING) readonly buffer CornerArea { float corner_area[]; };

vec3 face_side(vec3 n, vec3 area)
{
    float d = dot(n, area);
    return d < 0.0 ? n - (2.0 * d / dot(area, area)) * area : n;
}
