#version 430
// Start vectors of the level-S normal slots (viewer.shading.evaluate.start_vectors): one invocation
// per face writes one vector per corner of the face (output index = the corner's index in the face
// CSR).  START_WEIGHTS (one of START_*, Options.normal_weights) chooses the vector:
//   START_UNIFORM      n_f, the face's unit normal
//   START_ANGLE        n_f times the face's corner angle at the vertex (radians)
//   START_AREA         A_f, the face's area vector
//   START_CORNER_AREA  (next - v) x (prev - v)
// A_f is Newell's sum_k (v_k - v_0) x (v_{k+1} - v_0), twice the area times n_f, taken relative to
// v_0 for float32 accuracy away from the origin.  PER_FACE (with START_AREA): one vector per face,
// at the face's index (the drawn faces' areas, viewer/gpu/render.py).  SRC_VEC4 / DST_VEC4: positions / vectors as
// vec4[n] instead of float[3n]; SRC_IMAGE: positions (vec4[n]) through an imageBuffer.
#include "common.glsl"

#define START_UNIFORM 0
#define START_ANGLE 1
#define START_AREA 2
#define START_CORNER_AREA 3
#ifndef START_WEIGHTS
#error "start_vectors.comp: define START_WEIGHTS (START_UNIFORM, START_ANGLE, START_AREA or START_CORNER_AREA)"
#endif
#if defined(PER_FACE) && START_WEIGHTS != START_AREA
#error "start_vectors.comp: PER_FACE is for START_AREA"
#endif

layout(local_size_x = LOCAL_SIZE) in;

layout(std430, binding = FACE_OFFSETS_BINDING) readonly buffer FaceOffsets { int face_offsets[]; };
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
#if defined(DST_VEC4)
layout(std430, binding = OUTPUT_BINDING) writeonly buffer StartVectors { vec4 start[]; };
#define STORE_START(i, v) STORE4(start, i, v)
#else
layout(std430, binding = OUTPUT_BINDING) writeonly buffer StartVectors { float start[]; };
#define STORE_START(i, v) STORE3(start, i, v)
#endif

uniform int count;  // number of faces

void main()
{
    int face = element_index();
    if (face >= count)
        return;
    face = ACTIVE(face);
    int begin = AT(face_offsets, face);
    int end = AT(face_offsets, face + 1);
    if (end <= begin)
        return;
#if START_WEIGHTS == START_CORNER_AREA
    for (int k = begin; k < end; ++k) {
        int next = k + 1 == end ? begin : k + 1;
        int prev = k == begin ? end - 1 : k - 1;
        vec3 v = LOAD_POSITION(AT(face_indices, k));
        STORE_START(k, cross(LOAD_POSITION(AT(face_indices, next)) - v, LOAD_POSITION(AT(face_indices, prev)) - v));
    }
#else
    vec3 v0 = LOAD_POSITION(AT(face_indices, begin));
    vec3 area = vec3(0.0);
    vec3 prev = vec3(0.0);
    for (int k = begin + 1; k < end; ++k) {
        vec3 d = LOAD_POSITION(AT(face_indices, k)) - v0;
        area += cross(prev, d);
        prev = d;
    }
#if START_WEIGHTS == START_AREA && defined(PER_FACE)
    STORE_START(face, area);
#elif START_WEIGHTS == START_AREA
    for (int k = begin; k < end; ++k)
        STORE_START(k, area);
#else
    vec3 unit = safe_normalize(area);
#if START_WEIGHTS == START_UNIFORM
    for (int k = begin; k < end; ++k)
        STORE_START(k, unit);
#else   // START_ANGLE
    for (int k = begin; k < end; ++k) {
        int next = k + 1 == end ? begin : k + 1;
        int pk = k == begin ? end - 1 : k - 1;
        vec3 v = LOAD_POSITION(AT(face_indices, k));
        vec3 a = LOAD_POSITION(AT(face_indices, next)) - v;
        vec3 b = LOAD_POSITION(AT(face_indices, pk)) - v;
        float s = length(cross(a, b));
        float c = dot(a, b);
        STORE_START(k, s == 0.0 && c == 0.0 ? vec3(0.0) : unit * atan(s, c));   // atan(0, 0) is undefined
    }
#endif
#endif
#endif
}
