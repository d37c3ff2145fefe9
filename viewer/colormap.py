"""The heat map: the one colour map of the pictures (blend weights, the difference of two normal
fields) and of their colour bars, in one place for Python and the shaders.

Its stops are :data:`HEAT_STOPS` (blue 0 -> cyan -> green -> yellow -> red 1), equally spaced on
[0, 1], linearly interpolated.  Python draws with :func:`heat` (the figures' and the panel's colour
bars); the shaders with ``heat(x)`` of ``shaders/colormap.glsl``, whose stops the shader loader
(viewer.gpu.programs) defines from :func:`glsl_defines` when a shader includes that file, so the
two can never disagree.
"""

from __future__ import annotations

import numpy as np

#: (n, 3) float64 RGB in [0, 1] at x = 0, 1/(n-1), ..., 1.
HEAT_STOPS = np.array([(0.10, 0.25, 0.90), (0.10, 0.80, 0.95), (0.20, 0.80, 0.20),
                       (0.98, 0.90, 0.15), (0.90, 0.12, 0.10)])
HEAT_STOPS.setflags(write=False)


def heat(x: np.ndarray) -> np.ndarray:
    """(n, 3) float64 colours of the heat map at x, clamped to [0, 1] (as colormap.glsl's heat())."""
    last = len(HEAT_STOPS) - 1
    t = np.clip(np.asarray(x, dtype=np.float64), 0.0, 1.0) * float(last)
    i = np.minimum(t.astype(int), last - 1)
    f = (t - i)[:, None]
    return HEAT_STOPS[i] * (1 - f) + HEAT_STOPS[i + 1] * f


def glsl_defines() -> dict:
    """The #defines colormap.glsl needs: HEAT_STOP_COUNT and HEAT_STOPS (a vec3 array constructor)."""
    stops = ", ".join("vec3(" + ", ".join(repr(float(c)) for c in stop) + ")" for stop in HEAT_STOPS)
    n = len(HEAT_STOPS)
    return {"HEAT_STOP_COUNT": n, "HEAT_STOPS": f"vec3[{n}]({stops})"}
