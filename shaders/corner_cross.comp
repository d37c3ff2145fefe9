#version 430
// Face-corner normals: for every corner at v of every face, (next - v) x (prev - v), with next and
// prev the face's vertices after and before v (plan.corner_cross).  One invocation per face;
// output index = the corner's index in the face CSR.
//
// CORNER_LIST: only the listed corners instead, given as vertex triples (v, next, prev) in the
// buffer at FACE_INDICES_BINDING; invocation i writes element i (the pipeline lists the corners
// that its corner-normal table reads).  SRC_VEC4 / DST_VEC4: positions / crosses as vec4[n]; SRC_IMAGE: positions (vec4[n]) through an imageBuffer.
#include "common.glsl"

layout(local_size_x = LOCAL_SIZE) in;

#ifndef CORNER_LIST
layout(std430, binding = FACE_OFFSETS_BINDING) readonly buffer FaceOffsets { int face_offsets[]; };
#endif
layout(std430, binding = FACE_INDICES_BINDING) readonly buffer FaceIndices { int face_indices[]; };
#if defined(SRC_IMAGE)
layout(rgba32f, binding = SRC_IMAGE_UNIT) readonly uniform imageBuffer positions_image;
#define LOAD_POSITION(i) LOAD_IMAGE(positions_image, i)
#elif defined(SRC_VEC4)
layout(std430, binding = INPUT_BINDING) readonly buffer Positions { vec4 positions[]; };
#define LOAD_POSITION(i) LOAD4(positions, i)
#else
layout(std430, binding = INPUT_BINDING) readonly buffer Positions { float positions[]; };
#define LOAD_POSITION(i) LOAD3(positions, i)
#endif
#ifdef DST_VEC4
layout(std430, binding = OUTPUT_BINDING) writeonly buffer CornerCross { vec4 corner_cross[]; };
#define STORE_CROSS(i, v) STORE4(corner_cross, i, v)
#else
layout(std430, binding = OUTPUT_BINDING) writeonly buffer CornerCross { float corner_cross[]; };
#define STORE_CROSS(i, v) STORE3(corner_cross, i, v)
#endif

uniform int count;  // number of faces (listed corners)

void main()
{
#ifdef CORNER_LIST
    int k = element_index();
    if (k >= count)
        return;
    k = ACTIVE(k);
    vec3 v = LOAD_POSITION(AT(face_indices, 3 * k));
    STORE_CROSS(k, cross(LOAD_POSITION(AT(face_indices, 3 * k + 1)) - v, LOAD_POSITION(AT(face_indices, 3 * k + 2)) - v));
#else
    int face = element_index();
    if (face >= count)
        return;
    face = ACTIVE(face);
    int begin = AT(face_offsets, face);
    int end = AT(face_offsets, face + 1);
    for (int k = begin; k < end; ++k) {
        int next = k + 1 == end ? begin : k + 1;
        int prev = k == begin ? end - 1 : k - 1;
        vec3 v = LOAD_POSITION(AT(face_indices, k));
        vec3 n = cross(LOAD_POSITION(AT(face_indices, next)) - v, LOAD_POSITION(AT(face_indices, prev)) - v);
        STORE_CROSS(k, n);
    }
#endif
}
