#version 430
// The reduced picture of the viewer's interactive frames (viewer/app/scene.py) drawn over the whole
// window-sized picture: one triangle that covers the viewport, no vertex buffer (gl_VertexID
// 0, 1, 2 -> clip corners (-1, -1), (3, -1), (-1, 3)).

out vec2 v_uv;

void main()
{
    vec2 corner = vec2(float((gl_VertexID & 1) << 2) - 1.0, float((gl_VertexID & 2) << 1) - 1.0);
    v_uv = corner * 0.5 + 0.5;
    gl_Position = vec4(corner, 0.0, 1.0);
}
