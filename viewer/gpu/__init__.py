"""The GPU side (OpenGL 4.3 core through moderngl): evaluation of a Plan and drawing it.

    context.py   headless EGL context, SEMISHARP_GL_DEBUG checks
    programs.py  shader files from shaders/: #include, injected #defines + #line, cache, error lines
    tables.py    GpuTable: a CSR Table in buffers, applied by shaders/stencil.comp
    pipeline.py  GpuPipeline: every table of a Plan uploaded once, evaluate() per frame, read_frame()
    render.py    Renderer (surface + cage by vertex pulling), render_image, render_to_png
    png.py       8-bit RGB PNG read / write (zlib + struct)

Data flow is one way: Plan (numpy) -> GPU buffers -> pixels; nothing here changes a Plan.
"""
