#version 430
// Limit positions and limit tangents in one gather: a CSR table with three weights per entry
// (plan.limit_fused: the limit position, tangent1 and tangent2 rows of each level-L vertex, over
// the union of their columns), so that each position is read once for the three sums
//
//     out_j[i] = sum_{k = offsets[i]}^{offsets[i+1]-1} weight_j[k] * in[index[k]]
//
// written to OUTPUT (j = 0, the limit positions), OUTPUT2 and OUTPUT3 (the tangents of the
// vertex's regular slot).
//
// NORMAL_LIMIT: the first weights also applied to the slot normals at INPUT2 (NORMALS_VEC4: vec4[n]),
// normalized and written to OUTPUT4: the normal-limit rows that are the limit-position rows.
// LIMIT_NORMALS: N_L of the row's (regular) slot as well, from the two tangents and, with
// CORNER_SUMS, the corner sum at INPUT3 (limit_normals.comp's rule; without, the rule for a zero
// corner sum: the same bits where the sum is zero, and the pipeline runs the rows with a corner
// sum again with CORNER_SUMS), written to OUTPUT5 (LIMIT_NORMALS_VEC4: vec4[n]).
// NO_TANGENTS (with LIMIT_NORMALS): the tangents are not written (nothing else reads them).
// SRC_IMAGE, NORMALS_IMAGE: the positions / slot normals (vec4[n]) read through imageBuffers (common.glsl).
// SRC_VEC4, TANGENTS_VEC4 (the corner sums too): the positions read, the tangents written as vec4[n] (not float[3n]).
// ROW_LIST: invocation i computes row i and writes element rows[i] of the three outputs (-1: skip),
// as in stencil.comp (a patch of a few rows, viewer/gpu/tables.py).
const float FLAT_CREASE = 1e-3;    // limit_normals.comp's (LIMIT_NORMALS applies its rule)
#define LIMIT_NORMAL_RULE
#include "common.glsl"

layout(local_size_x = LOCAL_SIZE) in;

// each entry as (its three weights, its input index's bits): one load per entry; TABLE_IMAGES: the
// offsets and entries read through imageBuffers over their buffers (common.glsl)
#ifdef TABLE_IMAGES
layout(r32i, binding = OFFSETS_IMAGE_UNIT) readonly uniform iimageBuffer offsets_image;
#define OFFSET(r) imageLoad(offsets_image, r).x
layout(rgba32f, binding = ENTRIES_IMAGE_UNIT) readonly uniform imageBuffer entries_image;
#define ENTRY(k, i, w) vec4 entry_ = imageLoad(entries_image, k); int i = floatBitsToInt(entry_.w); vec3 w = entry_.xyz;
#else
layout(std430, binding = TABLE_OFFSETS_BINDING) readonly buffer TableOffsets { int offsets[]; };
#define OFFSET(r) AT(offsets, r)
layout(std430, binding = TABLE_ENTRIES_BINDING) readonly buffer TableEntries { vec4 entries[]; };
#define ENTRY(k, i, w) vec4 entry_ = AT(entries, k); int i = floatBitsToInt(entry_.w); vec3 w = entry_.xyz;
#endif
#if defined(SRC_IMAGE)
layout(rgba32f, binding = SRC_IMAGE_UNIT) readonly uniform imageBuffer src_image;
#define LOAD_SRC(i) LOAD_IMAGE(src_image, i)
#elif defined(SRC_VEC4)
layout(std430, binding = INPUT_BINDING) readonly buffer Input { vec4 src[]; };
#define LOAD_SRC(i) LOAD4(src, i)
#else
layout(std430, binding = INPUT_BINDING) readonly buffer Input { float src[]; };
#define LOAD_SRC(i) LOAD3(src, i)
#endif
layout(std430, binding = OUTPUT_BINDING) writeonly buffer Output { float limit_positions[]; };
#ifdef TANGENTS_VEC4
layout(std430, binding = OUTPUT2_BINDING) writeonly buffer Output2 { vec4 tangent1[]; };
layout(std430, binding = OUTPUT3_BINDING) writeonly buffer Output3 { vec4 tangent2[]; };
#define STORE_TANGENT(buf, i, v) STORE4(buf, i, v)
#else
layout(std430, binding = OUTPUT2_BINDING) writeonly buffer Output2 { float tangent1[]; };
layout(std430, binding = OUTPUT3_BINDING) writeonly buffer Output3 { float tangent2[]; };
#define STORE_TANGENT(buf, i, v) STORE3(buf, i, v)
#endif
#ifdef ROW_LIST
layout(std430, binding = TABLE_ROWS_BINDING) readonly buffer TableRows { int rows[]; };
#endif
#ifdef NORMAL_LIMIT
#ifdef ROW_LIST
#error "limit_stencil.comp: NORMAL_LIMIT is for a whole table"
#endif
#if defined(NORMALS_IMAGE)
layout(rgba32f, binding = SRC2_IMAGE_UNIT) readonly uniform imageBuffer normals_image;
#define LOAD_NORMAL(i) LOAD_IMAGE(normals_image, i)
#elif defined(NORMALS_VEC4)
layout(std430, binding = INPUT2_BINDING) readonly buffer Normals { vec4 normals[]; };
#define LOAD_NORMAL(i) LOAD4(normals, i)
#else
layout(std430, binding = INPUT2_BINDING) readonly buffer Normals { float normals[]; };
#define LOAD_NORMAL(i) LOAD3(normals, i)
#endif
layout(std430, binding = OUTPUT4_BINDING) writeonly buffer Output4 { float normal_limit[]; };
#endif
#ifdef LIMIT_NORMALS
#if !defined(CORNER_SUMS)
#define LOAD_CORNER(i) vec3(0.0)
#elif defined(TANGENTS_VEC4)
layout(std430, binding = INPUT3_BINDING) readonly buffer CornerNormal { vec4 corner_normal[]; };
#define LOAD_CORNER(i) LOAD4(corner_normal, i)
#else
layout(std430, binding = INPUT3_BINDING) readonly buffer CornerNormal { float corner_normal[]; };
#define LOAD_CORNER(i) LOAD3(corner_normal, i)
#endif
#ifdef LIMIT_NORMALS_VEC4
layout(std430, binding = OUTPUT5_BINDING) writeonly buffer LimitNormals { vec4 limit_normals[]; };
#define STORE_LIMIT_NORMAL(i, v) STORE4(limit_normals, i, v)
#else
layout(std430, binding = OUTPUT5_BINDING) writeonly buffer LimitNormals { float limit_normals[]; };
#define STORE_LIMIT_NORMAL(i, v) STORE3(limit_normals, i, v)
#endif
#endif

uniform int count;  // number of rows
// the table's first row in the bound buffers (a table split over several buffers, one pass per
// part, viewer/gpu/tables.py): they hold rows row_base ..., indexed from 0
uniform int row_base;

// Rows longer than LONG_ROW (viewer/gpu/tables.py gives it) are summed with compensation (Kahan,
// `precise` keeping the rounding-error terms): float32 then loses no accuracy on the long rows of
// high-valence vertices (a valence-360 pole row has 721 terms); shorter rows, nearly all, are
// summed plainly (measured faster).  SHORT_ROWS: the bound table has no longer row, and the
// compensated loop is compiled out (as stencil.comp's).
#ifndef LONG_ROW
#error "limit_stencil.comp: LONG_ROW is defined by viewer/gpu/tables.py"
#endif
#ifdef SHORT_ROWS
const bool ONLY_SHORT_ROWS = true;
#else
const bool ONLY_SHORT_ROWS = false;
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
    vec3 p = vec3(0.0), a = vec3(0.0), b = vec3(0.0);
#ifdef NORMAL_LIMIT
    // the first weights applied to the slot normals too, summed as stencil.comp sums (the same
    // bits as the normal-limit rows that these rows are), then normalized
    precise vec3 n = vec3(0.0);
    precise vec3 cn = vec3(0.0);
#define NORMAL_STEP_KAHAN(i, w) { precise vec3 nx = (w) * LOAD_NORMAL(i); precise vec3 ny = nx - cn; \
                                  precise vec3 nt = n + ny; cn = (nt - n) - ny; n = nt; }
#ifdef NORMALS_PLAIN_SUMS    // (as stencil.comp's PLAIN_SUMS: plainly in the rows of up to LONG_ROW terms)
#define NORMAL_STEP(i, w) { precise vec3 nx = (w) * LOAD_NORMAL(i); n += nx; }
#else
#define NORMAL_STEP(i, w) NORMAL_STEP_KAHAN(i, w)
#endif
#else
#define NORMAL_STEP(i, w)
#define NORMAL_STEP_KAHAN(i, w)
#endif
    if (ONLY_SHORT_ROWS || end - begin <= LONG_ROW) {
        for (int k = begin; k < end; ++k) {
            ENTRY(k, i, w)
            vec3 x = LOAD_SRC(i);
            p += w.x * x;
            a += w.y * x;
            b += w.z * x;
            NORMAL_STEP(i, w.x)
        }
    } else {
        precise vec3 sp = vec3(0.0), sa = vec3(0.0), sb = vec3(0.0);
        precise vec3 cp = vec3(0.0), ca = vec3(0.0), cb = vec3(0.0);
        for (int k = begin; k < end; ++k) {
            ENTRY(k, i, w)
            vec3 x = LOAD_SRC(i);
            NORMAL_STEP_KAHAN(i, w.x)
            precise vec3 y = w.x * x - cp;
            precise vec3 t = sp + y;
            cp = (t - sp) - y;
            sp = t;
            y = w.y * x - ca;
            t = sa + y;
            ca = (t - sa) - y;
            sa = t;
            y = w.z * x - cb;
            t = sb + y;
            cb = (t - sb) - y;
            sb = t;
        }
        p = sp;
        a = sa;
        b = sb;
    }
    STORE3(limit_positions, out_row, p);
#ifndef NO_TANGENTS
    STORE_TANGENT(tangent1, out_row, a);
    STORE_TANGENT(tangent2, out_row, b);
#endif
#ifdef LIMIT_NORMALS
    // the slot's N_L from these tangents and its corner sum (limit_normals.comp's rule; the slots
    // whose tangents other tables write are done again there)
    STORE_LIMIT_NORMAL(out_row, limit_normal(a, b, LOAD_CORNER(out_row)));
#endif
#ifdef NORMAL_LIMIT
    STORE3(normal_limit, table_row, safe_normalize(n));
#endif
}
