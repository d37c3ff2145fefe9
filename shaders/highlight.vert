#version 430
// Highlighted cage elements (the selection, the element under the cursor) by vertex pulling:
// ids[] are control-vertex ids, bound where the cage's edges go.  PRIMITIVE selects what they are:
//   0 points:    vertex 6k + j is corner j of a square of `size` pixels around control vertex ids[k]
//   1 segments:  vertex 6k + j is corner j of a band `size` pixels wide along ids[2k] -> ids[2k + 1]
//   2 triangles: vertex k is control vertex ids[k] (faces fanned into triangles)
// Squares and bands are built in screen space, so their size is the same at any distance and no
// wide-line support is needed (core profiles have none).  slack[] holds, per element (square, band
// or triangle), how far behind the surface it may lie and still count as visible (behind.glsl),
// bound where the cage's sharpness goes; the fragment shader gets it with the view depth.
#include "common.glsl"

layout(std430, binding = POSITIONS_BINDING) readonly buffer Positions { float positions[]; };   // control positions
layout(std430, binding = CAGE_EDGES_BINDING) readonly buffer Ids { int ids[]; };
layout(std430, binding = CAGE_SHARPNESS_BINDING) readonly buffer Slack { float slack[]; };

uniform mat4 view;
uniform mat4 projection;
uniform int primitive;
uniform float size;             // pixels
uniform vec2 viewport_size;     // pixels

flat out float v_slack;
out float v_depth;

const vec2 SQUARE[6] = vec2[6](vec2(-1, -1), vec2(1, -1), vec2(1, 1), vec2(-1, -1), vec2(1, 1), vec2(-1, 1));
const vec2 BAND[6] = vec2[6](vec2(0, -1), vec2(1, -1), vec2(1, 1), vec2(0, -1), vec2(1, 1), vec2(0, 1));

vec4 clip_of(int vertex)
{
    return projection * (view * vec4(LOAD3(positions, vertex), 1.0));
}

float depth_of(int vertex)
{
    return -(view * vec4(LOAD3(positions, vertex), 1.0)).z;
}

void main()
{
    if (primitive == 2) {
        v_slack = AT(slack, gl_VertexID / 3);
        v_depth = depth_of(AT(ids, gl_VertexID));
        gl_Position = clip_of(AT(ids, gl_VertexID));
        return;
    }
    int k = gl_VertexID / 6;
    int j = gl_VertexID % 6;
    v_slack = AT(slack, k);
    if (primitive == 0) {
        v_depth = depth_of(AT(ids, k));
        vec4 c = clip_of(AT(ids, k));
        gl_Position = c + vec4(SQUARE[j] * size / viewport_size * c.w, 0.0, 0.0);
        return;
    }
    vec4 a = clip_of(AT(ids, 2 * k));
    vec4 b = clip_of(AT(ids, 2 * k + 1));
    if (a.w <= 0.0 || b.w <= 0.0) {          // an end behind the eye: not drawn
        gl_Position = vec4(2.0, 2.0, 2.0, 1.0);
        return;
    }
    vec2 sa = a.xy / a.w * viewport_size, sb = b.xy / b.w * viewport_size;   // twice the pixels
    vec2 d = sb - sa;
    d = length(d) > 0.0 ? normalize(d) : vec2(1.0, 0.0);
    vec2 n = vec2(-d.y, d.x);
    vec4 c = BAND[j].x > 0.5 ? b : a;
    v_depth = depth_of(BAND[j].x > 0.5 ? AT(ids, 2 * k + 1) : AT(ids, 2 * k));
    gl_Position = c + vec4(n * BAND[j].y * size / viewport_size * c.w, 0.0, 0.0);
}
