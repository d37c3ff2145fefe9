#version 430
// Limit normal N_L of every level-L slot (BBK18, SPEC section 5), exactly as plan.evaluate:
//
//     N_L = normalize(normalize(t1 x t2) + normalize(cc))
//
// t1, t2: the slot's limit tangents (zero where the tangent plane is not used), cc: the sum of its
// face-corner normals (zero where the tangents are used).  The regular slots of sharp vertices are
// then replaced by the normalized sum of their sectors' normals: the regular_from_sectors table,
// applied by stencil.comp with NORMALIZE_OUTPUT.
#include "common.glsl"

layout(local_size_x = LOCAL_SIZE) in;

layout(std430, binding = INPUT_BINDING) readonly buffer Tangent1 { float tangent1[]; };
layout(std430, binding = INPUT2_BINDING) readonly buffer Tangent2 { float tangent2[]; };
layout(std430, binding = INPUT3_BINDING) readonly buffer CornerNormal { float corner_normal[]; };
layout(std430, binding = OUTPUT_BINDING) writeonly buffer LimitNormals { float limit_normals[]; };

uniform int count;  // number of slots

void main()
{
    int slot = element_index();
    if (slot >= count)
        return;
    vec3 t = cross(LOAD3(tangent1, slot), LOAD3(tangent2, slot));
    vec3 n = safe_normalize(safe_normalize(t) + safe_normalize(LOAD3(corner_normal, slot)));
    STORE3(limit_normals, slot, n);
}
