"""viewer/options.py: the options object, its description of every field, validation, invalidation."""

from __future__ import annotations

import dataclasses
import re
import types

import numpy as np
import pytest

from viewer import options as opt
from viewer.errors import SemisharpError
from viewer.options import FIELDS, INVALIDATIONS, OptionField, Options, fields_for, option_field

# What a change of each field must rebuild (the viewer relies on this).
EXPECTED_INVALIDATES = {
    "scheme": "refinement", "level": "refinement", "crease_method": "refinement", "boundary": "refinement",
    "smooth_triangles": "refinement",
    "shading_level": "plan", "weights_level": "plan", "weights": "plan", "variant": "plan", "darts": "plan",
    "normal_weights": "plan", "renormalize": "plan", "averaging": "evaluation",
    "mode": "picture", "normals": "picture", "p": "picture", "isophote_frequency": "picture",
    "positions": "picture", "wireframe": "picture", "up": "picture",
}
PICTURE_ONLY = {"mode", "normals", "isophote_frequency", "wireframe", "up"}      # view and render, not refine
MODULE_TUPLES = {
    "scheme": opt.SCHEMES, "crease_method": opt.CREASE_METHODS, "boundary": opt.BOUNDARY_MODES, "smooth_triangles": opt.SMOOTH_TRIANGLES,
    "weights": opt.WEIGHT_METHODS, "variant": opt.VARIANTS, "darts": opt.DART_MODES, "averaging": opt.AVERAGING,
    "normal_weights": opt.NORMAL_WEIGHTS, "renormalize": opt.RENORMALIZE,
    "positions": opt.POSITIONS, "mode": opt.MODES, "normals": opt.NORMAL_FIELDS, "up": opt.UP_AXES,
}


def other_value(f: OptionField, base: Options):
    """A valid value of f different from base's."""
    current = getattr(base, f.name)
    if f.kind == "choice":
        return next(c for c in f.choices if c != current)
    if f.kind == "int":
        return current - 1 if current > max(f.minimum, 0) else current + 1
    if f.kind == "bool":
        return not current
    return current * 2


# ---------------------------------------------------------------------------------------------
# the description

def test_one_description_per_field_in_field_order():
    names = [f.name for f in dataclasses.fields(Options)]
    assert [f.name for f in FIELDS] == names
    defaults = Options()
    for f, field in zip(FIELDS, dataclasses.fields(Options)):
        assert f.default == field.default == getattr(defaults, f.name)
        assert option_field(f.name) is f


@pytest.mark.parametrize("f", FIELDS, ids=lambda f: f.name)
def test_each_description_is_complete(f):
    assert f.flag == "--" + f.name.replace("_", "-")
    assert 0 < len(f.label) <= 20 and f.label[0].isupper()
    assert len(f.help) >= 30 and not f.help.endswith((".", ";"))
    assert f.kind in opt.KINDS and f.commands in opt.COMMANDS and f.invalidates in INVALIDATIONS
    assert f.invalidates == EXPECTED_INVALIDATES[f.name]
    assert f.commands == ("picture" if f.name in PICTURE_ONLY else "shared")
    if f.kind == "choice":
        assert f.choices == MODULE_TUPLES[f.name]
        for choice in f.choices:     # the help (the panel's tooltip) explains every value
            assert re.search(rf"(^|[\s(]){re.escape(choice)}[\s:)]", f.help), choice
        assert f.default in f.choices or (f.default is None and f.unset)
    else:
        assert f.check(f.default) == f.default
        if f.panel_range:
            lo, hi = f.panel_range
            assert f.check(lo) == lo and f.check(hi) == hi and lo < f.default < hi
    if f.at_most:
        assert option_field(f.at_most).kind == "int"
    for command, value in f.command_defaults:
        assert f.takes(command) and f.check(value) == value
    assert f.cli_help().endswith(f"(default: {f.default_text()})")


def test_the_paper_terms_of_some_help_texts():
    variant = option_field("variant").help
    assert variant.startswith("B: sharp vertices start with blend weight 0 and are no seeds")
    assert "A: they are weighted by valence like any vertex" in variant
    assert "N_B = normalize((1 - b^p) N_L + b^p N_S)" in option_field("p").help
    assert "N_S" in option_field("shading_level").help
    assert "N_L" in option_field("normals").help and "N_B" in option_field("normals").help


def test_commands_of_each_field():
    assert [f.name for f in fields_for("render")] == [f.name for f in FIELDS]
    assert fields_for("view") == fields_for("render")
    assert {f.name for f in fields_for("refine")} == set(EXPECTED_INVALIDATES) - PICTURE_ONLY
    assert fields_for("convert") == ()


def test_command_dependent_defaults_and_texts():
    positions, level = option_field("positions"), option_field("level")
    assert positions.default_for("refine") == "level" and positions.default_for("render") == "limit"
    assert positions.default_for() == Options().positions == "limit"
    assert level.default_text("refine") == "required" and level.cli_help("refine").endswith("(required)")
    assert level.cli_help("view").endswith("(default: 3)")
    assert option_field("crease_method").default_text() == "the mesh's 't creasemethod' tag, else uniform"
    assert option_field("p").default_text() == "1" and option_field("isophote_frequency").default_text() == "10"
    assert level.values_text() == f"an integer from {opt.MIN_LEVEL} to {opt.MAX_LEVEL}"
    assert option_field("shading_level").values_text() == f"an integer from 0 to {opt.MAX_LEVEL}, at most --level"
    assert option_field("p").values_text() == "a finite number > 0"
    assert option_field("variant").values_text() == "one of A, B"
    assert option_field("variant").cli_metavar() == "{A,B}" and level.cli_metavar() == "N"


def test_a_bad_description_is_refused():
    good = dict(name="x", kind="int", default=1, label="X", help="some help", commands="shared",
                invalidates="plan", minimum=0, maximum=2)
    OptionField(**good)
    for change in (dict(kind="string"), dict(commands="all"), dict(invalidates="everything"), dict(label=""),
                   dict(minimum=None), dict(kind="choice"), dict(choices=("a",))):
        with pytest.raises(ValueError, match="option x: bad description"):
            OptionField(**dict(good, **change))


def test_bool_fields():
    f = OptionField(name="cage_shown", kind="bool", default=False, label="Cage", help="draw the control cage",
                    commands="picture", invalidates="picture")
    assert f.check(True) is True and f.check(False) is False
    for bad in (1, "yes", None):
        with pytest.raises(SemisharpError, match=r"^option cage_shown \(--cage-shown\): invalid value"):
            f.check(bad)
    assert f.values_text() == "on or off" and f.default_text() == "off"


def test_float_ranges():
    f = OptionField(name="gain", kind="float", default=0.5, label="Gain", help="how much", commands="shared",
                    invalidates="picture", minimum=0.0, maximum=1.0)
    assert f.check(0) == 0.0 and f.check(1) == 1.0 and isinstance(f.check(1), float)
    assert f.values_text() == "a finite number >= 0 and <= 1"
    for bad in (-0.01, 1.01, float("inf"), True, "0.5"):
        with pytest.raises(SemisharpError, match=r"^option gain \(--gain\): "):
            f.check(bad)


# ---------------------------------------------------------------------------------------------
# validation at construction

@pytest.mark.parametrize("kw,message", [
    (dict(level=0), "option level (--level): 0 is not an integer from 1 to 8"),
    (dict(level=9), "option level (--level): 9 is not an integer from 1 to 8"),
    (dict(level=2.0), "option level (--level): 2.0 is not an integer from 1 to 8"),
    (dict(level=True), "option level (--level): True is not an integer from 1 to 8"),
    (dict(level="3"), "option level (--level): '3' is not an integer from 1 to 8"),
    (dict(shading_level=-1), "option shading_level (--shading-level): -1 is not an integer from 0 to 8, at most --level"),
    (dict(level=3, shading_level=4), "option shading_level (--shading-level): --shading-level 4 must be <= --level 3"),
    (dict(level=2, weights_level=3), "option weights_level (--weights-level): --weights-level 3 must be <= --level 2"),
    (dict(variant="C"), "option variant (--variant): invalid value 'C'; allowed: A, B"),
    (dict(variant="b"), "option variant (--variant): invalid value 'b'; allowed: A, B"),
    (dict(weights=None), "option weights (--weights): invalid value None; allowed: one-ring, ev, ev-bilinear, "
                         "inverse-limit, all, none"),
    (dict(crease_method="normal"), "option crease_method (--crease-method): invalid value 'normal'; allowed: "
                                   "uniform, chaikin"),
    (dict(mode="x-ray"), "option mode (--mode): invalid value 'x-ray'; allowed: shaded, isophotes, weights, "
                         "normals, difference"),
    (dict(p=0), "option p (--p): 0 is not a finite number > 0"),
    (dict(p=float("nan")), "option p (--p): nan is not a finite number > 0"),
    (dict(p=-1.5), "option p (--p): -1.5 is not a finite number > 0"),
    (dict(isophote_frequency=float("inf")), "option isophote_frequency (--isophote-frequency): inf is not a "
                                            "finite number > 0"),
    (dict(isophote_frequency="10"), "option isophote_frequency (--isophote-frequency): '10' is not a finite "
                                    "number > 0"),
])
def test_construction_refuses_bad_values_naming_the_option(kw, message):
    with pytest.raises(SemisharpError) as err:
        Options(**kw)
    assert str(err.value) == message
    with pytest.raises(SemisharpError):
        Options.create(**kw)
    with pytest.raises(SemisharpError):
        Options().with_(**kw)


@pytest.mark.parametrize("f", FIELDS, ids=lambda f: f.name)
def test_every_field_is_checked_at_construction(f):
    bad = {"choice": "no-such-value", "int": -7, "float": -7.0, "bool": "yes"}[f.kind]
    with pytest.raises(SemisharpError, match=rf"^option {f.name} \({f.flag}\): "):
        Options(**{f.name: bad})


def test_values_are_stored_in_their_canonical_types():
    o = Options(level=np.int64(4), shading_level=np.int32(2), p=2, isophote_frequency=np.float32(8.5),
                variant=np.str_("A"))
    assert type(o.level) is int and type(o.shading_level) is int and o.level == 4
    assert type(o.p) is float and o.p == 2.0 and type(o.isophote_frequency) is float
    assert type(o.variant) is str and o == Options(level=4, shading_level=2, p=2.0, isophote_frequency=8.5,
                                                   variant="A")
    assert hash(o) == hash(Options(level=4, shading_level=2, p=2.0, isophote_frequency=8.5, variant="A"))


def test_options_are_frozen_and_unknown_names_refused():
    o = Options()
    with pytest.raises(dataclasses.FrozenInstanceError):
        o.level = 4
    with pytest.raises(SemisharpError, match=r"^unknown option\(s\): colour, lvl$"):
        Options.create(lvl=2, colour="red")
    with pytest.raises(SemisharpError, match="unknown option"):
        o.with_(lvl=2)


def test_the_old_entry_points_still_work():
    o = Options.create(level=4, weights="ev", darts="sharp")
    assert o.validated() == o and o.validated(clamp_levels=True) == o
    assert o.with_(variant="A") == Options(level=4, weights="ev", darts="sharp", variant="A")
    mesh = types.SimpleNamespace(crease_method="chaikin", interpolate_boundary=None, smooth_triangles="smooth")
    r = o.resolve_for(mesh)
    assert (r.crease_method, r.boundary, r.smooth_triangles) == ("chaikin", "edge-and-corner", "smooth")
    given = Options(crease_method="uniform", boundary="none").resolve_for(mesh)
    assert (given.crease_method, given.boundary) == ("uniform", "none")


# ---------------------------------------------------------------------------------------------
# clamping S and W to L (the viewer)

def test_clamped_lowers_shading_and_weights_levels_to_the_level():
    o = Options.clamped(level=2, shading_level=5, weights_level=3)
    assert (o.level, o.shading_level, o.weights_level) == (2, 2, 2)
    assert Options.clamped(level=2, shading_level=1) == Options(level=2, shading_level=1)   # within L: kept
    deep = Options(level=4, shading_level=4, weights_level=3)
    lower = deep.with_(level=1, clamp_levels=True)
    assert (lower.level, lower.shading_level, lower.weights_level) == (1, 1, 1)
    with pytest.raises(SemisharpError, match="--shading-level 4 must be <= --level 1"):
        deep.with_(level=1)                                          # the command line's refusal


def test_clamping_does_not_hide_other_errors():
    with pytest.raises(SemisharpError, match=r"^option level \(--level\): 0 is not"):
        Options.clamped(level=0, shading_level=0)
    with pytest.raises(SemisharpError, match=r"^option shading_level \(--shading-level\): -1 is not"):
        Options.clamped(shading_level=-1)
    with pytest.raises(SemisharpError, match=r"^option variant"):
        Options.clamped(level=1, shading_level=3, variant="C")
    with pytest.raises(SemisharpError, match=r"^option weights_level \(--weights-level\): 'x' is not"):
        Options.clamped(weights_level="x")


# ---------------------------------------------------------------------------------------------
# what a change invalidates

@pytest.mark.parametrize("f", FIELDS, ids=lambda f: f.name)
def test_a_change_of_one_field_invalidates_its_kind(f):
    base = Options(level=3, shading_level=2, weights_level=2)
    changed = base.with_(**{f.name: other_value(f, base)})
    assert changed != base
    assert changed.changes(base) == base.changes(changed) == {EXPECTED_INVALIDATES[f.name]}
    assert changed.deepest_change(base) == EXPECTED_INVALIDATES[f.name]


def test_changes_of_several_fields():
    base = Options()
    assert base.changes(Options()) == frozenset() and base.deepest_change(Options()) is None
    picture_and_evaluation = base.with_(mode="isophotes", p=3.0, averaging="spherical")
    assert picture_and_evaluation.changes(base) == {"picture", "evaluation"}
    assert picture_and_evaluation.deepest_change(base) == "evaluation"
    everything = base.with_(level=4, variant="A", averaging="spherical", normals="limit")
    assert everything.changes(base) == set(INVALIDATIONS)
    assert everything.deepest_change(base) == "refinement"


def test_invalidation_kinds_are_ordered_from_the_deepest():
    assert INVALIDATIONS == ("refinement", "plan", "evaluation", "picture")
    assert {f.invalidates for f in FIELDS} == set(INVALIDATIONS)


def test_resolved_options_compare_equal_to_the_mesh_tags():
    mesh = types.SimpleNamespace(crease_method="chaikin", interpolate_boundary="edge-only", smooth_triangles=None)
    unset = Options().resolve_for(mesh)
    explicit = Options(crease_method="chaikin", boundary="edge-only").resolve_for(mesh)
    assert unset.changes(explicit) == frozenset()
    assert Options().changes(Options(crease_method="chaikin")) == {"refinement"}
