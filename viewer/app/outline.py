"""The meshes the viewer shows, and the outliner's tree of them.  No GL, no ImGui, no files.

A model is a list of ``MeshEntry``: one for an OBJ file (or a mesh handed in), one per drawn mesh
of a USD scene (viewer.mesh.scene.Scene, in stage order).  Each entry has its Document (its
selection and content, viewer/app/document.py; a scene's documents share one History) and the
Plans room it is drawn with (viewer/app/plans.py): the instances of one prototype share the Plans
of the prototype's first mesh (its ``owner``), which is requested with that mesh's document, so
one plan serves them all.  ``visible`` says whether the mesh is drawn (and picked).

``outline(paths)`` is the outliner's tree: the meshes' prim paths cut at ``/`` into nodes, one
row per node, each knowing the meshes below it (so that a toggle of a group hides them all).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .document import Document
from .plans import Plans

INSTANCE_READ_ONLY = ("{path} is an instance: instances share their prototype's topology and cannot be "
                      "edited one by one")


@dataclass(eq=False)
class MeshEntry:
    """One mesh of the model (see the module docstring)."""

    path: str                   # its prim path (a scene), or "" (an OBJ file)
    doc: Document
    plans: Plans                # the owner's (shared by the instances of one prototype)
    source: object = None       # the viewer.mesh.scene.SceneMesh as read (None: not from a scene)
    owner: "MeshEntry | None" = None   # the entry the plans are requested for (None: itself)
    visible: bool = True

    @property
    def plan_owner(self) -> "MeshEntry":
        return self if self.owner is None else self.owner

    @property
    def name(self) -> str:
        return self.path.rsplit("/", 1)[-1] if self.path else ""

    @property
    def instance(self) -> bool:
        return self.source is not None and self.source.instancer is not None


@dataclass
class Node:
    """One row of the outliner: a prim of the paths' tree."""

    name: str                   # the last part of its path
    path: str                   # its prim path
    depth: int                  # 0 for the roots' children
    meshes: list = field(default_factory=list)   # the indices of the meshes at or below it
    mesh: int | None = None     # the mesh it is (a leaf), else None
    children: list = field(default_factory=list)


def outline(paths) -> list:
    """The tree of the prim ``paths`` (one per mesh, in order) as root Nodes, children in the
    order their first mesh comes; a node with one child and no mesh of its own is kept (the
    outliner shows the stage's hierarchy as it is)."""
    roots: list = []
    index: dict = {}
    for i, path in enumerate(paths):
        parts = [p for p in str(path).split("/") if p]
        siblings, prefix = roots, ""
        for depth, part in enumerate(parts):
            prefix = f"{prefix}/{part}"
            node = index.get(prefix)
            if node is None:
                node = index[prefix] = Node(part, prefix, depth)
                siblings.append(node)
            node.meshes.append(i)
            if depth == len(parts) - 1:
                node.mesh = i
            siblings = node.children
    return roots


def rows(roots, open_paths=None) -> list:
    """The Nodes in display order (depth first); ``open_paths``: the paths whose children are
    listed (None: all)."""
    out = []

    def walk(nodes):
        for node in nodes:
            out.append(node)
            if open_paths is None or node.path in open_paths:
                walk(node.children)
    walk(roots)
    return out
