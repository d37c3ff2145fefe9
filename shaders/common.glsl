// semisharp: code shared by every shader, included by the loader (viewer/gpu/programs.py).
//
// Buffers hold vec3 data as float[3 * n] (no std430 vec3 padding) and ids as int32.
// The binding points (*_BINDING) are defined by the host from one Python table; compiling
// a shader any other way would silently use wrong bindings, so refuse.
#ifndef SEMISHARP_BINDINGS
#error "common.glsl: buffer bindings are not defined; load shaders through viewer/gpu/programs.py"
#endif

// Every array is read and written through AT(buf, i) and PUT(buf, i, v), never buf[i]: the loader
// (viewer/gpu/programs.py) follows each storage-buffer declaration with buf's AT and PUT, which are
// buf[i] there, or, for a buffer larger than one storage block (the host defines TEXELS_<binding>:
// viewer/gpu/storage.py), declares an imageBuffer over the buffer instead and loads and stores its
// texels.  The kernels' text is the same either way.
#define AT(buf, i) buf##_AT(i)
#define PUT(buf, i, v) buf##_PUT(i, v)
#define LOAD3(buf, i) vec3(AT(buf, 3 * (i)), AT(buf, 3 * (i) + 1), AT(buf, 3 * (i) + 2))
#define STORE3(buf, i, v) { vec3 store3_v_ = (v); int store3_i_ = 3 * (i); \
    PUT(buf, store3_i_, store3_v_.x); PUT(buf, store3_i_ + 1, store3_v_.y); PUT(buf, store3_i_ + 2, store3_v_.z); }

// The pipeline's own vec3 arrays (those no draw reads) may be vec4[n] instead (one load or store
// per element; w unused): a kernel's *_VEC4 define says which of its buffers are.
#define LOAD4(buf, i) AT(buf, i).xyz
#define STORE4(buf, i, v) PUT(buf, i, vec4((v), 0.0))

// A vec4[n] array a kernel gathers from may be read through an rgba32f imageBuffer over the same
// buffer instead (viewer.gpu.tables.GpuArray): llvmpipe loads image texels faster than
// storage-buffer elements.  Its *_IMAGE define says so.
#define LOAD_IMAGE(image, i) imageLoad(image, i).xyz

// v / |v|, and the zero vector for the zero vector (as viewer.shading.plan.normalize).
vec3 safe_normalize(vec3 v)
{
    float len = length(v);
    return len > 0.0 ? v / len : v;
}

#ifdef LIMIT_NORMAL_RULE
// The limit normal N_L of a slot from its limit tangents and its corner sum (the rule, and
// FLAT_CREASE, which the including shader declares, are explained in limit_normals.comp).
vec3 limit_normal(vec3 t1, vec3 t2, vec3 cc)
{
    vec3 tc = cross(t1, t2);
    if (dot(tc, cc) < 0.0)
        tc = -tc;
    bool use_cc = length(cc) > 0.0 && length(tc) <= FLAT_CREASE * (dot(t1, t1) + dot(t2, t2));
    return safe_normalize(use_cc ? cc : tc);
}
#endif

#ifdef LOCAL_SIZE
// The element of a compute invocation for a 2-D dispatch (programs.dispatch_size).
int element_index()
{
    return int(gl_GlobalInvocationID.x + gl_GlobalInvocationID.y * gl_NumWorkGroups.x * uint(LOCAL_SIZE));
}
#endif

// ACTIVE_ROWS (compute kernels): invocation i does the kernel's element active_rows[active_base + i]
// instead of element i (an incremental evaluation: only the rows an edit can change).
#ifdef ACTIVE_ROWS
layout(std430, binding = ACTIVE_ROWS_BINDING) readonly buffer ActiveRows { int active_rows[]; };
uniform int active_base;
#define ACTIVE(i) AT(active_rows, active_base + (i))
#else
#define ACTIVE(i) (i)
#endif
