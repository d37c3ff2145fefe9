"""The picture modes (SPEC §6): one record per mode, what it shows and what its shader branch needs.

Every mode is a branch ``#elif SURFACE_MODE == MODE_<NAME>`` of shaders/surface.frag (the renderer
compiles one program per mode, with the ``MODE_*`` numbers of :func:`shader_defines`).  A
:class:`PictureMode` names

* its help (the paper's terms: the option's help text and the panel's tooltip);
* the uniforms its branch reads besides the matrices and the blend exponent ``p`` (which every
  mode's N_B takes): ``light_direction`` and ``difference_range`` are the draw's, any other is the
  Options field of that name (``isophote_frequency``);
* whether N_L and N_S reach the fragment shader in world space (``world_normals``: the normals
  mode shows them as colours) rather than in view space (compiled as ``WORLD_SPACE_NORMALS``);
* its colour bar (the heat map of viewer.colormap), if it has one: its title and its ends.

The option's choices and help (viewer.options), the renderer (viewer.gpu.render) and the panel's
colour bars and labels (viewer.app.panel) read these records.  A new mode is one entry of
:data:`PICTURE_MODES` and its branch in surface.frag.
"""

from __future__ import annotations

from dataclasses import dataclass

DIFFERENCE_RANGE_DEGREES = 10.0   # the difference mode's full red (the uniform difference_range)
DRAW_UNIFORMS = ("light_direction", "difference_range")   # set from the draw, not from Options


@dataclass(frozen=True)
class ColourBar:
    """A mode's colour bar: its title (``{b}`` is b, or b^p where p is not 1) and its two ends'
    labels (``{range}``: the difference range in degrees)."""

    title: str
    low: str
    high: str

    def text(self, p: float, range_degrees: float = DIFFERENCE_RANGE_DEGREES) -> tuple[str, str, str]:
        """(title, low end, high end) for exponent ``p`` and the difference range."""
        b = "b" if p == 1 else f"b^{p:g}"
        return tuple(part.format(b=b, range=range_degrees) for part in (self.title, self.low, self.high))


@dataclass(frozen=True)
class PictureMode:
    """One picture mode (module docstring)."""

    name: str
    help: str
    uniforms: tuple = ()
    world_normals: bool = False
    colour_bar: ColourBar | None = None

    @property
    def define(self) -> str:
        """The shader's name of the mode: MODE_<NAME>."""
        return "MODE_" + self.name.upper().replace("-", "_")


#: The modes, in the order the option lists them (the first is the default).
PICTURE_MODES = (
    PictureMode("shaded", "a fixed light, Blinn-Phong", uniforms=("light_direction",)),
    PictureMode("isophotes", "stripes of dot(N, a fixed direction)",
                uniforms=("light_direction", "isophote_frequency")),
    PictureMode("weights", "the blend weight b^p, blue 0 to red 1", uniforms=("light_direction",),
                colour_bar=ColourBar("blend weight {b}", "0", "1")),
    PictureMode("normals", "the normal field as colour", world_normals=True),
    PictureMode("difference", "the angle between N_B and N_L as a heat map",
                uniforms=("light_direction", "difference_range"),
                colour_bar=ColourBar("angle N_B to N_L", "0", "{range:g} deg")),
)
_BY_NAME = {m.name: m for m in PICTURE_MODES}


def picture_mode(name: str) -> PictureMode:
    """The record of the mode ``name`` (a KeyError for an unknown one: Options refuses those)."""
    return _BY_NAME[name]


def shader_defines() -> dict:
    """MODE_<NAME> = its index, for every mode (the numbers surface.frag's branches compare)."""
    return {m.define: i for i, m in enumerate(PICTURE_MODES)}
