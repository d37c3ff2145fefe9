"""The blend-weight methods (SPEC §5): one record per method, what it is and what it needs.

A method sets the control blend weights b at level W and says how they reach the limit.  Each
:class:`WeightMethod` names

* its **seeds**: the level-W vertices that start at 1 (``"ev"``: the extraordinary vertices,
  ``"one-ring"``: those and every vertex of their faces; the rules are
  viewer.shading.blend_weights.SEED_RULES), or None with a **constant** b everywhere (then the
  variant and the darts do not change it);
* whether a seed's b is 1 over its own weight in its limit stencil (``own_limit_weight``: the plan
  builder then makes the level-W limit stencils' diagonal);
* how b is subdivided: with the position rules and taken to the limit, or with bilinear rules and
  no limit step (``bilinear``);
* whether b is clamped to [0, 1] after the limit (``clamped``).

Every other module reads these records: the option's choices and help text (viewer.options), the
plan builder (viewer.shading.build) and the seeds (viewer.shading.blend_weights).  A new method is
one entry of :data:`WEIGHT_METHODS` (and a seed rule, where its seeds are new).
"""

from __future__ import annotations

from dataclasses import dataclass

SEEDS = ("ev", "one-ring")


@dataclass(frozen=True)
class WeightMethod:
    """One blend-weight method: its name, its help (the paper's terms: option help and tooltip) and
    what it needs (module docstring)."""

    name: str
    help: str
    seeds: str | None = "ev"
    constant: float | None = None
    own_limit_weight: bool = False
    bilinear: bool = False
    clamped: bool = False

    def __post_init__(self):
        if (self.seeds is None) == (self.constant is None):
            raise ValueError(f"weight method {self.name}: give seeds or a constant, one of them")
        if self.seeds is not None and self.seeds not in SEEDS:
            raise ValueError(f"weight method {self.name}: unknown seeds {self.seeds!r}")
        if self.own_limit_weight and self.seeds is None:
            raise ValueError(f"weight method {self.name}: a constant needs no limit weight")


#: The methods, in the order the option lists them (the first is the default).
WEIGHT_METHODS = (
    WeightMethod("one-ring", "BBK18: 1 at extraordinary vertices and every vertex of their faces",
                 seeds="one-ring"),
    WeightMethod("ev", "AB08: 1 at extraordinary vertices"),
    WeightMethod("ev-bilinear", "as ev, subdivided with bilinear rules", bilinear=True),
    WeightMethod("inverse-limit", "BBK18: 1 over the vertex's own limit-stencil weight at extraordinary "
                 "vertices, clamped to 1", own_limit_weight=True, clamped=True),
    WeightMethod("all", "b = 1: pure N_S", seeds=None, constant=1.0),
    WeightMethod("none", "b = 0: pure N_L", seeds=None, constant=0.0),
)
_BY_NAME = {m.name: m for m in WEIGHT_METHODS}


def weight_method(name: str) -> WeightMethod:
    """The record of the method ``name`` (a KeyError for an unknown one: Options refuses those)."""
    return _BY_NAME[name]
