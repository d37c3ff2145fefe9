#version 430
// Area vector of every face (Newell): sum_k (v_k - v_0) x (v_{k+1} - v_0), twice the area times
// the unit normal.  Equal to plan.face_area_vectors' sum_k v_k x v_{k+1} for a closed polygon;
// taken relative to v_0 for float32 accuracy away from the origin.  SRC_VEC4 / DST_VEC4: positions /
// area vectors as vec4[n] instead of float[3n]; SRC_IMAGE: positions (vec4[n]) through an imageBuffer.
#include "common.glsl"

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
layout(std430, binding = OUTPUT_BINDING) writeonly buffer AreaVectors { vec4 area[]; };
#define STORE_AREA(i, v) STORE4(area, i, v)
#else
layout(std430, binding = OUTPUT_BINDING) writeonly buffer AreaVectors { float area[]; };
#define STORE_AREA(i, v) STORE3(area, i, v)
#endif

uniform int count;  // number of faces

void main()
{
    int face = element_index();
    if (face >= count)
        return;
    face = ACTIVE(face);
    int begin = face_offsets[face];
    int end = face_offsets[face + 1];
    vec3 sum = vec3(0.0);
    if (end > begin) {
        vec3 v0 = LOAD_POSITION(face_indices[begin]);
        vec3 prev = vec3(0.0);
        for (int k = begin + 1; k < end; ++k) {
            vec3 d = LOAD_POSITION(face_indices[k]) - v0;
            sum += cross(prev, d);
            prev = d;
        }
    }
    STORE_AREA(face, sum);
}
