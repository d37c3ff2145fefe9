"""A USD file as a scene: every mesh the stage would draw, each placed in the world.

``read_scene(path)`` composes the stage (as :func:`viewer.mesh.usd.read_usd` does) and takes every
UsdGeomMesh that would be drawn at the time read:

* active and loaded (the stage's default traversal), visible at that time (``ComputeVisibility``),
  of purpose ``default`` or ``render`` (``guide`` and ``proxy`` prims are left out);
* instance proxies included: every instance of a native-instancing prototype is a mesh of its own,
  placed by its own transform, and all instances of one prototype share a ``prototype`` key (they
  have one topology, so one plan);
* PointInstancer instances: each instance of each prototype's meshes, placed by the instance's
  transform (the prototype root's own transform included, as ``ComputeInstanceTransformsAtTime``
  gives it) and the instancer's; the prototypes' prims themselves are drawn only through their
  instancers.  An instance is named ``MESHPATH[k]`` (k: the instance's index in the instancer);
* ``prims``: absolute prim paths; a mesh belongs to the scene where its path (or, for a
  PointInstancer instance, its instancer's path) is one of them or lies below one of them.

A mesh whose scheme cannot be subdivided (``none``, ``bilinear``: unless ``scheme`` says how, as
``--scheme`` does) or that does not read (a bad topology) is left out and named in ``skipped``
with its one-line reason; the others go on.  A scene with no mesh left is a SemisharpError.
Every mesh is a :class:`Mesh` in world space, as ``read_usd`` reads one.

The stage's frame comes along: ``up_axis`` ("y" or "z", UsdGeom.GetStageUpAxis) and
``meters_per_unit`` (UsdGeom.GetStageMetersPerUnit where authored, else None: USD's fallback of
0.01 applies).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..errors import SemisharpError
from .mesh import Mesh
from .usd import (_choose, _first_error, _names, _pxr, _read_prim, _usable, flipped_faces, open_stage,
                  reading_stage, stderr_note, transformed, world_matrix)


@dataclass(frozen=True)
class SceneMesh:
    """One drawn mesh of a scene."""

    path: str               # its prim path; ``MESHPATH[k]`` for a PointInstancer's instance k
    mesh: Mesh              # world-space positions
    prototype: str          # meshes with one prototype key have one topology (instances of one prototype)
    matrix: np.ndarray      # (4, 4) float64, row vectors: the local-to-world transform it was placed with
    instancer: str | None = None    # the PointInstancer or instance root it is an instance of, if any


@dataclass(frozen=True)
class Scene:
    """The drawn meshes of a USD stage, with the stage's frame and what was left out."""

    source: str
    meshes: tuple               # (SceneMesh, ...) in stage order
    skipped: tuple              # ((path, reason), ...) meshes left out
    up_axis: str                # "y" or "z"
    meters_per_unit: float | None   # authored metersPerUnit, or None

    @property
    def num_faces(self) -> int:
        return sum(m.mesh.num_faces for m in self.meshes)

    def prototypes(self) -> dict:
        """prototype key -> the scene's meshes of that prototype (in stage order)."""
        out: dict = {}
        for m in self.meshes:
            out.setdefault(m.prototype, []).append(m)
        return out

    def skipped_note(self, limit: int = 4) -> str | None:
        """One line naming the meshes left out (a few, then a count), or None."""
        if not self.skipped:
            return None
        return (f"{self.source}: {len(self.skipped)} mesh(es) left out: "
                + _names((f"{p} ({why})" for p, why in self.skipped), limit))


def _under(path: str, prefixes) -> bool:
    return prefixes is None or any(path == p or path.startswith(p.rstrip("/") + "/") for p in prefixes)


def _drawn(prim, t, UsdGeom) -> bool:
    image = UsdGeom.Imageable(prim)
    return (image.ComputeVisibility(t) != UsdGeom.Tokens.invisible
            and image.ComputePurpose() in (UsdGeom.Tokens.default_, UsdGeom.Tokens.render))


def _reason(err: SemisharpError, where: str) -> str:
    text = str(err)
    return text[len(where) + 2:] if text.startswith(where + ": ") else text


def _place(local: Mesh, matrix: np.ndarray, where: str) -> Mesh:
    """A mesh read in its own space (authored winding) placed by ``matrix``."""
    positions, mirror = transformed(local.positions, matrix, where)
    indices = flipped_faces(local.face_offsets, local.face_indices) if mirror else local.face_indices
    return replace(local, positions=np.ascontiguousarray(positions, np.float64), face_indices=indices,
                   source=where)


def _check_prims(stage, prims, name, Sdf) -> tuple | None:
    if prims is None:
        return None
    out = []
    for text in prims:
        text = str(text)
        if not Sdf.Path.IsValidPathString(text) or not text.startswith("/"):
            raise SemisharpError(f"--prim {text!r} is not an absolute prim path such as /World/Mesh", name)
        if not stage.GetPrimAtPath(text):
            from .usd import _list, list_meshes
            raise SemisharpError(f"no prim {text} ({_list(list_meshes(stage))})", name)
        out.append(text)
    return tuple(out)


def read_scene(path, prims=None, time: float | None = None, notify=stderr_note,
               scheme: str | None = None) -> Scene:
    """The drawn meshes of the USD file ``path`` (see the module docstring)."""
    name = str(path)
    Gf, Sdf, Tf, Usd, UsdGeom, UsdUtils, Vt = _pxr(name)
    if time is not None and not np.isfinite(time):
        raise SemisharpError(f"time {time!r} is not a finite number", name)
    notify = notify or (lambda line: None)
    if isinstance(prims, str):
        prims = (prims,)
    stage, warning, diagnostics = open_stage(path)
    t = Usd.TimeCode(float(time)) if time is not None else Usd.TimeCode.Default()
    modules = (Gf, Sdf, Usd, UsdGeom)
    meshes, skipped = [], []
    with reading_stage(name, warning, diagnostics):
        wanted = _check_prims(stage, list(prims) if prims is not None else None, name, Sdf)
        local_cache: dict = {}      # prototype key -> the mesh in its own space (or the SemisharpError)

        def local(prim, key, where):
            if key not in local_cache:
                try:
                    local_cache[key] = _read_prim(prim, time, where, notify, modules, scheme, matrix=np.eye(4))
                except SemisharpError as err:
                    local_cache[key] = err
                except Tf.ErrorException as err:
                    local_cache[key] = SemisharpError(f"cannot read the mesh: {_first_error(err)}", where)
            return local_cache[key]

        def add(prim, mesh_path, key, matrix, instancer=None):
            where = f"{name}:{mesh_path}"
            authored = str(UsdGeom.Mesh(prim).GetSubdivisionSchemeAttr().Get())
            from .usd import MeshPrim
            if not _usable(MeshPrim(mesh_path, authored), scheme):
                skipped.append((mesh_path, f"subdivisionScheme {authored}"))
                return
            got = local(prim, key, where)
            if isinstance(got, SemisharpError):
                skipped.append((mesh_path, _reason(got, where if key == mesh_path else f"{name}:{key}")))
                return
            try:
                placed = _place(got, matrix, where)
            except SemisharpError as err:
                skipped.append((mesh_path, _reason(err, where)))
                return
            meshes.append(SceneMesh(mesh_path, placed, key, matrix, instancer))

        instancer_roots = set()
        for p in stage.Traverse(Usd.TraverseInstanceProxies(Usd.PrimDefaultPredicate)):
            if p.IsA(UsdGeom.PointInstancer):
                for target in UsdGeom.PointInstancer(p).GetPrototypesRel().GetForwardedTargets():
                    instancer_roots.add(str(target))

        it = iter(Usd.PrimRange.Stage(stage, Usd.TraverseInstanceProxies(Usd.PrimDefaultPredicate)))
        for p in it:
            path_text = str(p.GetPath())
            if path_text in instancer_roots:
                it.PruneChildren()
                continue
            if p.IsA(UsdGeom.Imageable) and not _drawn(p, t, UsdGeom):
                it.PruneChildren()
                continue
            if p.IsA(UsdGeom.PointInstancer):
                it.PruneChildren()
                if _under(path_text, wanted):
                    _instances(p, t, add, modules, name)
                continue
            if not p.IsA(UsdGeom.Mesh) or not _under(path_text, wanted):
                continue
            key = str(p.GetPrimInPrototype().GetPath()) if p.IsInstanceProxy() else path_text
            instancer = None
            if p.IsInstanceProxy():
                root = p
                while root and not root.IsInstance():
                    root = root.GetParent()
                instancer = str(root.GetPath()) if root else None
            add(p, path_text, key, world_matrix(p, t), instancer)
        if not meshes:
            _refuse_empty(path, stage, wanted, skipped, time, scheme, name)
    if warning:
        notify(f"{name}: {warning}")
    up = "z" if str(UsdGeom.GetStageUpAxis(stage)).upper() == "Z" else "y"
    mpu = float(UsdGeom.GetStageMetersPerUnit(stage)) if UsdGeom.StageHasAuthoredMetersPerUnit(stage) else None
    scene = Scene(name, tuple(meshes), tuple(skipped), up, mpu)
    note = scene.skipped_note()
    if note:
        notify(note)
    return scene


def _refuse_empty(path, stage, wanted, skipped, time, scheme, name) -> None:
    """A scene with no mesh left: the refusal reading its one mesh gives (the first candidate's own
    error: a bad topology, a scheme that cannot be subdivided, a stage without meshes), else one
    line saying what was left out."""
    from .usd import list_meshes
    meshes = list_meshes(stage)
    inside = [m for m in meshes if _under(m.path, wanted)]
    if not inside:
        if wanted is not None:
            raise SemisharpError(f"no UsdGeomMesh at or below {', '.join(wanted)}", name)
        _choose(None, meshes, None, name)             # the refusal of a stage without a mesh
    readable = [m for m in inside if _usable(m, scheme)]
    if not readable:
        if wanted is not None and len(inside) == 1:
            _choose(stage, meshes, inside[0].path, name, scheme)      # "subdivisionScheme is none: ..."
        _choose(None, inside, None, name)              # "no subdividable mesh (its meshes: ...)"
    reasons = dict(skipped)
    failed = [m.path for m in readable if m.drawn and m.path in reasons]
    if failed:
        more = f" (and {len(skipped) - 1} more mesh(es) left out)" if len(skipped) > 1 else ""
        raise SemisharpError(f"{reasons[failed[0]]}{more}", f"{name}:{failed[0]}")
    hidden = [m.path for m in inside if not m.drawn]
    raise SemisharpError("no drawn UsdGeomMesh in the scene"
                         + (f" ({len(hidden)} invisible or guide: {_names(hidden)})" if hidden else ""), name)


def _instances(instancer_prim, t, add, modules, name) -> None:
    """add() every mesh of every drawn instance of a PointInstancer."""
    Gf, Sdf, Usd, UsdGeom = modules
    inst = UsdGeom.PointInstancer(instancer_prim)
    targets = [str(x) for x in inst.GetPrototypesRel().GetForwardedTargets()]
    indices = inst.GetProtoIndicesAttr().Get(t)
    if not targets or indices is None or len(indices) == 0:
        return
    xforms = inst.ComputeInstanceTransformsAtTime(t, t)
    if xforms is None:
        return
    stage = instancer_prim.GetStage()
    world = world_matrix(instancer_prim, t)
    protos = []
    for target in targets:
        root = stage.GetPrimAtPath(target)
        inside = []
        if root:
            root_world_inv = np.linalg.inv(world_matrix(root, t))
            for q in Usd.PrimRange(root, Usd.TraverseInstanceProxies(Usd.PrimDefaultPredicate)):
                if q.IsA(UsdGeom.Mesh) and _drawn(q, t, UsdGeom):
                    # the mesh relative to its prototype root (the root's own transform is in the instance's)
                    inside.append((q, world_matrix(q, t) @ root_world_inv))
        protos.append(inside)
    for k, (proto, x) in enumerate(zip(indices, xforms)):
        if not 0 <= int(proto) < len(protos):
            continue
        m = np.array(x, dtype=np.float64).reshape(4, 4) @ world
        for q, relative in protos[int(proto)]:
            qpath = str(q.GetPath())
            key = str(q.GetPrimInPrototype().GetPath()) if q.IsInstanceProxy() else qpath
            add(q, f"{qpath}[{k}]", key, relative @ m, str(instancer_prim.GetPath()))
