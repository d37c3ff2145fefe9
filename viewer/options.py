"""The one validated options object shared by the command line, the viewer panel and the renderer.

Every field of :class:`Options` describes itself (dataclass field metadata, collected in
:data:`FIELDS` as :class:`OptionField` records): its allowed values (choices, an integer or number
range, or on/off), its default, its command-line flag, a help text in the paper's terms (the
panel's tooltip too), a short panel label, the commands that take it (``"shared"``: view, render
and refine; ``"picture"``: view and render) and what a change of it invalidates:

=============== ===================================================================================
``refinement``  the refinement tables (topology and sharpness per level): scheme, level,
                crease_method, boundary, smooth_triangles
``plan``        the plan's shading tables (normal slots, blend weights) and how N_S starts:
                shading_level, weights_level, weights, variant, darts, normal_weights, renormalize
``evaluation``  only which kernel evaluates the kept plan: averaging
``picture``     only the drawing: positions, p, mode, normals, isophote_frequency, wireframe, up
=============== ===================================================================================

Each kind implies the ones after it (new refinement tables need a new plan, which is evaluated and
drawn); :meth:`Options.changes` tells what differs between two option objects.

The choices of ``weights`` and ``mode`` and their help texts are read from the registries of
blend-weight methods (viewer.weight_methods) and picture modes (viewer.picture_modes), which also
say what each method or mode needs.

An ``Options`` is validated when it is made: a bad value raises a ``SemisharpError`` naming the
field and its flag, e.g. ``option variant (--variant): invalid value 'C'; allowed: A, B``.  The
shading level S and the weights level W must not exceed the level L; the command line refuses
S > L or W > L, the viewer clamps them instead (``Options.clamped(**kw)``,
``options.with_(clamp_levels=True, **kw)``).  ``None`` for scheme, crease_method, boundary,
smooth_triangles and up means "what the mesh's tags say" (resolved with ``resolve_for(mesh)``).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field, fields

from .errors import SemisharpError
from .picture_modes import PICTURE_MODES
from .weight_methods import WEIGHT_METHODS as _WEIGHT_METHOD_RECORDS

SCHEMES = ("catmark", "loop")
CREASE_METHODS = ("uniform", "chaikin")
BOUNDARY_MODES = ("edge-only", "edge-and-corner", "none")
SMOOTH_TRIANGLES = ("catmark", "smooth")
WEIGHT_METHODS = tuple(m.name for m in _WEIGHT_METHOD_RECORDS)   # viewer.weight_methods
VARIANTS = ("A", "B")
DART_MODES = ("smooth", "sharp")
AVERAGING = ("linear", "spherical")
NORMAL_WEIGHTS = ("uniform", "angle", "area", "corner-area")
RENORMALIZE = ("level", "end")
POSITIONS = ("limit", "level")
MODES = tuple(m.name for m in PICTURE_MODES)                      # viewer.picture_modes
NORMAL_FIELDS = ("limit", "subdivided", "blended")
UP_AXES = ("y", "z")

MIN_LEVEL = 1   # limit stencils need a level of quads (Catmull-Clark) or triangles (Loop)
MAX_LEVEL = 8

#: What a change invalidates, from the deepest: each kind implies the ones after it.
INVALIDATIONS = ("refinement", "plan", "evaluation", "picture")
#: The commands that take an option, by its ``commands`` group.
COMMANDS = {"shared": ("view", "render", "refine"), "picture": ("view", "render")}
KINDS = ("choice", "int", "float", "bool")


@dataclass(frozen=True)
class OptionField:
    """The description of one field of :class:`Options`.

    kind: ``"choice"`` (one of ``choices``), ``"int"`` (``minimum``-``maximum``), ``"float"``
    (a finite number from ``minimum``, excluded when ``open_minimum``, to ``maximum``, None: no
    bound) or ``"bool"``.  ``at_most`` names another integer field this one may not exceed (S and
    W: the level).  ``unset`` says what None means, and only then is None allowed.
    ``panel_range`` is a slider's range for a number whose allowed range is open-ended (values
    outside it stay valid).  ``command_defaults`` and ``required_for`` are the command-line
    exceptions to ``default`` (``--positions`` is ``level`` for refine; refine requires
    ``--level``).
    """

    name: str
    kind: str
    default: object
    label: str
    help: str
    commands: str
    invalidates: str
    choices: tuple = ()
    minimum: float | None = None
    maximum: float | None = None
    open_minimum: bool = False
    at_most: str | None = None
    unset: str | None = None
    metavar: str | None = None
    panel_range: tuple | None = None
    command_defaults: tuple = ()
    required_for: tuple = ()

    def __post_init__(self):
        problems = []
        if self.kind not in KINDS:
            problems.append(f"kind {self.kind!r}")
        if self.commands not in COMMANDS:
            problems.append(f"commands {self.commands!r}")
        if self.invalidates not in INVALIDATIONS:
            problems.append(f"invalidates {self.invalidates!r}")
        if not self.label or not self.help:
            problems.append("no label or help")
        if (self.kind == "choice") != bool(self.choices):
            problems.append("choices")
        if self.kind == "int" and (self.minimum is None or self.maximum is None):
            problems.append("an integer needs a minimum and a maximum")
        if problems:   # a mistake in this module, not in the user's input
            raise ValueError(f"option {self.name}: bad description: {', '.join(problems)}")

    @property
    def flag(self) -> str:
        return "--" + self.name.replace("_", "-")

    def takes(self, command: str) -> bool:
        """Whether ``command`` (view, render, refine, ...) takes this option."""
        return command in COMMANDS[self.commands]

    def error(self, problem: str) -> SemisharpError:
        return SemisharpError(f"option {self.name} ({self.flag}): {problem}")

    def check(self, value):
        """``value`` in its canonical type (int, float, str, bool or None); a SemisharpError naming
        the option where it is not allowed.  (``at_most`` is checked by Options, which knows both.)"""
        if value is None and self.unset is not None:
            return None
        if self.kind == "choice":
            if isinstance(value, str) and value in self.choices:
                return str(value)
            raise self.error(f"invalid value {value!r}; allowed: {', '.join(self.choices)}")
        if self.kind == "bool":
            if isinstance(value, bool):
                return value
            raise self.error(f"invalid value {value!r}; allowed: True, False")
        if self.kind == "int":
            if (isinstance(value, numbers.Integral) and not isinstance(value, bool)
                    and self.minimum <= value <= self.maximum):
                return int(value)
            raise self.error(f"{value!r} is not {self.values_text()}")
        ok = isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)
        if ok and self.minimum is not None:
            ok = value > self.minimum if self.open_minimum else value >= self.minimum
        if ok and self.maximum is not None:
            ok = value <= self.maximum
        if ok:
            return float(value)
        raise self.error(f"{value!r} is not {self.values_text()}")

    def values_text(self) -> str:
        """The allowed values in words: 'an integer 1-8', 'a finite number > 0', 'one of A, B'."""
        if self.kind == "choice":
            return "one of " + ", ".join(self.choices)
        if self.kind == "bool":
            return "on or off"
        if self.kind == "int":
            text = f"an integer from {self.minimum} to {self.maximum}"
            return text + (f", at most --{self.at_most.replace('_', '-')}" if self.at_most else "")
        bounds = []
        if self.minimum is not None:
            bounds.append(f"{'>' if self.open_minimum else '>='} {self.minimum:g}")
        if self.maximum is not None:
            bounds.append(f"<= {self.maximum:g}")
        return "a finite number" + (" " + " and ".join(bounds) if bounds else "")

    def default_for(self, command: str | None = None):
        """The default value, for ``command`` where the command line differs (None: Options')."""
        return dict(self.command_defaults).get(command, self.default)

    def default_text(self, command: str | None = None) -> str:
        """The default in words: 'required', '3', "the mesh's 't creasemethod' tag, else uniform"."""
        if command in self.required_for:
            return "required"
        value = self.default_for(command)
        if value is None:
            return self.unset
        if isinstance(value, bool):
            return "on" if value else "off"
        if isinstance(value, float):
            return f"{value:g}"
        return str(value)

    def cli_metavar(self) -> str:
        if self.kind == "choice":
            return "{" + ",".join(self.choices) + "}"
        return self.metavar or self.name.upper()

    def cli_help(self, command: str | None = None) -> str:
        """The help of the flag: the description, the allowed values, the default last."""
        default = self.default_text(command)
        if self.kind == "choice":     # the description names every choice
            text = self.help
        else:
            text = f"{self.help}; {self.values_text()}"
        return text + (" (required)" if default == "required" else f" (default: {default})")


def _describe(default, **description):
    return field(default=default, metadata={"option": description})


def _choices_help(intro: str, records) -> str:
    """'intro: a (its help), b (its help) or c (its help)' from records with a name and a help."""
    parts = [f"{r.name} ({r.help})" for r in records]
    return f"{intro}: " + (", ".join(parts[:-1]) + " or " + parts[-1] if len(parts) > 1 else parts[0])


@dataclass(frozen=True)
class Options:
    """Subdivision, shading and picture options; every value is checked when the object is made."""

    # shared by view, render and refine
    scheme: str | None = _describe(
        None, kind="choice", choices=SCHEMES, label="Scheme",
        unset="the mesh's subdivisionScheme (a USD file's), else catmark",
        help="subdivision scheme: catmark (Catmull-Clark, any polygons) or loop (Loop, every face a "
             "triangle); both with OpenSubdiv's rules for (semi-)sharp creases",
        commands="shared", invalidates="refinement")
    level: int = _describe(
        3, kind="int", minimum=MIN_LEVEL, maximum=MAX_LEVEL, metavar="N", label="Level L",
        help="subdivision level L: the control mesh is refined L times and the level-L mesh is shown "
             "or written (L >= 1: the limit stencils need an all-quad level, all-triangle for Loop)",
        commands="shared", invalidates="refinement", required_for=("refine",))
    crease_method: str | None = _describe(
        None, kind="choice", choices=CREASE_METHODS, label="Crease method",
        unset="the mesh's 't creasemethod' tag, else uniform",
        help="how semi-sharp creases decay from level to level: uniform (sharpness s becomes s-1) or "
             "chaikin (0.75 s + 0.25 times the mean of the other semi-sharp edges at the vertex, minus 1)",
        commands="shared", invalidates="refinement")
    boundary: str | None = _describe(
        None, kind="choice", choices=BOUNDARY_MODES, label="Boundary",
        unset="the mesh's 't interpolateboundary' tag, else edge-and-corner",
        help="boundary interpolation: edge-and-corner (boundary edges are infinitely sharp and a "
             "boundary vertex with one face is a corner), edge-only (boundary edges infinitely sharp, "
             "no corners) or none (the faces at boundary vertices with a boundary edge that is not "
             "infinitely sharp become holes, then as edge-only)",
        commands="shared", invalidates="refinement")
    smooth_triangles: str | None = _describe(
        None, kind="choice", choices=SMOOTH_TRIANGLES, label="Smooth triangles",
        unset="the mesh's 't smoothtriangles' tag, else catmark",
        help="smooth edge points next to triangles: catmark (plain Catmull-Clark) or smooth "
             "(face weight 0.47 per triangle)",
        commands="shared", invalidates="refinement")
    shading_level: int = _describe(
        1, kind="int", minimum=0, maximum=MAX_LEVEL, at_most="level", metavar="S", label="Shading level S",
        help="level S where subdivision shading starts: the level-S face normals (one per sector at "
             "sharp vertices) are subdivided like positions up to level L and taken to their limit, N_S",
        commands="shared", invalidates="plan")
    weights_level: int = _describe(
        1, kind="int", minimum=0, maximum=MAX_LEVEL, at_most="level", metavar="W", label="Weights level W",
        help="level W where the blend weights b are set by the weight method, then subdivided with "
             "the position rules and taken to their limit",
        commands="shared", invalidates="plan")
    weights: str = _describe(
        "one-ring", kind="choice", choices=WEIGHT_METHODS, label="Blend weights",
        help=_choices_help("blend weight method", _WEIGHT_METHOD_RECORDS),
        commands="shared", invalidates="plan")
    variant: str = _describe(
        "B", kind="choice", choices=VARIANTS, label="Variant",
        help="B: sharp vertices start with blend weight 0 and are no seeds (a sharp extraordinary vertex "
             "gives no 1 to its one-ring), so the limit normal is kept at sharp edges; A: they are "
             "weighted by valence like any vertex",
        commands="shared", invalidates="plan")
    darts: str = _describe(
        "smooth", kind="choice", choices=DART_MODES, label="Darts",
        help="darts (one interior edge of s > 0 at the vertex): smooth (weighted like any vertex) or "
             "sharp (treated as sharp vertices, which matters under variant B)",
        commands="shared", invalidates="plan")
    p: float = _describe(
        1.0, kind="float", minimum=0.0, open_minimum=True, metavar="P", panel_range=(0.1, 8.0),
        label="Exponent p",
        help="exponent p of the blend N_B = normalize((1 - b^p) N_L + b^p N_S); a larger p keeps more "
             "of the limit normal",
        commands="shared", invalidates="picture")
    normal_weights: str = _describe(
        "uniform", kind="choice", choices=NORMAL_WEIGHTS, label="Start weights",
        help="how the level-S face normals are weighted into each normal slot where N_S starts: uniform "
             "(unit face normals), angle (unit face normals times the face's corner angle at the vertex), "
             "area (face area vectors) or corner-area (the cross product of the corner's two edges, as "
             "the paper authors' tool does)",
        commands="shared", invalidates="plan")
    renormalize: str = _describe(
        "level", kind="choice", choices=RENORMALIZE, label="Renormalize",
        help="when linear averaging normalizes the subdivided normals: level (after the start and after "
             "every level, as AB08's linear averaging) or end (after the start and after the limit only)",
        commands="shared", invalidates="plan")
    averaging: str = _describe(
        "linear", kind="choice", choices=AVERAGING, label="Averaging",
        help="how subdivided normals are averaged: linear (weighted sums, normalized after the limit) "
             "or spherical (AB08's weighted spherical mean at every step)",
        commands="shared", invalidates="evaluation")
    positions: str = _describe(
        "limit", kind="choice", choices=POSITIONS, label="Positions",
        help="positions shown or written: limit (the limit surface at the level-L vertices) or level "
             "(the level-L vertices themselves)",
        commands="shared", invalidates="picture", command_defaults=(("refine", "level"),))
    # what a picture shows (render / view)
    mode: str = _describe(
        "shaded", kind="choice", choices=MODES, label="Mode",
        help=_choices_help("what the picture shows", PICTURE_MODES),
        commands="picture", invalidates="picture")
    normals: str = _describe(
        "blended", kind="choice", choices=NORMAL_FIELDS, label="Normal field",
        help="normal field: limit (N_L), subdivided (N_S) or blended (N_B)",
        commands="picture", invalidates="picture")
    isophote_frequency: float = _describe(
        10.0, kind="float", minimum=0.0, open_minimum=True, metavar="F", panel_range=(1.0, 50.0),
        label="Isophote frequency",
        help="stripes per unit of dot(N, direction) in isophotes mode",
        commands="picture", invalidates="picture")
    wireframe: bool = _describe(
        False, kind="bool", label="Wireframe",
        help="draw the edges of the level-L faces on the surface (thin, dim, hidden where the surface "
             "covers them), at the positions drawn",
        commands="picture", invalidates="picture")
    up: str | None = _describe(
        None, kind="choice", choices=UP_AXES, label="Up axis",
        unset="the mesh's up axis (a USD stage's upAxis), else y",
        help="the world's up axis: y or z (Z-up models such as CAD and Blender exports stand upright "
             "with z); the views, the orbit and the preset views (front, right, top) follow it",
        commands="picture", invalidates="picture")

    def __post_init__(self):
        for f in FIELDS:
            object.__setattr__(self, f.name, f.check(getattr(self, f.name)))
        for f in FIELDS:
            if f.at_most:
                value, limit = getattr(self, f.name), getattr(self, f.at_most)
                if value > limit:
                    other = option_field(f.at_most)
                    raise f.error(f"{f.flag} {value} must be <= {other.flag} {limit}")

    @classmethod
    def create(cls, **kw) -> "Options":
        """Options from keyword values (unknown names refused with a SemisharpError)."""
        _known(kw)
        return cls(**kw)

    @classmethod
    def clamped(cls, **kw) -> "Options":
        """As create, but S and W above L are clamped to L (what the viewer does)."""
        return cls().with_(clamp_levels=True, **kw)

    def with_(self, clamp_levels: bool = False, **kw) -> "Options":
        """A copy with the given fields changed; clamp_levels: S and W above L become L."""
        _known(kw)
        values = {f.name: getattr(self, f.name) for f in FIELDS}
        values.update(kw)
        if clamp_levels:
            level = option_field("level").check(values["level"])
            for f in FIELDS:
                value = values[f.name]
                if (f.at_most == "level" and isinstance(value, numbers.Integral)
                        and not isinstance(value, bool) and value > level):
                    values[f.name] = level
        return type(self)(**values)

    def validated(self, clamp_levels: bool = False) -> "Options":
        """The options checked once more (they are checked when made, so this returns an equal
        object; with clamp_levels S and W above L would be clamped)."""
        return self.with_(clamp_levels=clamp_levels)

    def changes(self, other: "Options") -> frozenset:
        """The invalidation kinds (see INVALIDATIONS) of the fields that differ from ``other``.

        Compare resolved options (``resolve_for(mesh)``) so that None and the mesh's own tag value
        count as the same."""
        return frozenset(f.invalidates for f in FIELDS if getattr(self, f.name) != getattr(other, f.name))

    def deepest_change(self, other: "Options") -> str | None:
        """The first of INVALIDATIONS in changes(other) (it implies the rest); None if equal."""
        kinds = self.changes(other)
        return next((k for k in INVALIDATIONS if k in kinds), None)

    def resolve_for(self, mesh) -> "Options":
        """Fill scheme / crease_method / boundary / smooth_triangles / up from the mesh's tags where not given."""
        return self.with_(
            scheme=self.scheme or getattr(mesh, "scheme", None) or "catmark",
            crease_method=self.crease_method or mesh.crease_method or "uniform",
            boundary=self.boundary or mesh.interpolate_boundary or "edge-and-corner",
            smooth_triangles=self.smooth_triangles or mesh.smooth_triangles or "catmark",
            up=self.up or getattr(mesh, "up_axis", None) or "y",
        )


def _known(kw):
    unknown = sorted(set(kw) - set(_BY_NAME))
    if unknown:
        raise SemisharpError(f"unknown option(s): {', '.join(unknown)}")


def option_field(name: str) -> OptionField:
    """The description of the field ``name`` of Options."""
    return _BY_NAME[name]


def fields_for(command: str) -> tuple:
    """The descriptions of the fields ``command`` (view, render, refine) takes, in field order."""
    return tuple(f for f in FIELDS if f.takes(command))


#: One description per field of Options, in field order.
FIELDS = tuple(OptionField(name=f.name, default=f.default, **f.metadata["option"]) for f in fields(Options))
_BY_NAME = {f.name: f for f in FIELDS}
