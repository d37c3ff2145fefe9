"""The one-way flow of the package: OBJ -> mesh -> rules + topology -> tables -> GPU -> app.

Every module of viewer/ belongs to a layer; it may import its own layer and the ones below, never
one above (imports inside functions count too).  A new module must be given a layer here.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "viewer"

# lowest first
LAYERS = [
    {"viewer.errors", "viewer.indexing", "viewer.atomic", "viewer.resources", "viewer.options", "viewer.memory",
     "viewer.colormap", "viewer.weight_methods", "viewer.picture_modes", "viewer.units"},
    {"viewer.mesh"},
    {"viewer.subdiv"},
    {"viewer.shading"},
    {"viewer.gpu"},
    {"viewer.api", "viewer.bake", "viewer.bench", "viewer.figures", "viewer.metrics", "viewer.scenes"},
    {"viewer.app"},
    {"viewer.cli", "viewer.__main__", "viewer"},
]


def layer_of(module: str) -> int:
    """The layer of a dotted module name inside the package (a subpackage's modules share its layer)."""
    parts = module.split(".")
    for k in range(len(parts), 0, -1):
        name = ".".join(parts[:k])
        for i, members in enumerate(LAYERS):
            if name in members:
                return i
    raise KeyError(module)


def modules():
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        yield ".".join(parts), path


def imported(module: str, path: Path):
    """Dotted names of the package's modules imported anywhere in the file."""
    is_package = path.name == "__init__.py"
    base = module.split(".") if is_package else module.split(".")[:-1]
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "viewer":
                    yield alias.name, node.lineno
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                target = base[: len(base) - (node.level - 1)]
                name = ".".join(target + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            if name.split(".")[0] != "viewer":
                continue
            if node.module is None or name in ("viewer",):
                # "from . import x": x may be a module of that package
                for alias in node.names:
                    yield f"{name}.{alias.name}", node.lineno
            else:
                yield name, node.lineno


ALL = list(modules())


@pytest.mark.parametrize("module,path", ALL, ids=[m for m, _ in ALL])
def test_no_module_imports_a_layer_above_its_own(module, path):
    own = layer_of(module)
    above = [(name, line) for name, line in imported(module, path) if layer_of(name) > own]
    assert not above, f"{module} (layer {own}) imports from above: {above}"


def test_the_checker_sees_an_upward_import(tmp_path):
    fake = tmp_path / "viewer" / "subdiv"
    fake.mkdir(parents=True)
    (fake / "bad.py").write_text("def f():\n    from ..gpu.render import Renderer\n    from . import rules\n")
    names = [n for n, _ in imported("viewer.subdiv.bad", fake / "bad.py")]
    assert names == ["viewer.gpu.render", "viewer.subdiv.rules"]
    assert layer_of("viewer.gpu.render") > layer_of("viewer.subdiv.bad")


def test_every_module_has_a_layer():
    for module, _ in ALL:
        layer_of(module)


# inside viewer.subdiv, OpenSubdiv's layers: the rules (Sdc) and the topology know nothing of the
# other rooms; masks (Sdc on a level) and child topology (Vtr) not each other; the table assembly
# (Far) reads masks and topology; only the entry points (refine, loop, hierarchy) join them
SUBDIV_ROOMS = {
    "rules": set(),
    "topology": set(),
    "masks": {"rules", "topology"},
    "quad_children": {"rules", "topology"},
    "triangle_children": {"rules", "topology"},
    "assembly": {"rules", "topology", "masks", "quad_children", "tables"},
}


@pytest.mark.parametrize("room", sorted(SUBDIV_ROOMS))
def test_subdiv_rooms_keep_their_layers(room):
    path = PACKAGE / "subdiv" / f"{room}.py"
    inside = {name.split(".")[2] for name, _ in imported(f"viewer.subdiv.{room}", path)
              if name.startswith("viewer.subdiv.")}
    assert inside <= SUBDIV_ROOMS[room], f"viewer.subdiv.{room} imports {sorted(inside - SUBDIV_ROOMS[room])}"
