"""The GPU side (OpenGL 4.3 core through moderngl): evaluation of a Plan and drawing it.

    context.py   headless EGL context, the GL 4.3 capability check for any context, SEMISHARP_GL_DEBUG
    programs.py  shader files from shaders/: #include, injected #defines + #line, cache, error lines
    tables.py    GpuTable: a CSR Table in buffers, applied by shaders/stencil.comp, refilled in place
    pipeline.py  GpuPipeline: a Plan's tables on the GPU, set_plan() to take another, evaluate() per frame
    render.py    Renderer: the surface and the cage by vertex pulling, set_plan(), draw()
    camera.py    Camera matrices (pyrr): framing camera for headless pictures
    headless.py  offscreen 4x MSAA pictures read back (render, figures, image tests)
    png.py       8-bit RGB PNG read / write (zlib + struct)

Data flow is one way: Plan (numpy) -> GPU buffers -> pixels; nothing here changes a Plan.  Each GPU
object has one owner that releases it (``release()`` or a ``with`` block).
"""
