"""Loader for the OpenSubdiv golden data in tests/data/osd-golden/.

The files are produced by tools/osd_reference/ (OpenSubdiv 3.5.0, Far::TopologyRefiner
uniform refinement + Far::PrimvarRefinerReal<double>); see tests/data/osd-golden/README.md
for the format.  numpy only.

    from helpers.osd_golden import load_golden, golden_cases
    for name, level, method in golden_cases():
        g = load_golden(name, level, method)
        g["positions"], g["limit"], g["normals"], g["face_offsets"], g["face_indices"], ...
"""

from __future__ import annotations

import gzip
import re
from pathlib import Path

import numpy as np

TEST_DATA = Path(__file__).resolve().parents[1] / "data"
GOLDEN_DIR = TEST_DATA / "osd-golden"
LOOP_GOLDEN_DIR = TEST_DATA / "osd-golden-loop"   # Sdc::SCHEME_LOOP, same format

# Sdc::Crease::Rule values as written in the "rule" column
RULE_UNKNOWN = 0
RULE_SMOOTH = 1
RULE_DART = 2
RULE_CREASE = 4
RULE_CORNER = 8

# "ptype" column: what the vertex was refined from in the level before
PARENT_VERTEX = 0
PARENT_FACE = 1
PARENT_EDGE = 2

METHODS = ("uniform", "chaikin")

_FILE_RE = re.compile(r"^(?P<name>.+)\.l(?P<level>\d+)\.(?P<method>uniform|chaikin)\.txt\.gz$")
_NCOLS = 25


def golden_path(name: str, level: int, method: str = "uniform", directory: Path = GOLDEN_DIR) -> Path:
    return directory / f"{name}.l{int(level)}.{method}.txt.gz"


def golden_cases(names=None, levels=None, methods=None, directory: Path = GOLDEN_DIR) -> list[tuple[str, int, str]]:
    """Sorted (name, level, method) triples for which a golden file exists (in ``directory``:
    GOLDEN_DIR, or LOOP_GOLDEN_DIR for Loop).

    Optional filters: iterables of shape names, levels, methods."""
    cases = []
    if not directory.is_dir():
        return cases
    for p in directory.iterdir():
        m = _FILE_RE.match(p.name)
        if not m:
            continue
        case = (m["name"], int(m["level"]), m["method"])
        if names is not None and case[0] not in set(names):
            continue
        if levels is not None and case[1] not in set(levels):
            continue
        if methods is not None and case[2] not in set(methods):
            continue
        cases.append(case)
    cases.sort(key=lambda c: (c[0], c[1], METHODS.index(c[2])))
    return cases


def golden_names() -> list[str]:
    return sorted({c[0] for c in golden_cases()})


def _parse_header(lines: list[str]) -> dict:
    info: dict = {}
    for line in lines:
        body = line[1:].strip()
        for key, val in re.findall(r"([A-Za-z_-]+)=(\S+)", body):
            info[key.replace("-", "_")] = val
        words = body.split()
        if not words:
            continue
        if words[0] in ("control_vertices", "creases", "nonmanifold", "refined_vertices", "limit_stats"):
            # "key int key int ..." lines ("limit_stats" is a lone leading word)
            kv = words[1:] if words[0] == "limit_stats" else words
            for k, v in zip(kv[0::2], kv[1::2]):
                try:
                    info[k] = int(v)
                except ValueError:
                    break
        elif words[0] == "ignored_tags":
            info["ignored_tags"] = [] if words[1] == "-" else words[1].split(",")
        elif words[0] == "data_same_as":
            info["data_same_as"] = words[1]
        elif words[0] == "osd_message":
            info.setdefault("osd_messages", []).append(body[len("osd_message "):])
    return info


def _read_lines(path: Path) -> list[str]:
    with gzip.open(path, "rt", encoding="ascii") as fh:
        return fh.read().splitlines()


def _sections(lines: list[str], path) -> dict:
    """The V, F and E sections ("X count" line followed by count lines) of a golden file."""
    out = {}
    i, n = 0, len(lines)
    while i < n:
        ln = lines[i]
        if ln.startswith("#") or not ln.strip():
            i += 1
            continue
        key, cnt = ln.split()
        cnt = int(cnt)
        if key not in ("V", "F", "E") or key in out or i + 1 + cnt > n:
            raise ValueError(f"{path}: bad or truncated section at line {i + 1}: {ln!r}")
        out[key] = lines[i + 1:i + 1 + cnt]
        i += 1 + cnt
    required = ("V", "F", "E") if "V" in out else ("E",)   # alias files carry only E
    for key in required:
        if key not in out:
            raise ValueError(f"{path}: missing {key} section")
    return out


def load_golden(name: str, level: int, method: str = "uniform", directory: Path = GOLDEN_DIR) -> dict:
    """Load one golden case.  Returns a dict:

    header (dict of header facts: level, boundary, crease_method, nonmanifold, ...),
    header_lines (list of str),
    positions, limit, du, dv, normals : (n, 3) float64   (normals = normalize(du x dv);
        nan where du x dv == 0, e.g. at vertices without edges)
    rule (n,) int (Sdc::Crease::Rule: 1 smooth, 2 dart, 4 crease, 8 corner),
    boundary, nonmanifold, semisharp, infsharp : (n,) bool,
    valence (edges per vertex), nfaces (faces per vertex, hole faces included) : (n,) int,
    sharpness (n,) float (vertex sharpness at this level),
    semisharp_edges, infsharp_edges (n,) int (incident edges that are semi-sharp / infinitely sharp),
    parent_type (n,) int (0 vertex, 1 face, 2 edge of level-1), parent0, parent1 (n,) int
        (vertex index / face index / edge end vertices in level-1; -1 unused),
    face_ids (m,) int (index among all faces of the level, hole faces included),
    face_sizes (m,), face_offsets (m+1,), face_indices (sum sizes,) int  (hole faces omitted),
    sharp_edges (k, 2) int, sharp_edge_sharpness (k,) float: every edge of the level with
        sharpness > 0 (10 = infinite; boundary and non-manifold edges are infinitely sharp).
    """
    path = golden_path(name, level, method, directory)
    lines = _read_lines(path)
    header_lines = [ln for ln in lines if ln.startswith("#")]
    info = _parse_header(header_lines)
    own = _sections(lines, path)
    if "data_same_as" in info:
        # V and F come from the uniform file, E is this file's own
        vf = _sections(_read_lines(directory / info["data_same_as"]), path)
        vlines, flines, elines = vf["V"], vf["F"], own["E"]
    else:
        vlines, flines, elines = own["V"], own["F"], own["E"]
    nv, nf, ne = len(vlines), len(flines), len(elines)
    evals = np.array(" ".join(elines).split(), dtype=np.float64).reshape(ne, 3)

    vals = np.array(" ".join(vlines).split(), dtype=np.float64)
    if vals.size != nv * _NCOLS:
        raise ValueError(f"{path}: expected {_NCOLS} columns per vertex")
    vals = vals.reshape(nv, _NCOLS)

    ftok = [ln.split() for ln in flines]
    face_ids = np.array([int(t[0]) for t in ftok], dtype=np.int64)
    face_sizes = np.array([int(t[1]) for t in ftok], dtype=np.int64)
    face_offsets = np.zeros(nf + 1, dtype=np.int64)
    np.cumsum(face_sizes, out=face_offsets[1:])
    face_indices = np.array([int(x) for t in ftok for x in t[2:]], dtype=np.int64)
    if face_indices.size != face_offsets[-1]:
        raise ValueError(f"{path}: face sizes do not match face vertex counts")

    du = vals[:, 6:9].copy()
    dv = vals[:, 9:12].copy()
    cross = np.cross(du, dv)
    length = np.linalg.norm(cross, axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        normals = cross / length[:, None]
    normals[~(length > 0)] = np.nan

    col = lambda i: vals[:, i]  # noqa: E731
    header = dict(info)
    header.setdefault("shape", name)
    header["level"] = int(header.get("level", level))
    header["method"] = method
    return {
        "name": name,
        "level": int(level),
        "method": method,
        "header": header,
        "header_lines": header_lines,
        "positions": vals[:, 0:3].copy(),
        "limit": vals[:, 3:6].copy(),
        "du": du,
        "dv": dv,
        "normals": normals,
        "rule": col(12).astype(np.int64),
        "boundary": col(13) != 0,
        "nonmanifold": col(14) != 0,
        "valence": col(15).astype(np.int64),
        "nfaces": col(16).astype(np.int64),
        "semisharp": col(17) != 0,
        "infsharp": col(18) != 0,
        "sharpness": col(19).copy(),
        "semisharp_edges": col(20).astype(np.int64),
        "infsharp_edges": col(21).astype(np.int64),
        "parent_type": col(22).astype(np.int64),
        "parent0": col(23).astype(np.int64),
        "parent1": col(24).astype(np.int64),
        "face_ids": face_ids,
        "face_sizes": face_sizes,
        "face_offsets": face_offsets,
        "face_indices": face_indices,
        "sharp_edges": evals[:, :2].astype(np.int64),
        "sharp_edge_sharpness": evals[:, 2].copy(),
    }


def golden_faces(g: dict) -> list[list[int]]:
    """The golden refined faces as a list of vertex-index lists."""
    off, idx = g["face_offsets"], g["face_indices"]
    return [idx[off[i]:off[i + 1]].tolist() for i in range(len(off) - 1)]
