#!/usr/bin/env python3
"""Compare tests/data/osd-golden/ (OpenSubdiv 3.5.0, our tool) with the OpenSubdiv 3.6.0
reference files in /work/shared/data/opensubdiv-reference/ (see its README.txt).

    python tools/osd_reference/compare_with_shared.py [REF_DIR]

For every NAME.lN[.chaikin].refined.obj + .limit.txt there, loads the golden case
(NAME, N, uniform|chaikin), matches vertices by position (nearest neighbour; the 3.6 files
carry 15 significant digits) and checks
  * refined positions      max |diff| <= POS_TOL
  * limit positions        max |diff| <= POS_TOL
  * limit normals          max |n36 - normalize(du x dv)| <= NRM_TOL
  * faces                  same faces, same orientation (cyclic rotation allowed)
Prints one line per case and a summary; exit status 1 on any mismatch.  numpy only.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests"))
from helpers.osd_golden import golden_path, load_golden  # noqa: E402

REF_DIR = Path("/work/shared/data/opensubdiv-reference")
POS_TOL = 1e-12
NRM_TOL = 1e-9
_REF_RE = re.compile(r"^(?P<name>.+)\.l(?P<level>\d+)(?P<chaikin>\.chaikin)?\.refined\.obj$")


def read_ref_obj(path: Path):
    verts, faces = [], []
    for line in path.read_text().splitlines():
        w = line.split()
        if not w:
            continue
        if w[0] == "v":
            verts.append([float(x) for x in w[1:4]])
        elif w[0] == "f":
            faces.append([int(t.split("/")[0]) - 1 for t in w[1:]])
    return np.array(verts, dtype=np.float64).reshape(-1, 3), faces


def read_ref_limit(path: Path):
    rows = [ln.split() for ln in path.read_text().splitlines() if ln.strip() and not ln.startswith("#")]
    a = np.array(rows, dtype=np.float64).reshape(-1, 6)
    return a[:, :3], a[:, 3:]


def nearest(src: np.ndarray, dst: np.ndarray, chunk: int = 2048):
    """For each row of src: index of the nearest row of dst and the distance."""
    idx = np.empty(len(src), dtype=np.int64)
    dist = np.empty(len(src))
    for s in range(0, len(src), chunk):
        d2 = ((src[s:s + chunk, None, :] - dst[None, :, :]) ** 2).sum(axis=2)
        j = d2.argmin(axis=1)
        idx[s:s + chunk] = j
        dist[s:s + chunk] = np.sqrt(d2[np.arange(len(j)), j])
    return idx, dist


def canon(face):
    """Rotation-invariant, orientation-preserving key of a face."""
    k = int(np.argmin(face))
    return tuple(face[k:] + face[:k])


def compare_case(obj: Path, ref_dir: Path) -> tuple[bool, str]:
    m = _REF_RE.match(obj.name)
    name, level = m["name"], int(m["level"])
    method = "chaikin" if m["chaikin"] else "uniform"
    tag = f"{name} l{level} {method}"
    limit_file = ref_dir / obj.name.replace(".refined.obj", ".limit.txt")
    if not golden_path(name, level, method).exists():
        return False, f"{tag}: no golden file"
    g = load_golden(name, level, method)
    rpos, rfaces = read_ref_obj(obj)
    rlim, rnrm = read_ref_limit(limit_file)
    problems = []
    if len(rpos) != len(g["positions"]):
        return False, f"{tag}: vertex count {len(rpos)} (3.6) vs {len(g['positions'])} (3.5)"
    if len(rlim) != len(rpos):
        return False, f"{tag}: limit file has {len(rlim)} rows for {len(rpos)} vertices"

    # match 3.6 vertices to golden vertices by refined position
    idx, dist = nearest(rpos, g["positions"])
    bijective = len(np.unique(idx)) == len(idx)
    identity = bool(np.array_equal(idx, np.arange(len(idx))))
    if not bijective:
        problems.append("position matching is not one-to-one")
    pos_err = float(dist.max()) if len(dist) else 0.0
    lim_err = float(np.abs(g["limit"][idx] - rlim).max())
    gn = g["normals"][idx]
    finite = np.isfinite(gn).all(axis=1) & np.isfinite(rnrm).all(axis=1)
    nrm_err = float(np.abs(gn[finite] - rnrm[finite]).max()) if finite.any() else 0.0
    n_nonfinite = int((~finite).sum())
    if pos_err > POS_TOL:
        problems.append(f"position diff {pos_err:.3g} at 3.6 vertex {int(dist.argmax())}")
    if lim_err > POS_TOL:
        i = int(np.abs(g["limit"][idx] - rlim).max(axis=1).argmax())
        problems.append(f"limit diff {lim_err:.3g} at 3.6 vertex {i} (golden {int(idx[i])})")
    if nrm_err > NRM_TOL:
        i = int(np.where(finite, np.abs(gn - rnrm).max(axis=1), 0).argmax())
        problems.append(f"normal diff {nrm_err:.3g} at 3.6 vertex {i} (golden {int(idx[i])})")

    # faces, mapped into golden numbering
    gfaces = {canon(g["face_indices"][g["face_offsets"][i]:g["face_offsets"][i + 1]].tolist())
              for i in range(len(g["face_sizes"]))}
    rf = {canon([int(idx[v]) for v in f]) for f in rfaces}
    if len(rfaces) != len(g["face_sizes"]) or rf != gfaces:
        problems.append(f"faces differ: {len(rf - gfaces)} only in 3.6, {len(gfaces - rf)} only in 3.5")

    msg = (f"{tag}: {len(rpos)} verts, {len(rfaces)} faces, order {'identical' if identity else 'permuted'}, "
           f"max|dpos| {pos_err:.2g}, max|dlimit| {lim_err:.2g}, max|dnormal| {nrm_err:.2g}"
           + (f", {n_nonfinite} normals undefined" if n_nonfinite else ""))
    if problems:
        msg += "  MISMATCH: " + "; ".join(problems)
    return not problems, msg


def main(argv):
    ref_dir = Path(argv[1]) if len(argv) > 1 else REF_DIR
    objs = sorted(p for p in ref_dir.glob("*.refined.obj") if _REF_RE.match(p.name))
    if not objs:
        print(f"no reference files in {ref_dir}")
        return 1
    n_fail = 0
    for obj in objs:
        ok, msg = compare_case(obj, ref_dir)
        n_fail += 0 if ok else 1
        print(("ok   " if ok else "FAIL ") + msg)
    print(f"{len(objs)} cases compared (tolerances: positions/limit {POS_TOL:g}, normals {NRM_TOL:g}): "
          + ("all agree" if n_fail == 0 else f"{n_fail} disagree"))
    return 0 if n_fail == 0 else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
