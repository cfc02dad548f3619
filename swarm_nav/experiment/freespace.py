"""Where robots may be placed in a map (core/rosmap.py): free cells only, and D and T at the
worst-case pair of free positions. Used by experiment/placement.py when the arena has a map.

A disc may sit at (x, y) when every map cell that meets its bounding square [x - m, x + m] x
[y - m, y + m] is free (a summed-area table answers that in O(1)); unknown and occupied cells
and anything off the map are not free. The test is conservative by the corners of the square,
which only ever keeps a robot a little farther from an obstacle's corner.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from swarm_nav.core.rosmap import FREE, OccupancyMap, load_map

# D and T candidate positions when the arena's corners are not free: a grid this many points
# per side at most (the farthest pair of 60 x 60 points is a (3600, 3600) distance matrix).
_CANDIDATES_PER_SIDE = 60


class FreeSpace:
    def __init__(self, occupancy: OccupancyMap) -> None:
        self.map = occupancy
        blocked = (occupancy.cells != FREE).astype(np.int64)
        self._table = np.zeros((occupancy.rows + 1, occupancy.cols + 1), dtype=np.int64)
        self._table[1:, 1:] = blocked.cumsum(axis=0).cumsum(axis=1)

    def clear(self, x: float, y: float, margin_m: float) -> bool:
        """Whether a disc of radius margin_m at (x, y) lies on free cells only."""
        m = self.map
        res = m.resolution_m
        c0 = math.floor((x - margin_m - m.origin_x_m) / res)
        c1 = math.floor((x + margin_m - m.origin_x_m) / res)
        r0 = math.floor((y - margin_m - m.origin_y_m) / res)
        r1 = math.floor((y + margin_m - m.origin_y_m) / res)
        if c0 < 0 or r0 < 0 or c1 >= m.cols or r1 >= m.rows:
            return False
        t = self._table
        return int(t[r1 + 1, c1 + 1] - t[r0, c1 + 1] - t[r1 + 1, c0] + t[r0, c0]) == 0

    def farthest_pair(self, side_m: float, inset_m: float,
                      margin_m: float) -> tuple[tuple[float, float], tuple[float, float]] | None:
        """(T, D) positions: the two clear positions (on a grid over the arena inset by
        inset_m from the walls) farthest apart, T the one with the larger x + y; ties go to the
        first pair in grid order. None when fewer than two positions are clear."""
        half = side_m / 2 - inset_m
        if half < 0:
            return None
        axis = np.linspace(-half, half, _CANDIDATES_PER_SIDE)
        points = [(float(x), float(y)) for y in axis for x in axis
                  if self.clear(float(x), float(y), margin_m)]
        if len(points) < 2:
            return None
        xy = np.array(points)
        dist2 = ((xy[:, None, :] - xy[None, :, :]) ** 2).sum(axis=2)
        a, b = np.unravel_index(int(np.argmax(dist2)), dist2.shape)
        first, second = points[int(a)], points[int(b)]
        if sum(second) > sum(first):
            first, second = second, first
        return first, second


@functools.lru_cache(maxsize=8)
def free_space(map_path: str) -> FreeSpace:
    """The free space of a map file (cached: every arrangement of a study asks for it)."""
    return FreeSpace(load_map(map_path))
