#version 430
// Limit normal N_L of every level-L slot (BBK18, SPEC sections 1 and 5), the rule of
// viewer.shading.limit_normals.limit_normals (the numpy reference):
//
//     tc = t1 x t2, turned to the side of cc where they point apart
//     N_L = normalize(cc)  if |cc| > 0 and |tc| <= FLAT_CREASE (|t1|^2 + |t2|^2)
//           normalize(tc)  otherwise
//
// t1, t2: the slot's limit tangents, cc: the sum of its face-corner normals.  Smooth slots and
// crease sectors of two or more faces have tangents only, corner-rule slots (and smooth valence-2
// vertices) the corner sum only; a crease sector of a single face has both: the crease curve's
// osculating plane (tc = 3 (e0 - v) x (e1 - v)) and its face's normal, which orients tc and
// replaces it where the crease runs straight through v and tc vanishes.
//
// FLAT_CREASE: the level-L positions carry float32 round-off of about 5e-8 of the model size, so an
// exactly straight crease's second difference t2 is noise of that size in a random direction and
// |tc| / (|t1|^2 + |t2|^2) reads about 5e-8 times the model size over the crease's edge length
// (up to 7e-5 at level 8 on llvmpipe for a model three edges wide): below 1e-3 until the edges are
// shorter than about 5e-5 of the model size.  A real turn by more than about FLAT_CREASE / 3
// radians (0.02 degrees) keeps its tangent plane.  Keep equal to FLAT_CREASE in
// viewer/shading/limit_normals.py.
//
// The regular slots of sharp vertices are then replaced by the normalized sum of their sectors'
// normals: the regular_from_sectors table, applied by stencil.comp with NORMALIZE_OUTPUT (except at
// an interior crease vertex of valence 2, whose regular slot keeps its own corner-sum normal here).
//
// SRC_VEC4: t1, t2, cc as vec4[n]; DST_VEC4: the normals written as vec4[n] (else float[3n]).
// ROW_LIST: only the slots listed at TABLE_ROWS_BINDING (limit_stencil.comp with LIMIT_NORMALS has
// done the others).  The rule itself is limit_normal() in common.glsl.
const float FLAT_CREASE = 1e-3;    // (limit_stencil.comp's too)
#define LIMIT_NORMAL_RULE
#include "common.glsl"

layout(local_size_x = LOCAL_SIZE) in;

#ifdef SRC_VEC4
layout(std430, binding = INPUT_BINDING) readonly buffer Tangent1 { vec4 tangent1[]; };
layout(std430, binding = INPUT2_BINDING) readonly buffer Tangent2 { vec4 tangent2[]; };
layout(std430, binding = INPUT3_BINDING) readonly buffer CornerNormal { vec4 corner_normal[]; };
#define LOAD_INPUT(buf, i) LOAD4(buf, i)
#else
layout(std430, binding = INPUT_BINDING) readonly buffer Tangent1 { float tangent1[]; };
layout(std430, binding = INPUT2_BINDING) readonly buffer Tangent2 { float tangent2[]; };
layout(std430, binding = INPUT3_BINDING) readonly buffer CornerNormal { float corner_normal[]; };
#define LOAD_INPUT(buf, i) LOAD3(buf, i)
#endif
#ifdef DST_VEC4
layout(std430, binding = OUTPUT_BINDING) writeonly buffer LimitNormals { vec4 limit_normals[]; };
#define STORE_NORMAL(i, v) STORE4(limit_normals, i, v)
#else
layout(std430, binding = OUTPUT_BINDING) writeonly buffer LimitNormals { float limit_normals[]; };
#define STORE_NORMAL(i, v) STORE3(limit_normals, i, v)
#endif

#ifdef ROW_LIST
layout(std430, binding = TABLE_ROWS_BINDING) readonly buffer Slots { int slots[]; };
#endif

uniform int count;  // number of slots (listed slots)

void main()
{
    int slot = element_index();
    if (slot >= count)
        return;
    slot = ACTIVE(slot);
#ifdef ROW_LIST
    slot = AT(slots, slot);
#endif
    STORE_NORMAL(slot, limit_normal(LOAD_INPUT(tangent1, slot), LOAD_INPUT(tangent2, slot),
                                    LOAD_INPUT(corner_normal, slot)));
}
