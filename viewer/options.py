"""The one validated options object shared by the command line, the viewer panel and the renderer.

Every field has a default; ``Options(...).validated()`` (or ``Options.create(**kw)``) refuses a bad
value with a ``SemisharpError`` naming the allowed values.  ``None`` for crease_method, boundary and
smooth_triangles means "what the mesh's tags say" (resolved with ``resolve_for(mesh)``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields, replace

from .errors import SemisharpError

CREASE_METHODS = ("uniform", "chaikin")
BOUNDARY_MODES = ("edge-only", "edge-and-corner", "none")
SMOOTH_TRIANGLES = ("catmark", "smooth")
WEIGHT_METHODS = ("one-ring", "ev", "ev-bilinear", "inverse-limit", "all", "none")
VARIANTS = ("A", "B")
DART_MODES = ("smooth", "sharp")
AVERAGING = ("linear", "spherical")
POSITIONS = ("limit", "level")
MODES = ("shaded", "isophotes", "weights", "normals", "difference")
NORMAL_FIELDS = ("limit", "subdivided", "blended")

MIN_LEVEL = 1   # limit stencils need an all-quad level
MAX_LEVEL = 8


@dataclass(frozen=True)
class Options:
    level: int = 3
    crease_method: str | None = None
    boundary: str | None = None
    smooth_triangles: str | None = None
    shading_level: int = 1
    weights_level: int = 1
    weights: str = "one-ring"
    variant: str = "B"
    darts: str = "smooth"
    p: float = 1.0
    averaging: str = "linear"
    positions: str = "limit"
    # what a picture shows (render / view)
    mode: str = "shaded"
    normals: str = "blended"
    isophote_frequency: float = 10.0

    @classmethod
    def create(cls, **kw) -> "Options":
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(kw) - names)
        if unknown:
            raise SemisharpError(f"unknown option(s): {', '.join(unknown)}")
        return cls(**kw).validated()

    def with_(self, **kw) -> "Options":
        return replace(self, **kw).validated()

    def validated(self, clamp_levels: bool = False) -> "Options":
        """Check every field; with clamp_levels (the viewer) S and W are clamped to L instead of refused."""
        _int_in("level", self.level, MIN_LEVEL, MAX_LEVEL)
        _int_in("shading-level", self.shading_level, 0, MAX_LEVEL)
        _int_in("weights-level", self.weights_level, 0, MAX_LEVEL)
        _choice("crease-method", self.crease_method, CREASE_METHODS, allow_none=True)
        _choice("boundary", self.boundary, BOUNDARY_MODES, allow_none=True)
        _choice("smooth-triangles", self.smooth_triangles, SMOOTH_TRIANGLES, allow_none=True)
        _choice("weights", self.weights, WEIGHT_METHODS)
        _choice("variant", self.variant, VARIANTS)
        _choice("darts", self.darts, DART_MODES)
        _choice("averaging", self.averaging, AVERAGING)
        _choice("positions", self.positions, POSITIONS)
        _choice("mode", self.mode, MODES)
        _choice("normals", self.normals, NORMAL_FIELDS)
        for name, value in (("p", self.p), ("isophote-frequency", self.isophote_frequency)):
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) or value <= 0:
                raise SemisharpError(f"--{name} must be a finite number > 0 (got {value!r})")
        opts = self
        if clamp_levels:
            opts = replace(opts, shading_level=min(opts.shading_level, opts.level),
                           weights_level=min(opts.weights_level, opts.level))
        if opts.shading_level > opts.level:
            raise SemisharpError(f"--shading-level {opts.shading_level} must be <= --level {opts.level}")
        if opts.weights_level > opts.level:
            raise SemisharpError(f"--weights-level {opts.weights_level} must be <= --level {opts.level}")
        return opts

    def resolve_for(self, mesh) -> "Options":
        """Fill crease_method / boundary / smooth_triangles from the mesh's tags where not given."""
        return replace(
            self,
            crease_method=self.crease_method or mesh.crease_method or "uniform",
            boundary=self.boundary or mesh.interpolate_boundary or "edge-and-corner",
            smooth_triangles=self.smooth_triangles or mesh.smooth_triangles or "catmark",
        )


def _choice(name, value, allowed, allow_none=False):
    if value is None and allow_none:
        return
    if value not in allowed:
        raise SemisharpError(f"--{name}: invalid value {value!r}; allowed: {', '.join(allowed)}")


def _int_in(name, value, lo, hi):
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise SemisharpError(f"--{name} must be an integer from {lo} to {hi} (got {value!r})")
