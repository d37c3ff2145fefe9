"""One description of the plan's tables, as viewer.options.FIELDS describes the options.

Every table of a viewer.shading.plan.Plan is one ``TableField``: its Plan field, the space its rows
are elements of, the space its inputs are elements of, at which level, and whether the field is a
list of tables (one per level step) or one table.  The lists of tables elsewhere (the plan's
``named_tables``, the local rebuild's carried rows and canonical renumbering, the GPU pipeline's
size checks, the incremental analysis) iterate over ``TABLES``.

Spaces: "vertices" (a level's vertices), "slots" (a level's normal slots), "corners" (a level's
face corners, hole faces included).  Levels: "0", "S" (Plan.shading_level), "W" (weights_level),
"L" (level).  A per-level field holds the tables of level steps ``first .. L - 1``: item k maps
level ``first + k`` to level ``first + k + 1`` (its rows at ``first + k + 1``, its inputs at
``first + k``); a single table's rows and inputs are both at ``level``.

    field                  rows        inputs       level  per level
    vertex_tables          vertices    vertices     0      yes
    normal_tables          slots       slots        S      yes
    blend_weight_tables    vertices    vertices     W      yes
    slot_init              slots       corners      S
    normal_limit           slots       slots        L
    limit_position         vertices    vertices     L
    tangent1, tangent2     slots       vertices     L
    corner_normal          slots       corners      L
    regular_from_sectors   slots       slots        L
    blend_weight_limit     vertices    vertices     L
    limit_fused            vertices    vertices     L             (optional: None without it)
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class TableField:
    name: str               # the Plan field
    rows: str               # "vertices" / "slots" / "corners": what a row is an element of
    inputs: str             # the same for the inputs
    level: str              # "0", "S", "W", "L": the level (a per-level field's first level)
    per_level: bool = False  # a list of tables, one per level step level .. L - 1
    optional: bool = False   # may be None (the plan has no such table)
    weights: bool = False    # a blend-weight table (applied once per plan, not per frame)
    help: str = ""

    def levels(self, level: int, shading_level: int, weights_level: int) -> int:
        """The level number of ``self.level`` for a plan of these levels."""
        return {"0": 0, "S": shading_level, "W": weights_level, "L": level}[self.level]

    def row_level(self, plan, k: int | None = None) -> int:
        """The level of the rows of the table (item ``k`` of a per-level field)."""
        first = self.levels(plan.level, plan.shading_level, plan.weights_level)
        return first + k + 1 if self.per_level else first

    def input_level(self, plan, k: int | None = None) -> int:
        """The level of the inputs of the table (item ``k`` of a per-level field)."""
        first = self.levels(plan.level, plan.shading_level, plan.weights_level)
        return first + k if self.per_level else first


TABLES: tuple[TableField, ...] = (
    TableField("vertex_tables", "vertices", "vertices", "0", per_level=True,
               help="level l -> l + 1 positions, l = 0 .. L - 1"),
    TableField("normal_tables", "slots", "slots", "S", per_level=True,
               help="level l -> l + 1 slot normals, l = S .. L - 1"),
    TableField("blend_weight_tables", "vertices", "vertices", "W", per_level=True, weights=True,
               help="level l -> l + 1 blend weights, l = W .. L - 1"),
    TableField("slot_init", "slots", "corners", "S",
               help="level-S slot normals: the sum of their face corners' start vectors"),
    TableField("normal_limit", "slots", "slots", "L", help="level-L slots -> their limit (then normalize) = N_S"),
    TableField("limit_position", "vertices", "vertices", "L", help="level-L vertices -> limit positions"),
    TableField("tangent1", "slots", "vertices", "L", help="the first limit tangent of every level-L slot"),
    TableField("tangent2", "slots", "vertices", "L", help="the second limit tangent of every level-L slot"),
    TableField("corner_normal", "slots", "corners", "L",
               help="level-L slots from their face corners' cross products (where no tangent plane is used)"),
    TableField("regular_from_sectors", "slots", "slots", "L",
               help="identity except the regular slots of sharp vertices"),
    TableField("blend_weight_limit", "vertices", "vertices", "L", weights=True,
               help="level-L vertices -> limit blend weight"),
    TableField("limit_fused", "vertices", "vertices", "L", optional=True,
               help="limit position and both tangents over one set of entries (a ChannelTable)"),
)

BY_NAME: dict[str, TableField] = {f.name: f for f in TABLES}

#: The names of the Plan fields that hold tables, in TABLES' order.
TABLE_FIELDS: tuple[str, ...] = tuple(f.name for f in TABLES)


def fields(weights: bool = True, optional: bool = True) -> tuple[TableField, ...]:
    """The TableFields, without the blend-weight ones (``weights=False``) or the optional ones."""
    return tuple(f for f in TABLES if (weights or not f.weights) and (optional or not f.optional))


def table_items(plan, of=TABLES) -> list:
    """(TableField, k, table) of every table of ``plan`` in ``of`` (k: the item of a per-level field,
    None for a single table; None tables left out)."""
    out = []
    for f in of:
        value = getattr(plan, f.name)
        if f.per_level:
            out += [(f, k, t) for k, t in enumerate(value)]
        elif value is not None:
            out.append((f, None, value))
    return out


def table_name(field: TableField, k: int | None) -> str:
    """"vertex_tables.2" for item 2 of a per-level field, the field's name for a single table."""
    return field.name if k is None else f"{field.name}.{k}"
