"""Normal slots (SPEC §4): where a level keeps its normals.

Every vertex has its regular slot; a sharp vertex (two or more sectors, viewer.subdiv.sectors) has
one more slot per sector.  Numbering at a level: the V regular slots first (slot v is vertex v's),
then the sector slots of the sharp vertices, sector by sector in ring order.  A face corner reads
its sector's slot at a sharp vertex and the regular slot elsewhere.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..subdiv.sectors import Sectors


@dataclass(frozen=True)
class Slots:
    sectors: Sectors
    sector_slot: np.ndarray      # (S,) slot of each sector: its own at sharp vertices, else the regular slot
    num_slots: int

    @property
    def num_vertices(self) -> int:
        return int(self.sectors.vertex_sectors.shape[0])

    @property
    def corner_slot(self) -> np.ndarray:
        """(C,) the slot each face corner uses: its sector's slot at sharp vertices, else the regular one."""
        return self.sector_slot[self.sectors.corner_sector]


def number_slots(sec: Sectors) -> Slots:
    """The slots of a level with the given sectors."""
    V = int(sec.vertex_sectors.shape[0])
    sharp_sector = sec.sharp[sec.sector_vertex]
    sector_slot = np.where(sharp_sector, V + np.cumsum(sharp_sector) - 1, sec.sector_vertex).astype(np.int64)
    return Slots(sec, sector_slot, V + int(sharp_sector.sum()))
