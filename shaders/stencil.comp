#version 430
// The one gather kernel (OpenSubdiv's stencil evaluation): for every row i of a CSR table
//
//     out[i] = sum_{k = offsets[i]}^{offsets[i+1]-1} weight[k] * in[index[k]]
//
// Defines:
//   COMPONENTS        1 (scalars: blend weights) or 3 (vec3 stored as float[3n]: positions, normals)
//   NORMALIZE_OUTPUT  (3 only) write out[i] / |out[i]| (zero stays zero)
//   CLAMP_OUTPUT      (1 only) write clamp(out[i], 0, 1) (inverse-limit blend weights)
//   SPHERICAL         (3 only) the weighted spherical average of the unit inputs instead (AB08),
//                     the fixed-point iteration of viewer/shading/plan.py spherical_apply;
//   SPHERICAL_ITERATIONS  its iteration count (default 8)
// The table: offsets, and its entries as (index, weight bits) pairs (one load per entry,
// viewer/gpu/tables.py).
//   COPY_VEC4         (3 only) the output written again to OUTPUT3 as vec4[n]
//   SRC_IMAGE, SECOND_SRC_IMAGE  (3 only) that input (vec4[n]) read through an imageBuffer at its
//                     *_IMAGE_UNIT (common.glsl)
//   CHANNEL_ENTRIES   the entries of a three-channel table (vec4: weights,
//                     index bits; limit_stencil.comp's), summed with their first weights
//   SRC_VEC4, DST_VEC4  (3 only) the input / output as vec4[n] instead of float[3n]
//   SECOND            (3, plain sums, whole tables) the same entries applied to a second input at
//                     INPUT2 written to OUTPUT2 as well (SECOND_SRC_VEC4, SECOND_DST_VEC4): a table
//                     whose rows are another's (a level's normal rows are mostly its position rows)
//                     read once for both; SECOND_NORMALIZE: that output normalized (zero stays zero)
//   ROW_LIST          invocation i computes row i of the table and writes it to element rows[i]
//                     of the output (a table of a few rows of a larger array: the other
//                     elements are left as they are); rows[i] = -1 skips the row (a patch has
//                     taken it over, viewer/gpu/tables.py)
// One invocation per row, no atomics: rows are independent.  Sums are compensated (Kahan, with
// `precise` so the compiler keeps the rounding-error term): float32 then loses no accuracy on the
// long rows of high-valence vertices (a valence-360 pole row has 721 terms).  PLAIN_SUMS (and
// SECOND_PLAIN_SUMS for the second output) sum rows of up to LONG_ROW terms plainly: for normals,
// which are normalized after (their error did not change, measured); positions stay compensated
// (their float32 error feeds the tangents, whose differences magnify it).
#include "common.glsl"

#ifndef COMPONENTS
#error "stencil.comp: define COMPONENTS as 1 or 3"
#endif
#ifndef SPHERICAL_ITERATIONS
#define SPHERICAL_ITERATIONS 8
#endif

layout(local_size_x = LOCAL_SIZE) in;

#ifdef TABLE_IMAGES
// the table read through imageBuffers over its buffers (common.glsl)
layout(r32i, binding = OFFSETS_IMAGE_UNIT) readonly uniform iimageBuffer offsets_image;
#define OFFSET(r) imageLoad(offsets_image, r).x
#ifdef CHANNEL_ENTRIES
layout(rgba32f, binding = ENTRIES_IMAGE_UNIT) readonly uniform imageBuffer entries_image;
#define ENTRY(k, i, w) vec4 entry_ = imageLoad(entries_image, k); int i = floatBitsToInt(entry_.w); float w = entry_.x;
#else
layout(rg32i, binding = ENTRIES_IMAGE_UNIT) readonly uniform iimageBuffer entries_image;
#define ENTRY(k, i, w) ivec2 entry_ = imageLoad(entries_image, k).xy; int i = entry_.x; float w = intBitsToFloat(entry_.y);
#endif
#else
layout(std430, binding = TABLE_OFFSETS_BINDING) readonly buffer TableOffsets { int offsets[]; };
#define OFFSET(r) AT(offsets, r)
#ifdef CHANNEL_ENTRIES
// the entries of a three-channel table (limit_stencil.comp's), with their first weights
layout(std430, binding = TABLE_ENTRIES_BINDING) readonly buffer TableEntries { vec4 entries[]; };
#define ENTRY(k, i, w) vec4 entry_ = AT(entries, k); int i = floatBitsToInt(entry_.w); float w = entry_.x;
#else
// each entry's input index and weight side by side (one load per entry)
layout(std430, binding = TABLE_ENTRIES_BINDING) readonly buffer TableEntries { ivec2 entries[]; };
#define ENTRY(k, i, w) ivec2 entry_ = AT(entries, k); int i = entry_.x; float w = intBitsToFloat(entry_.y);
#endif
#endif
#if COMPONENTS == 3 && defined(SRC_IMAGE)
layout(rgba32f, binding = SRC_IMAGE_UNIT) readonly uniform imageBuffer src_image;
#define LOAD_SRC(i) LOAD_IMAGE(src_image, i)
#elif COMPONENTS == 3 && defined(SRC_VEC4)
layout(std430, binding = INPUT_BINDING) readonly buffer Input { vec4 src[]; };
#define LOAD_SRC(i) LOAD4(src, i)
#else
layout(std430, binding = INPUT_BINDING) readonly buffer Input { float src[]; };
#define LOAD_SRC(i) LOAD3(src, i)
#endif
#if COMPONENTS == 3 && defined(DST_VEC4)
layout(std430, binding = OUTPUT_BINDING) writeonly buffer Output { vec4 dst[]; };
#define STORE_DST(i, v) STORE4(dst, i, v)
#else
layout(std430, binding = OUTPUT_BINDING) writeonly buffer Output { float dst[]; };
#define STORE_DST(i, v) STORE3(dst, i, v)
#endif
#ifdef SECOND
#if COMPONENTS != 3 || defined(SPHERICAL) || defined(NORMALIZE_OUTPUT) || defined(ROW_LIST)
#error "stencil.comp: SECOND is for the plain sums of 3 components of a whole table"
#endif
#if defined(SECOND_SRC_IMAGE)
layout(rgba32f, binding = SRC2_IMAGE_UNIT) readonly uniform imageBuffer src2_image;
#define LOAD_SRC2(i) LOAD_IMAGE(src2_image, i)
#elif defined(SECOND_SRC_VEC4)
layout(std430, binding = INPUT2_BINDING) readonly buffer Input2 { vec4 src2[]; };
#define LOAD_SRC2(i) LOAD4(src2, i)
#else
layout(std430, binding = INPUT2_BINDING) readonly buffer Input2 { float src2[]; };
#define LOAD_SRC2(i) LOAD3(src2, i)
#endif
#if defined(SECOND_DST_VEC4)
layout(std430, binding = OUTPUT2_BINDING) writeonly buffer Output2 { vec4 dst2[]; };
#define STORE_DST2(i, v) STORE4(dst2, i, v)
#else
layout(std430, binding = OUTPUT2_BINDING) writeonly buffer Output2 { float dst2[]; };
#define STORE_DST2(i, v) STORE3(dst2, i, v)
#endif
#endif
#if defined(COPY_VEC4)
// the output once more, as vec4[n] (for the kernels that read it: one load per element)
layout(std430, binding = OUTPUT3_BINDING) writeonly buffer Copy { vec4 copy[]; };
#define STORE_COPY(i, v) STORE4(copy, i, v)
#endif
#ifdef ROW_LIST
layout(std430, binding = TABLE_ROWS_BINDING) readonly buffer TableRows { int rows[]; };
#endif

uniform int count;  // number of rows
// the table's first row in the bound buffers (a table split over several buffers, one pass per
// part, viewer/gpu/tables.py): they hold rows row_base ..., indexed from 0
uniform int row_base;

// Rows of more than LONG_ROW terms (viewer/gpu/tables.py gives it) are always summed with
// compensation (see the top).  SHORT_ROWS: no row of the bound table has more (tables.py knows it
// from the offsets), so the test is left out: the same sums, without a branch per entry.
#ifndef LONG_ROW
#error "stencil.comp: LONG_ROW is defined by viewer/gpu/tables.py"
#endif
#ifdef SHORT_ROWS
const bool ONLY_SHORT_ROWS = true;
#else
const bool ONLY_SHORT_ROWS = false;
#endif
#ifdef PLAIN_SUMS
const bool PLAIN_FIRST = true;
#else
const bool PLAIN_FIRST = false;
#endif
#ifdef SECOND_PLAIN_SUMS
const bool PLAIN_SECOND = true;
#else
const bool PLAIN_SECOND = false;
#endif

#if COMPONENTS == 3 && defined(SPHERICAL)
// Weighted spherical average of the unit inputs of a row (Buss & Fillmore's iteration, as in
// spherical_apply): start at the normalized linear average q, then repeatedly average the log maps
// of the inputs in the tangent plane at q and map the average back with the exp map.
vec3 spherical_average(int begin, int end)
{
    vec3 q = vec3(0.0);
    for (int k = begin; k < end; ++k) {
        ENTRY(k, i, w)
        q += w * safe_normalize(LOAD_SRC(i));
    }
    q = safe_normalize(q);
    for (int it = 0; it < SPHERICAL_ITERATIONS; ++it) {
        vec3 u = vec3(0.0);
        for (int k = begin; k < end; ++k) {
            ENTRY(k, i, w)
            vec3 p = safe_normalize(LOAD_SRC(i));
            float c = clamp(dot(p, q), -1.0, 1.0);
            vec3 perp = p - c * q;
            float s = length(perp);
            // the angle between p and q: atan(s, c) equals acos(c) for unit vectors and, unlike
            // acos, stays accurate in float32 when p is close to q
            float theta = atan(s, c);
            float scale = s > 1e-12 ? theta / s : 1.0;
            u += perp * (scale * w);
        }
        float ul = length(u);
        q = safe_normalize(cos(ul) * q + (ul > 1e-15 ? sin(ul) / ul : 1.0) * u);
    }
    return q;
}
#endif

void main()
{
    int row = element_index();
    if (row >= count)
        return;
#ifdef ACTIVE_ROWS
    row = ACTIVE(row) - row_base;   // (the list holds the table's rows)
#endif
    int table_row = row + row_base;
#ifdef ROW_LIST
    int out_row = AT(rows, row);
    if (out_row < 0)
        return;
#else
    int out_row = table_row;
#endif
    int begin = OFFSET(row);
    int end = OFFSET(row + 1);
#if COMPONENTS == 1
    // compensated (Kahan) summation: rows of high-valence vertices have hundreds of small terms
    precise float acc = 0.0;
    precise float comp = 0.0;
    for (int k = begin; k < end; ++k) {
        ENTRY(k, i, w)
        precise float y = w * AT(src, i) - comp;
        precise float t = acc + y;
        comp = (t - acc) - y;
        acc = t;
    }
#ifdef CLAMP_OUTPUT
    acc = clamp(acc, 0.0, 1.0);
#endif
    PUT(dst, out_row, acc);
#elif COMPONENTS == 3
#ifdef SPHERICAL
    vec3 acc = spherical_average(begin, end);
#else
    // PLAIN_SUMS / SECOND_PLAIN_SUMS: rows of up to LONG_ROW terms summed plainly (the others
    // compensated all the same)
    bool short_row = ONLY_SHORT_ROWS || end - begin <= LONG_ROW;
    bool plain = PLAIN_FIRST && short_row;
    precise vec3 acc = vec3(0.0);
    precise vec3 comp = vec3(0.0);
#ifdef SECOND
    bool plain2 = PLAIN_SECOND && short_row;
    precise vec3 acc2 = vec3(0.0);
    precise vec3 comp2 = vec3(0.0);
#endif
    for (int k = begin; k < end; ++k) {
        ENTRY(k, i, w)
        precise vec3 x = w * LOAD_SRC(i);
        if (plain) {
            acc += x;
        } else {
            precise vec3 y = x - comp;
            precise vec3 t = acc + y;
            comp = (t - acc) - y;
            acc = t;
        }
#ifdef SECOND
        precise vec3 x2 = w * LOAD_SRC2(i);
        if (plain2) {
            acc2 += x2;
        } else {
            precise vec3 y2 = x2 - comp2;
            precise vec3 t2 = acc2 + y2;
            comp2 = (t2 - acc2) - y2;
            acc2 = t2;
        }
#endif
    }
#ifdef SECOND
#ifdef SECOND_NORMALIZE
    acc2 = safe_normalize(acc2);
#endif
    STORE_DST2(table_row, acc2);
#endif
#ifdef NORMALIZE_OUTPUT
    acc = safe_normalize(acc);
#endif
#endif
    STORE_DST(out_row, acc);
#if defined(COPY_VEC4)
    STORE_COPY(out_row, acc);
#endif
#else
#error "stencil.comp: COMPONENTS must be 1 or 3"
#endif
}
