"""Static obstacles of a map (core/rosmap.py): axis-aligned boxes that the proximity rays and the
IR line of sight see, in the same numpy-batch style as the walls and the discs.

The boxes are the map's occupied cells merged into rectangles (OccupancyMap.boxes). Each query
first keeps the (robot, box) pairs within reach (the closest point of a box to a robot's
centre), so a tick costs in the pairs near each other, not robots x boxes x rays. With no boxes
nothing is computed and nothing changes (the world without a map is the world it always was).
"""

from __future__ import annotations

import numpy as np


class Obstacles:
    """Boxes (B, 4) x0, y0, x1, y1 (x0 < x1, y0 < y1)."""

    def __init__(self, boxes: np.ndarray) -> None:
        boxes = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
        self.boxes = boxes
        self._x0, self._y0, self._x1, self._y1 = (boxes[:, k].copy() for k in range(4))

    @property
    def count(self) -> int:
        return int(self.boxes.shape[0])

    def __bool__(self) -> bool:
        return self.count > 0

    def distance_to(self, positions: np.ndarray) -> np.ndarray:
        """(N, B) distances from points (complex) to each box (0 inside)."""
        x = positions.real[:, None]
        y = positions.imag[:, None]
        dx = np.maximum(np.maximum(self._x0 - x, x - self._x1), 0.0)
        dy = np.maximum(np.maximum(self._y0 - y, y - self._y1), 0.0)
        return np.hypot(dx, dy)

    def near(self, positions: np.ndarray, reach_m: float) -> tuple[np.ndarray, np.ndarray]:
        """(robot index, box index) of every box within reach_m of a point, row-major."""
        return (self.distance_to(positions) <= reach_m).nonzero()

    def ray_distances(self, origins: np.ndarray, directions: np.ndarray,
                      robots: np.ndarray, boxes: np.ndarray) -> np.ndarray:
        """(P, K) distance along the rays (origins, unit directions: (N, K) complex) of robot
        robots[p] to box boxes[p]; inf where a ray misses it, 0 from inside it (slab method)."""
        o = origins[robots]
        d = directions[robots]
        ox, oy, dx, dy = o.real, o.imag, d.real, d.imag
        x0, x1 = self._x0[boxes][:, None], self._x1[boxes][:, None]
        y0, y1 = self._y0[boxes][:, None], self._y1[boxes][:, None]
        with np.errstate(divide="ignore", invalid="ignore"):
            ax, bx = (x0 - ox) / dx, (x1 - ox) / dx
            ay, by = (y0 - oy) / dy, (y1 - oy) / dy
        # fmin/fmax drop the NaN of a ray along a box face (0/0): that axis then bounds nothing.
        t_near = np.fmax(np.fmin(ax, bx), np.fmin(ay, by))
        t_far = np.fmin(np.fmax(ax, bx), np.fmax(ay, by))
        # A ray parallel to an axis outside the slab: both of that axis' t are +-inf alike.
        outside_x = (dx == 0.0) & ((ox < x0) | (ox > x1))
        outside_y = (dy == 0.0) & ((oy < y0) | (oy > y1))
        hit = (t_far >= np.maximum(t_near, 0.0)) & ~outside_x & ~outside_y
        return np.where(hit, np.maximum(t_near, 0.0), np.inf)

    def nearest_along_rays(self, positions: np.ndarray, origins: np.ndarray,
                           directions: np.ndarray, reach_m: float) -> np.ndarray:
        """(N, K) the nearest box along each ray (inf where none within reach)."""
        out = np.full(origins.shape, np.inf)
        robots, boxes = self.near(positions, reach_m)
        if robots.size:
            np.minimum.at(out, robots, self.ray_distances(origins, directions, robots, boxes))
        return out

    def blocks(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """(P,) whether a box cuts the segment from a[p] to b[p] (complex points)."""
        blocked = np.zeros(a.shape, dtype=bool)
        if a.size == 0 or not self.count:
            return blocked
        seg = b - a
        # Boxes whose bounding box meets the segment's: the only candidates.
        lo_x = np.minimum(a.real, b.real)[:, None]
        hi_x = np.maximum(a.real, b.real)[:, None]
        lo_y = np.minimum(a.imag, b.imag)[:, None]
        hi_y = np.maximum(a.imag, b.imag)[:, None]
        pair, box = ((self._x0 <= hi_x) & (self._x1 >= lo_x)
                     & (self._y0 <= hi_y) & (self._y1 >= lo_y)).nonzero()
        if pair.size == 0:
            return blocked
        ox, oy = a.real[pair], a.imag[pair]
        dx, dy = seg.real[pair], seg.imag[pair]
        x0, x1, y0, y1 = self._x0[box], self._x1[box], self._y0[box], self._y1[box]
        with np.errstate(divide="ignore", invalid="ignore"):
            ax, bx = (x0 - ox) / dx, (x1 - ox) / dx
            ay, by = (y0 - oy) / dy, (y1 - oy) / dy
        t_near = np.fmax(np.fmin(ax, bx), np.fmin(ay, by))
        t_far = np.fmin(np.fmax(ax, bx), np.fmax(ay, by))
        outside = (((dx == 0.0) & ((ox < x0) | (ox > x1)))
                   | ((dy == 0.0) & ((oy < y0) | (oy > y1))))
        # The segment is t in [0, 1]; touching a box's corner or face counts as cut.
        hit = (t_far >= np.maximum(t_near, 0.0)) & (t_near <= 1.0) & ~outside
        blocked[pair[hit]] = True
        return blocked
