#version 430
// The reduced picture scaled up, its colour filtered (linear).  Its depth stays in the reduced
// framebuffer, where picking reads it (viewer/app/scene.py Scene.surface_depth): writing
// gl_FragDepth here would cost a software rasteriser more than the smaller picture saves.

in vec2 v_uv;

uniform sampler2D color_image;     // the reduced picture's colour

out vec4 frag_color;

void main()
{
    frag_color = texture(color_image, v_uv);
}
