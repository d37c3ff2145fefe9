"""The ``semisharp`` command line (SPEC §7): argument parsing only; every command calls the layers below.

    semisharp view [MESH] [--size WxH] [--frames N [--screenshot OUT.png]] [--cage]
                                                   interactive viewer (no MESH: the bundled model)
    semisharp render MESH -o OUT.png [options]     headless image
    semisharp refine MESH --level N -o OUT.obj [--limit OUT.txt] [--normals ...] [--backend cpu|gpu]
    semisharp convert MESH -o OUT.obj|OUT.usda|OUT.usdc   rewrite with `t` tags, or as a UsdGeomMesh
    semisharp figures -o DIR [--only N] [--size WxH]   the paper's Figures 1-5
    semisharp metrics MESH [options] [--json FILE] measures of the normal fields (roughness, angles)
    semisharp bench [--json FILE] [--quick] [--against-opensubdiv]   performance table

MESH is an OBJ file (with `t` tags or fs/as lines) or a USD file (.usd, .usda, .usdc, .usdz; needs
usd-core, ``pip install semisharp[usd]``); the file options ``--prim PATH`` and ``--time T`` pick a
USD stage's mesh and the time it is read at.

The flags of the options, their help and their defaults are generated from the description of
the fields of :class:`viewer.options.Options` (``viewer.options.FIELDS``); the given flags become
one validated ``Options``.  Every user error
(SemisharpError, an OSError on input or output, a bad argument) is one line ``semisharp: ...`` on
stderr and exit status 2, without a traceback; output files are written to a temporary file and
renamed, so a failing command leaves no output behind.  An unexpected exception is reported as one
``semisharp: internal error`` line with exit status 1 (set SEMISHARP_DEBUG=1 for the traceback).
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import sys
import textwrap
import traceback

from . import __version__
from . import options as opt
from .errors import SemisharpError
from .memory import keep_heap

_EPILOG = """examples:
  semisharp view
  semisharp render model.obj -o model.png --mode isophotes --view 30,20
  semisharp refine model.obj --level 2 -o refined.obj --limit limit.txt
  semisharp convert paper_model.obj -o tagged.obj
  semisharp convert asset.usd --prim /World/Body -o body.obj
  semisharp figures -o figures/
  semisharp metrics model.obj --variant A --json metrics.json
  semisharp bench --json bench.json
"""


class _UsageError(Exception):
    """A bad command line (argparse's complaint), reported like any other user error."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):   # argparse prints usage + message over two lines; we want one
        command = self.prog.partition(" ")[2]
        raise _UsageError(f"{command + ': ' if command else ''}{message} (see '{self.prog} --help')")


class _Formatter(argparse.RawDescriptionHelpFormatter):
    """Help lines are not broken at hyphens, so values like ev-bilinear stay whole."""

    def _split_lines(self, text, width):
        return textwrap.wrap(" ".join(text.split()), width, break_on_hyphens=False)


# --------------------------------------------------------------------------------------------
# parser

_GROUPS = {"shared": "subdivision and shading options (shared by view, render, refine and metrics)",
           "picture": "picture options (view and render)"}


def _with_default(text: str, default: str) -> str:
    """A help text in the style of the generated ones: the default last."""
    return f"{text} (default: {default})"


def _add_options(p: argparse.ArgumentParser, command: str, fields=None) -> dict:
    """The flags of every Options field ``command`` takes (or of ``fields``), generated from its
    description (viewer.options.FIELDS), in one argument group per ``commands`` value; returns the
    groups."""
    groups = {}
    for f in (opt.fields_for(command) if fields is None else fields):
        if f.commands not in groups:
            groups[f.commands] = p.add_argument_group(_GROUPS[f.commands])
        kw = dict(dest=f.name, default=None, help=f.cli_help(command))
        if f.kind == "bool":
            kw["action"] = argparse.BooleanOptionalAction
        else:
            # no argparse choices: Options checks the value and names the allowed ones
            kw.update(metavar=f.cli_metavar(), type={"int": int, "float": float}.get(f.kind, str))
        if command in f.required_for:
            kw["required"] = True
        groups[f.commands].add_argument(f.flag, **kw)
    return groups


def _add_file_options(p: argparse.ArgumentParser) -> None:
    """--prim and --time: which mesh of a USD file is read, and when (file options, not Options)."""
    g = p.add_argument_group("file options (USD)")
    g.add_argument("--prim", metavar="PATH", action="append",
                   help=_with_default("narrows a USD scene to the meshes at or below this absolute prim path, "
                                      "such as /World/Body; repeatable (convert to OBJ: one mesh)",
                                      "view, render, refine, metrics and convert to USD take every drawn mesh "
                                      "of the scene; convert to OBJ the first subdividable one, naming the others"))
    g.add_argument("--time", type=_finite_float, metavar="T",
                   help=_with_default("the time code at which a USD file's points and transforms are read, "
                                      "a finite number", "the stage's default time"))


def _add_unit_option(p: argparse.ArgumentParser) -> None:
    """--meters-per-unit: the length of an OBJ input's unit, which OBJ does not say."""
    from .units import OBJ_METERS_PER_UNIT
    p.add_argument("--meters-per-unit", type=_positive_float, metavar="M",
                   help=f"the length of one unit of an OBJ input in metres, which the file does not say, "
                        f"authored as the USD outputs' metersPerUnit and used to convert the glTF outputs to "
                        f"metres; a USD input says its own (default: {OBJ_METERS_PER_UNIT:g}, centimetres)")


def _positive_float(text: str) -> float:
    value = _finite_float(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def obj_unit(args):
    """The --meters-per-unit given (None: the default), refused for a USD input, which says its own."""
    unit = getattr(args, "meters_per_unit", None)
    if unit is not None:
        from .mesh.io import is_usd
        if is_usd(args.mesh):
            raise SemisharpError("--meters-per-unit is the unit of an OBJ input; a USD stage says its own "
                                 "(metersPerUnit)", str(args.mesh))
    return unit


def _finite_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"expected a finite number (got {text!r})")
    return value


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer (got {text!r})")
    return value


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="semisharp", description="Semi-sharp subdivision shading: Catmull-Clark "
                     "subdivision with semi-sharp creases, subdivided and blended normals.",
                     epilog=_EPILOG, formatter_class=_Formatter, allow_abbrev=False)
    parser.add_argument("--version", action="version", version=f"semisharp {__version__}",
                        help="print the version and exit")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True, parser_class=_Parser)

    def command(name, help, example):
        return sub.add_parser(name, help=help, description=help, epilog=f"example:\n  {example}",
                              formatter_class=_Formatter, allow_abbrev=False)

    p = command("view", "the interactive viewer: a window with the surface and a panel for every option",
                "semisharp view model.obj --level 4")
    p.add_argument("mesh", nargs="?", metavar="MESH",
                   help="OBJ or USD file to open (default: the bundled cube with two sharp edges)")
    _add_options(p, "view")
    _add_file_options(p)
    g = p.add_argument_group("window options")
    g.add_argument("--size", default="1280x800", metavar="WxH",
                   help=_with_default("window size in pixels, two integers 1-16384", "1280x800"))
    g.add_argument("--frames", type=_positive_int, metavar="N",
                   help=_with_default("draw N frames, then exit; a positive integer", "run until the window is closed"))
    g.add_argument("--screenshot", metavar="OUT.png",
                   help=_with_default("save the window's picture of the last frame to OUT.png (needs --frames)",
                                      "not saved"))
    g.add_argument("--cage", action="store_true",
                   help=_with_default("start with the control cage shown, sharp edges coloured by sharpness", "off"))
    p.set_defaults(handler=_cmd_view)

    p = command("render", "render an image headlessly (EGL), with the viewer's pipeline",
                "semisharp render model.obj -o model.png --size 800x600 --mode isophotes --cage")
    p.add_argument("mesh", metavar="MESH", help="OBJ or USD file to render")
    p.add_argument("-o", "--output", required=True, metavar="OUT.png", help="PNG file to write (required)")
    g = _add_options(p, "render")["picture"]
    _add_file_options(p)
    g.add_argument("--size", default="640x480", metavar="WxH",
                   help="image size in pixels, two integers 1-16384 (default: 640x480)")
    g.add_argument("--view", default="30,20", metavar="AZIMUTH,ELEVATION",
                   help="camera direction in degrees, azimuth any finite number, elevation -90 to 90 "
                        "(negative values work: --view -45,10); the camera frames the whole mesh "
                        "(default: 30,20)")
    g.add_argument("--cage", action="store_true",
                   help="draw the control cage, sharp edges coloured by sharpness (default: off)")
    p.set_defaults(handler=_cmd_render)

    p = command("refine", "write the level-N mesh with its normals as OBJ, glTF or USD (a bake of the shading "
                "that other programs draw), and its limit positions and normals",
                "semisharp refine model.obj --level 2 --positions limit --normals blended -o model.glb")
    p.add_argument("mesh", metavar="MESH", help="OBJ or USD file to refine")
    p.add_argument("-o", "--output", required=True, metavar="OUT",
                   help="file to write, its format from its suffix: .obj (v and f lines; with --normals a vn per "
                        "face corner, f v//vn), .glb or .gltf (glTF 2.0: the faces split into triangles as the "
                        "renderer splits them, POSITION and NORMAL per vertex and normal pair, the blend weight as "
                        "_BLEND_WEIGHT, Y up, metres; an OBJ counts as Y up, its unit --meters-per-unit), .usda, .usdc or .usd "
                        "(a UsdGeomMesh with subdivisionScheme none, faceVarying normals, "
                        "primvars:semisharp:blendWeight, the source's upAxis and metersPerUnit); hole faces left "
                        "out. A bake for other programs to draw as the viewer does: --positions limit (the "
                        "positions the viewer draws, on the limit surface) with --normals blended (required)")
    p.add_argument("--limit", metavar="OUT.txt",
                   help="also write one line 'x y z nx ny nz k r' per vertex of OUT.obj: limit position, "
                        "unit limit normal (0 0 0 for a vertex in no face), number of sectors (0 unless "
                        "sharp), limit rule (0 smooth, 1 dart, 2 crease, 3 corner) (default: not written)")
    p.add_argument("--normals", metavar="{" + ",".join(opt.NORMAL_FIELDS) + "}",
                   help="also write a vn per face corner (f v//vn) from this normal field: limit, "
                        "subdivided or blended (default: no normals)")
    p.add_argument("--backend", default="cpu", choices=("cpu", "gpu"),
                   help="compute on the CPU (numpy) or with the GPU pipeline, whose buffers (positions, "
                        "limits, N_L, N_S, blend weights) are read back; the per-corner blend of --normals "
                        "blended is then formed from them as the fragment shader does (default: cpu)")
    _add_options(p, "refine")
    _add_file_options(p)
    _add_unit_option(p)
    p.set_defaults(handler=_cmd_refine)

    p = command("convert", "rewrite a mesh with OpenSubdiv 't' tags (e.g. from the fs/as format), or convert "
                "between OBJ and USD", "semisharp convert paper_model.obj -o tagged.obj")
    p.add_argument("mesh", metavar="MESH",
                   help="OBJ file (with its NAME.sharp file, if any) or USD file to read")
    p.add_argument("-o", "--output", required=True, metavar="OUT",
                   help="file to write, its format from its suffix: .usda or .usdc (.usd: crate) one UsdGeomMesh "
                        "with its creases, corners and holes; anything else OBJ with t tags (required)")
    _add_file_options(p)
    _add_unit_option(p)
    p.set_defaults(handler=_cmd_convert)

    p = command("figures", "render the paper's Figures 1-5 (figure1.png ... figure5.png), each a composed, "
                "labelled panel, through the render pipeline", "semisharp figures -o figures/ --only 4 --size 480x360")
    p.add_argument("-o", "--output", required=True, metavar="DIR",
                   help="directory for the PNG files, made if missing (required)")
    p.add_argument("--only", type=_figure_number, metavar="N",
                   help=_with_default("write only figure N, an integer 1-5", "all five"))
    p.add_argument("--size", default="400x300", metavar="WxH",
                   help=_with_default("size of each rendered panel in pixels, two integers 1-16384", "400x300"))
    p.set_defaults(handler=_cmd_figures)

    p = command("metrics", "measure the normal fields N_L, N_S and N_B at level L near extraordinary points, "
                "sharp edges and darts: roughness (RMS second difference along the mesh lines, smaller is "
                "smoother) and the angle between N_B and N_L; one line per measure",
                "semisharp metrics model.obj --level 4 --weights-level 3 --variant A --json metrics.json")
    p.add_argument("mesh", metavar="MESH", help="OBJ or USD file to measure")
    p.add_argument("--json", metavar="FILE", help=_with_default("also write the results as JSON to FILE", "not written"))
    # the shared options but --positions: the normal fields are measured at the level-L vertices
    _add_options(p, "metrics", fields=tuple(f for f in opt.FIELDS if f.commands == "shared" and f.name != "positions"))
    _add_file_options(p)
    p.set_defaults(handler=_cmd_metrics)

    p = command("bench", "print the performance table", "semisharp bench --json bench.json")
    p.add_argument("--json", metavar="FILE", help=_with_default("also write the results as JSON to FILE", "not written"))
    p.add_argument("--quick", action="store_true",
                   help=_with_default("fewer cases and repeats (what the test suite runs)", "off"))
    p.add_argument("--against-opensubdiv", action="store_true",
                   help=_with_default("also time OpenSubdiv on the same models, where it is installed", "off"))
    p.add_argument("--window", action="store_true",
                   help=_with_default("time the viewer window instead: edits to the screen and frames while "
                                      "the camera moves, quiet and with one core loaded (needs a display)", "off"))
    p.set_defaults(handler=_cmd_bench)
    return parser


# --------------------------------------------------------------------------------------------
# argument values

def options_from_args(args) -> opt.Options:
    """The validated Options of the parsed arguments: the options given, else the defaults of the
    command (``--positions`` is ``level`` for refine)."""
    command = getattr(args, "command", None)
    kw = {}
    for f in opt.FIELDS:
        value = getattr(args, f.name, None)
        if value is None and f.default_for(command) != f.default:
            value = f.default_for(command)
        if value is not None:
            kw[f.name] = value
    return opt.Options.create(**kw)


def _figure_number(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = 0
    if not 1 <= value <= 5:
        raise argparse.ArgumentTypeError(f"expected a figure number 1-5 (got {text!r})")
    return value


def parse_size(text: str) -> tuple[int, int]:
    """'WxH' -> (W, H), each 1-16384."""
    parts = text.lower().split("x")
    try:
        if len(parts) != 2:
            raise ValueError
        w, h = (int(v) for v in parts)
        if not (1 <= w <= 16384 and 1 <= h <= 16384):
            raise ValueError
    except ValueError:
        raise SemisharpError(f"--size: expected WxH with integers 1-16384, e.g. 640x480 (got {text!r})") from None
    return w, h


def parse_view(text: str) -> tuple[float, float]:
    """'AZIMUTH,ELEVATION' in degrees -> (azimuth, elevation); elevation in [-90, 90]."""
    parts = text.split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        az, el = (float(v) for v in parts)
        if not (math.isfinite(az) and math.isfinite(el) and -90 <= el <= 90):
            raise ValueError
    except ValueError:
        raise SemisharpError("--view: expected AZIMUTH,ELEVATION in degrees, elevation from -90 to 90, "
                             f"e.g. 30,20 (got {text!r})") from None
    return az, el


@contextlib.contextmanager
def _layer_of(command: str):
    """Around a command's plain ``from .x import y`` of the layer that does its work (imported
    there, not at the top, so that ``--help`` stays fast): a layer that is not in this build, or a
    third-party module it needs that is not installed, becomes one clean line."""
    try:
        yield
    except ImportError as err:
        missing = err.name or ""
        ours = missing == "viewer" or missing.startswith("viewer.")
        if isinstance(err, ModuleNotFoundError):
            if ours:
                raise SemisharpError(f"{command} is not available in this build") from None
            raise SemisharpError(f"{command} needs the Python module {missing!r}, which is not installed "
                                 "(install semisharp with its dependencies: pip install -e .)") from None
        # a name the layer does not have, when this module's own import asked for it (not an import
        # inside the layer that failed: that is a bug, reported as one)
        if all(frame.f_code.co_filename == __file__ for frame, _ in traceback.walk_tb(err.__traceback__)):
            raise SemisharpError(f"{command} is not available in this build") from None
        raise


# --------------------------------------------------------------------------------------------
# commands

def one_prim(args):
    """The one --prim given (None where none is): the commands that read one mesh refuse several."""
    prims = getattr(args, "prim", None)
    if not prims:
        return None
    if len(prims) > 1:
        raise SemisharpError(f"--prim is given {len(prims)} times, but {args.command} reads one mesh of a USD "
                             "file; render, refine and metrics take several", str(args.mesh))
    return prims[0]


def read_mesh_of(args, path=None):
    """The mesh named by the command line: MESH (or ``path``) with its file options --prim and --time."""
    from .mesh.io import read_mesh
    return read_mesh(args.mesh if path is None else path, prim=one_prim(args), time=args.time,
                     scheme=getattr(args, "scheme", None))


def read_scene_of(args):
    """MESH as a scene where it is a USD file (viewer.mesh.scene, narrowed by --prim), else None."""
    from .mesh.io import is_usd
    if not is_usd(args.mesh):
        if args.prim or args.time is not None:
            read_mesh_of(args)          # the refusal of --prim / --time for an OBJ file
        return None
    from .mesh.scene import read_scene
    return read_scene(args.mesh, prims=args.prim, time=args.time, scheme=getattr(args, "scheme", None))


def file_options(args) -> dict:
    """The file options given (--prim, --time) as keywords: {} for a plain file."""
    out = {name: getattr(args, name) for name in ("prim", "time") if getattr(args, name, None) is not None}
    if "prim" in out:
        out["prim"] = one_prim(args)
    return out


def check_suffix(path, allowed: tuple, what: str) -> None:
    """Refuse an output whose suffix the command cannot write (before any work): one line naming it."""
    if os.path.isdir(str(path)):
        return                      # the writer says it is a directory
    suffix = os.path.splitext(str(path))[1].lower()
    if suffix not in allowed:
        shown = f"'{suffix}'" if suffix else "no suffix"
        raise SemisharpError(f"cannot write {shown}: {what} writes {', '.join(allowed)}", str(path))


def _cmd_convert(args) -> int:
    from .mesh.io import write_mesh
    from .mesh.usd import WRITE_SUFFIXES
    if os.path.splitext(str(args.output))[1].lower() == ".usdz":
        raise SemisharpError("cannot write a .usdz package: write .usda or .usdc (and package it with usdzip)",
                             str(args.output))
    check_suffix(args.output, (".obj",) + tuple(WRITE_SUFFIXES), "convert")
    unit = obj_unit(args)
    from .mesh.io import is_usd
    if is_usd(args.mesh) and os.path.splitext(str(args.output))[1].lower() in WRITE_SUFFIXES:
        # USD to USD: the scene whole, as authored (its meshes checked first: a bad one is named)
        from .atomic import atomic_output
        from .mesh.usd import write_flattened
        read_scene_of(args)
        with atomic_output(args.output) as tmp:
            write_flattened(args.mesh, tmp, args.output, prims=args.prim)
        return 0
    mesh = read_mesh_of(args)
    if unit is not None:
        from dataclasses import replace
        mesh = replace(mesh, meters_per_unit=unit)
    write_mesh(mesh, args.output)
    return 0


def _cmd_refine(args) -> int:
    import contextlib
    from pathlib import Path
    from .atomic import atomic_output
    from .bake import bake, check_output, mesh_name, source_units, write_output
    options = options_from_args(args)
    # before any work: the format of -o by its suffix (and its writer's module), the two paths
    fmt = check_output(args.output)
    unit = obj_unit(args)
    if args.limit and Path(args.limit).resolve() == Path(args.output).resolve():
        raise SemisharpError("the same file is named for two outputs", args.output)
    with _layer_of("refine"):
        from .api import refine
    with contextlib.ExitStack() as stack:
        # temporary files beside the outputs, made before the work (a bad path fails first) and
        # renamed into place only when everything is written: an error leaves no output at all
        tmp = stack.enter_context(atomic_output(args.output))
        tmp_limit = stack.enter_context(atomic_output(args.limit)) if args.limit else None
        scene = read_scene_of(args)
        info = {"level": options.level, "positions": options.positions, "normals": args.normals,
                "p": options.p, "source": str(args.mesh)}
        header = (f"semisharp {__version__} refine: level {options.level}, {options.positions} positions"
                  + (f", {options.normals} normals" if args.normals else "") + f", from {args.mesh}")
        if scene is not None:
            from .scenes import bake_scene, refine_scene
            if tmp_limit is not None and len(scene.meshes) > 1:
                raise SemisharpError(f"--limit writes one mesh's limit, and the scene has {len(scene.meshes)} "
                                     "meshes: choose one with --prim", args.mesh)
            refined = refine_scene(scene, options, normals=args.normals, backend=args.backend)
            write_output(fmt, bake_scene(scene, refined, options.positions, info), tmp, args.output, header)
            result = refined[0][1]
        else:
            mesh = read_mesh_of(args)
            result = refine(mesh, options, normals=args.normals, backend=args.backend)
            up, meters_per_unit = source_units(args.mesh, unit)
            baked = bake(result, up, meters_per_unit, options.positions, mesh_name(mesh, args.mesh), info)
            write_output(fmt, [baked], tmp, args.output, header)
        if tmp_limit is not None:
            text = format_limit(result.limit_positions, result.limit_normals, result.vertex_sectors, result.rules)
            try:
                with open(tmp_limit, "w", encoding="utf-8", newline="\n") as f:
                    f.write(text)
            except OSError as err:
                raise SemisharpError(f"cannot write: {err.strerror}", args.limit) from None
    return 0


def format_limit(positions, normals, sectors, rules) -> str:
    """One line 'x y z nx ny nz k r' per vertex (repr floats, int k and r)."""
    import numpy as np
    p = np.asarray(positions, dtype=np.float64).tolist()
    n = np.asarray(normals, dtype=np.float64).tolist()
    k = np.asarray(sectors).astype(np.int64).tolist()
    r = np.asarray(rules).astype(np.int64).tolist()
    if not len(p) == len(n) == len(k) == len(r):
        raise ValueError("limit arrays differ in length")
    return "".join(f"{a[0]!r} {a[1]!r} {a[2]!r} {b[0]!r} {b[1]!r} {b[2]!r} {c} {d}\n"
                   for a, b, c, d in zip(p, n, k, r))


def _cmd_view(args) -> int:
    from .resources import default_model_path
    options = options_from_args(args)
    size = parse_size(args.size)
    if args.screenshot is not None and args.frames is None:
        raise SemisharpError("--screenshot needs --frames N: the picture saved is the last frame's")
    if args.screenshot is not None:
        check_suffix(args.screenshot, (".png",), "the screenshot")
    path = args.mesh or str(default_model_path())
    with _layer_of("view"):
        from .app.window import run_viewer
    # a USD file is a scene; its --prim (repeatable) / --time are not carried by the path: it is read
    # here and handed over (and so is one read with an explicit --scheme, which may subdivide a 'none' mesh)
    from .mesh.io import is_usd
    if is_usd(path):
        kw = {"mesh": read_scene_of(args)} if args.prim or args.time is not None or args.scheme else {}
        scene = kw.get("mesh")
        if scene is not None and args.prim and len(scene.meshes) == 1 and scene.meshes[0].path == args.prim[0]:
            kw = {"mesh": read_mesh_of(args, path)}     # --prim naming one mesh: that mesh alone, as before
    else:
        kw = {"mesh": read_mesh_of(args, path)} if file_options(args) else {}
    if args.screenshot is None:
        rc = run_viewer(path, options, size=size, frames=args.frames, screenshot=None, cage=args.cage, **kw)
        return rc if isinstance(rc, int) else 0
    from .atomic import atomic_output
    # the output path is checked (and a temporary file made beside it) before the window opens;
    # the screenshot replaces it only when the viewer succeeded and wrote one
    try:
        with atomic_output(args.screenshot) as tmp:
            rc = run_viewer(path, options, size=size, frames=args.frames, screenshot=str(tmp), cage=args.cage,
                            **kw)
            rc = rc if isinstance(rc, int) else 0
            if rc != 0:
                raise _Unsaved(rc)
            if os.path.getsize(tmp) == 0:
                raise SemisharpError("the viewer saved no screenshot", args.screenshot)
    except _Unsaved as unsaved:
        return unsaved.rc
    return 0


class _Unsaved(Exception):
    """The viewer returned a failure status: its screenshot is not kept."""

    def __init__(self, rc: int):
        super().__init__(rc)
        self.rc = rc


def _cmd_render(args) -> int:
    from .atomic import atomic_output
    options = options_from_args(args)
    size, view = parse_size(args.size), parse_view(args.view)
    check_suffix(args.output, (".png",), "render")
    scene = read_scene_of(args)
    with _layer_of("render"):
        from .api import render_to_png
        from .scenes import render_scene
    # the output path is checked (and a temporary file made beside it) before the work starts
    with atomic_output(args.output) as tmp:
        if scene is None or (len(scene.meshes) == 1 and scene.meshes[0].instancer is None):
            mesh = read_mesh_of(args) if scene is None else scene.meshes[0].mesh
            render_to_png(mesh, options, str(tmp), size, view, args.cage)
        else:
            from .gpu.png import write_png
            write_png(str(tmp), render_scene(scene, options, size, view, cage=args.cage))
    return 0


def _cmd_figures(args) -> int:
    size = parse_size(args.size)
    with _layer_of("figures"):
        from .figures import make_figures
    rc = make_figures(args.output, only=args.only, size=size)
    return rc if isinstance(rc, int) else 0


def _cmd_metrics(args) -> int:
    from .atomic import atomic_output
    options = options_from_args(args)
    with _layer_of("metrics"):
        from .metrics import run_metrics
    # a USD file is a scene: every --prim (and --time, an explicit --scheme) goes to its reader
    files = {k: v for k, v in dict(prim=args.prim, time=args.time, scheme=args.scheme).items() if v is not None}
    if args.json is None:
        rc = run_metrics(args.mesh, options, None, **files)
    else:
        # the output path is checked (and a temporary file made beside it) before the work starts
        with atomic_output(args.json) as tmp:
            rc = run_metrics(args.mesh, options, str(tmp), **files)
    return rc if isinstance(rc, int) else 0


def _cmd_bench(args) -> int:
    from .atomic import atomic_output
    with _layer_of("bench"):
        from .bench import run_bench
    kw = dict(quick=args.quick, against_opensubdiv=args.against_opensubdiv)
    if getattr(args, "window", False):
        with _layer_of("bench"):
            from .app.bench_window import run_window_bench
        run_bench, kw = run_window_bench, dict(quick=args.quick)
    if args.json is None:
        rc = run_bench(None, **kw)
    else:
        with atomic_output(args.json) as tmp:
            rc = run_bench(str(tmp), **kw)
    return rc if isinstance(rc, int) else 0


# --------------------------------------------------------------------------------------------

def _one_line(text: str) -> str:
    return " ".join(str(text).split())


def main(argv=None) -> int:
    """Run the command line; returns the exit status (0 ok, 2 user error, 1 internal error)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    keep_heap()        # memory freed by one build or frame kept for the next (viewer.memory)
    # argparse takes "-45,10" for an option; glue such a value to its --view / --size flag
    for i in range(len(argv) - 1, 0, -1):
        if argv[i - 1] in ("--view", "--size") and argv[i][:1] == "-" and argv[i][1:2].isdigit():
            argv[i - 1:i + 1] = [f"{argv[i - 1]}={argv[i]}"]
    try:
        args = build_parser().parse_args(argv)
        return args.handler(args)
    except SystemExit as done:          # --help, --version
        return done.code if isinstance(done.code, int) else 0
    except (_UsageError, SemisharpError) as err:
        print(f"semisharp: {_one_line(err)}", file=sys.stderr)
        return 2
    except OSError as err:
        where = f"{err.filename}: " if err.filename else ""
        print(f"semisharp: {where}{_one_line(err.strerror or err)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("semisharp: interrupted", file=sys.stderr)
        return 130
    except Exception as err:           # a bug: still one line, unless asked for the traceback
        if os.environ.get("SEMISHARP_DEBUG"):
            raise
        print(f"semisharp: internal error: {type(err).__name__}: {_one_line(err)} "
              "(SEMISHARP_DEBUG=1 shows the traceback)", file=sys.stderr)
        return 1
