// Vertex pulling by face corner, shared by surface.vert and compare.vert.  gl_VertexID-addressed
// corner c of the drawn faces (plan.faces): draw_vertex[c] its level-L vertex, draw_slot[c] its
// normal slot; face_area[] the area vectors of its faces at the drawn positions (written by
// start_vectors.comp, START_AREA with PER_FACE, when the positions change: viewer/gpu/render.py),
// corner c's at c / face_corners (4 after a Catmull-Clark step, 3 after a Loop step: every face has
// as many corners; 1 for faces of several sizes, whose areas are held per corner).
//
// Face side (SPEC: a face corner's N_L, N_S and N_B lie on its face's side): a corner's normal n
// that points away from its face's area vector a (dot(n, a) < 0) is reflected across the face's
// plane, n - 2 dot(n, a) / dot(a, a) a, as viewer.shading.evaluate.face_side does; a blend of two
// normals on the face's side stays on it.

layout(std430, binding = CORNER_VERTEX_BINDING) readonly buffer DrawVertex { int draw_vertex[]; };
layout(std430, binding = CORNER_SLOT_BINDING) readonly buffer DrawSlot { int draw_slot[]; };
layout(std430, binding = FACE_AREA_BINDING) readonly buffer FaceArea { float face_area[]; };
uniform int face_corners;

vec3 corner_face_area(int corner)
{
    return LOAD3(face_area, corner / face_corners);
}

vec3 face_side(vec3 n, vec3 area)
{
    float d = dot(n, area);
    return d < 0.0 ? n - (2.0 * d / dot(area, area)) * area : n;
}
