"""The evaluation plan: everything the per-frame evaluation needs, built once per topology + sharpness + options.

Data flows:  control positions P0 --(vertex tables)--> P_L --(limit tables)--> limit positions,
tangents --> N_L;  level-S positions --(corner start vectors, slot init)--> slot normals at S --(normal
tables)--> slots at L --(normal limit)--> N_S;  control blend weights at W --(weight tables,
weight limit)--> b.  Only positions change per frame; everything in the plan is position-free.

Slots: at every level the first ``num_vertices`` slots are the vertices' regular slots (slot i is
vertex i's); sector slots of sharp vertices follow.  A mesh without interior sharp edges has one slot
per vertex.

The numpy evaluator (viewer.shading.evaluate) is the reference; the GPU pipeline (viewer.gpu)
computes the same arrays through the same interface.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field

import numpy as np

from ..subdiv.tables import Table
from . import table_fields


@dataclass(frozen=True)
class Faces:
    """A level's faces as CSR: offsets (F+1,), indices (sum,) vertex ids."""

    offsets: np.ndarray
    indices: np.ndarray
    serial: int = field(init=False, default_factory=lambda: next(_FACE_SERIALS), compare=False, repr=False)


_SERIALS = itertools.count(1)
_FACE_SERIALS = itertools.count(1)


class Prepared:
    """Where a plan's builder leaves what uploading the plan needs that can be made without the GPU
    (``upload``: a viewer.shading.upload.PlanUpload, or None): one per plan, made empty with it and
    not carried over by dataclasses.replace (a plan changed so is prepared again)."""

    __slots__ = ("upload",)

    def __init__(self):
        self.upload = None


@dataclass(frozen=True)
class Plan:
    level: int                      # L, the displayed level
    shading_level: int              # S
    weights_level: int              # W
    vertex_tables: list             # [Table] level l -> l+1, l = 0..L-1 (rows: level l+1 vertices)
    shading_faces: Faces            # level-S faces (hole faces included) for the initial slot normals
    slot_init: Table                # rows: level-S slots; inputs: level-S faces; weights 1 (sum of area vectors)
    normal_tables: list             # [Table] level l -> l+1 over slots, l = S..L-1
    normal_limit: Table             # level-L slots -> their limit (then normalize) = N_S
    limit_position: Table           # level-L vertices -> limit positions
    tangent1: Table                 # rows: level-L slots; inputs: level-L vertices
    tangent2: Table                 # rows: level-L slots; inputs: level-L vertices
    corner_normal: Table            # rows: level-L slots; inputs: level-L face corners (see corner_cross)
    regular_from_sectors: Table     # rows: level-L slots; identity except the regular slots of sharp vertices
    control_blend_weights: np.ndarray     # (num level-W vertices,) blend weights at level W
    blend_weight_tables: list             # [Table] level l -> l+1, l = W..L-1
    blend_weight_limit: Table             # level-L vertices -> limit weight
    clamp_blend_weights: bool             # inverse-limit: clamp b to [0, 1] after the limit
    faces: Faces                    # level-L faces to draw (holes excluded); all quads for L >= 1
    corner_slot: np.ndarray         # (len(faces.indices),) the normal slot each drawn face corner uses
    level_faces: Faces              # level-L faces incl. holes (for corner_cross)
    num_slots: int                  # level-L slots
    averaging: str = "linear"
    normal_weights: str = "uniform"     # the start vectors of the level-S slots (evaluate.start_vectors)
    renormalize: str = "level"          # linear averaging: normalize after every level ("level") or not ("end")
    vertex_sectors: np.ndarray = field(default=None)   # (level-L vertices,) number of sectors of sharp vertices, else 0
    rules: np.ndarray = field(default=None)     # (level-L vertices,) limit rule 0 smooth 1 dart 2 crease 3 corner
    # optional, for evaluators that read each level-L position once for three tables: a
    # viewer.subdiv.tables.ChannelTable, rows level-L vertices, weights (limit_position, tangent1,
    # tangent2): tangent rows of the regular slots of vertices that are not sharp (vertex_sectors
    # 0), zero at sharp vertices (their tangents are in their sector slots' rows)
    limit_fused: object = field(default=None)
    # how the tables were made: "full" (viewer.shading.build) or "local" (viewer.shading.local: the
    # rows near a sharpness edit rebuilt, the tables PatchedTables over the previous plan's)
    built: str = "full"
    # a local rebuild: the serial of the plan it was rebuilt from, and the rows it replaced in that
    # plan's tables, by field name ("vertex_tables.2" for an item of a list field; and the level-W
    # vertices of control_blend_weights); every other row of every table is that plan's
    edit_of: int | None = None
    edited_rows: dict | None = None
    # the same edit as one viewer.shading.upload.PlanDelta per table it changed (table name, the
    # serial of the table it patched in plan edit_of, the new table's serial, rows, patch)
    deltas: tuple | None = field(default=None, compare=False)
    serial: int = field(init=False, default_factory=lambda: next(_SERIALS), compare=False)
    prepared: Prepared = field(init=False, default_factory=Prepared, compare=False, repr=False)


#: The Plan fields that hold tables (viewer.shading.table_fields.TABLES describes each): a list of
#: tables each for the per-level ones, one table (or None, for limit_fused) each for the rest.
TABLE_FIELDS = table_fields.TABLE_FIELDS


def named_tables(plan: Plan, fields=TABLE_FIELDS) -> list:
    """(name, table) of every table of the plan in ``fields`` (names of TableFields): "vertex_tables.2"
    for an item of a per-level field, the field's name for the others (None fields left out)."""
    of = [table_fields.BY_NAME[f] for f in fields]
    return [(table_fields.table_name(f, k), t) for f, k, t in table_fields.table_items(plan, of)]


@dataclass
class Frame:
    positions: np.ndarray           # (nL, 3) level-L positions
    limit_positions: np.ndarray     # (nL, 3)
    limit_normals: np.ndarray       # (slots, 3) N_L, unit
    subdivided_normals: np.ndarray  # (slots, 3) N_S, unit
    blend_weights: np.ndarray       # (nL,) b (limit), clamped where the method says so
    level_positions: list           # [P_0 .. P_L]
