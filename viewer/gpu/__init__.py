"""The GPU side (OpenGL 4.3 core through moderngl): evaluation of a Plan and drawing it.

    context.py   headless EGL context, the GL 4.3 capability check for any context, SEMISHARP_GL_DEBUG
    programs.py  shader files from shaders/: #include, injected #defines + #line, cache, error lines
    tables.py    GpuTable: a CSR Table in buffers, applied by shaders/stencil.comp, refilled in place
    objects.py   GpuObjects: every GL object as a typed record with one owner; same() is the one
                 rule "the same serial (or equal arrays) is uploaded already"
    derived.py   the tables the GPU derives from a plan's (pairs, limit tables, rest rows, corner
                 normals), from the analyses the plan's upload prepared
    pipeline.py  GpuPipeline: the schedule and the apply: set_plan() takes a plan's prepared upload
                 (viewer.shading.upload), evaluate() per frame
    render.py    Renderer: the surface and the cage by vertex pulling, set_plan(), draw()
    camera.py    Camera matrices (pyrr): framing camera for headless pictures
    headless.py  offscreen 4x MSAA pictures read back (render, figures, image tests)
    png.py       8-bit RGB PNG read / write (zlib + struct)

Data flow is one way: Plan (numpy) -> GPU buffers -> pixels; nothing here changes a Plan.  Each GPU
object has one owner that releases it (``release()`` or a ``with`` block).
"""
