"""OpenGL contexts: a headless EGL context for rendering and GPU evaluation, and the debug checks.

Everything on the GPU side needs OpenGL 4.3 core (compute shaders, shader storage buffers).  On a
machine without a GPU, Mesa's llvmpipe software rasteriser provides it through EGL.

Debug mode: with the environment variable ``SEMISHARP_GL_DEBUG=1`` every dispatch and draw is
followed by a ``glGetError`` (``ctx.error``); a pending error raises ``SemisharpError`` naming the
step.  It is off by default because ``glGetError`` synchronises the pipeline.
"""

from __future__ import annotations

import os

import moderngl

from ..errors import SemisharpError

REQUIRED_GL = 430

_INSTALL_HINT = ("install Mesa's EGL and software OpenGL driver "
                 "(apt-get install libegl1 libgl1-mesa-dri libegl-mesa0) or a GPU driver")

_shared: moderngl.Context | None = None


def create_headless_context(require: int = REQUIRED_GL) -> moderngl.Context:
    """A new standalone OpenGL ``require`` (default 4.3 core) context through EGL (no window, no display).

    Raises SemisharpError with a one-line message when none can be created.
    """
    try:
        ctx = moderngl.create_standalone_context(backend="egl", require=require)
    except Exception as exc:  # moderngl raises plain Exception / moderngl.Error with driver text
        reason = " ".join(str(exc).split()) or type(exc).__name__
        raise SemisharpError(
            f"no OpenGL {require // 100}.{require % 100 // 10} context could be created through EGL "
            f"({reason}); {_INSTALL_HINT}") from None
    if ctx.version_code < require:
        version = ctx.version_code
        ctx.release()
        raise SemisharpError(
            f"no OpenGL {require // 100}.{require % 100 // 10} context could be created through EGL "
            f"(got OpenGL {version // 100}.{version % 100 // 10}); {_INSTALL_HINT}")
    return ctx


def check_capabilities(ctx: moderngl.Context, require: int = REQUIRED_GL) -> None:
    """Refuse, with one line, any context (EGL or a window's) older than OpenGL ``require`` (4.3):
    compute shaders and shader storage buffers are what the pipeline is made of."""
    if ctx.version_code < require:
        version = ctx.version_code
        raise SemisharpError(
            f"this OpenGL context is version {version // 100}.{version % 100 // 10}; semisharp needs "
            f"OpenGL {require // 100}.{require % 100 // 10} core (compute shaders); {_INSTALL_HINT}")


def shared_headless_context() -> moderngl.Context:
    """One headless context per process, created on first use (render_image and the tests share it)."""
    global _shared
    if _shared is None:
        _shared = create_headless_context()
    return _shared


def debug_enabled() -> bool:
    """True when SEMISHARP_GL_DEBUG is set to a value other than '', '0', 'false', 'no', 'off'."""
    return os.environ.get("SEMISHARP_GL_DEBUG", "").strip().lower() not in ("", "0", "false", "no", "off")


def check_gl(ctx: moderngl.Context, step: str) -> None:
    """In debug mode, raise SemisharpError if an OpenGL error is pending after ``step``."""
    if not debug_enabled():
        return
    error = ctx.error
    if error != "GL_NO_ERROR":
        raise SemisharpError(f"OpenGL error {error} after {step}")
