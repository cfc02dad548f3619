"""Where every body is at one instant, in the form the sensors and the medium both need.

Positions and headings are complex numbers (x + iy, e^{i theta}): a 2D rotation or offset is
one numpy operation instead of two, which matters at a dozen robots, where every numpy call
costs more than its arithmetic. Built once per tick and shared by proximity and the medium.

Two forms, the same numbers. Every sensor and the medium only ever look at pairs of bodies
closer than a fixed reach (IR range plus a radius, proximity range plus two radii), so:
- dense (small swarms, up to DENSE_MAX_BODIES): every offset and squared distance as (N, N)
  arrays. At a dozen robots a few whole-matrix numpy calls beat any bookkeeping; the consumers'
  dense code is the original one, the reference.
- sparse (large swarms): a uniform cell list (cells one cutoff wide, each body's own cell and
  its eight neighbours) finds the pairs within `cutoff_m`, so a tick costs about linearly in
  the bodies at constant density instead of quadratically. The pairs come sorted by (i, j),
  the row-major order of the dense form's nonzero(), and each offset and squared distance is
  computed by the same IEEE operations as the dense form's entry: every consumer gets the same
  values in the same order, bit for bit (tests/unit/test_world_spatial.py checks it).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from swarm_nav.core import libm

# Above this many bodies the sparse form is used (measured: the cell list costs about 0.1 ms
# of numpy calls, the dense form's (N, N) arrays grow past that around 60-100 bodies).
DENSE_MAX_BODIES = 64
# Cells are a hair wider than the cutoff: a pair exactly `cutoff` apart must never fall two
# cells apart through rounding in the cell index.
_CELL_SLACK = 1.0 + 1e-9


@dataclass(frozen=True, slots=True)
class Pairs:
    """Ordered pairs (i, j), i != j, closer than a cutoff, sorted by (i, j)."""

    i: np.ndarray  # (P,) intp
    j: np.ndarray  # (P,) intp
    offsets: np.ndarray  # (P,) complex: position j - position i
    dist2: np.ndarray  # (P,) squared centre distances

    def within(self, radius_m: float, strict: bool = False) -> Pairs:
        """The pairs with dist2 < radius^2 (strict) or <= radius^2."""
        r2 = radius_m * radius_m
        keep = self.dist2 < r2 if strict else self.dist2 <= r2
        return Pairs(self.i[keep], self.j[keep], self.offsets[keep], self.dist2[keep])

    def row_starts(self, count: int) -> np.ndarray:
        """(count + 1,) CSR row pointers: body i's pairs are [starts[i], starts[i + 1])."""
        starts = np.zeros(count + 1, dtype=np.intp)
        np.cumsum(np.bincount(self.i, minlength=count), out=starts[1:])
        return starts


@dataclass(frozen=True, slots=True)
class Geometry:
    positions: np.ndarray  # (N,) complex, x + iy in metres
    headings: np.ndarray  # (N,) complex unit vectors e^{i theta}
    # Dense form only (None in the sparse form):
    offsets: np.ndarray | None = None  # (N, N) complex: offsets[i, j] = position j - position i
    dist2: np.ndarray | None = None  # (N, N) squared centre distances, m^2; +inf on the diagonal
    # Sparse form only: the pairs within cutoff_m.
    cutoff_m: float = np.inf
    _pairs: Pairs | None = field(default=None, repr=False)

    @classmethod
    def of(cls, poses: np.ndarray, cutoff_m: float | None = None,
           dense: bool | None = None) -> Geometry:
        """Geometry of poses (N, 3): x, y, heading per row.

        cutoff_m: the largest distance any consumer asks pairs for (required for the sparse
        form). dense: force a form; by default dense up to DENSE_MAX_BODIES bodies or when no
        cutoff is given.
        """
        poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
        positions = libm.complex_of(poses[:, 0], poses[:, 1])
        headings = libm.cis(poses[:, 2])
        if dense is None:
            dense = cutoff_m is None or positions.size <= DENSE_MAX_BODIES
        if dense:
            offsets = positions[None, :] - positions[:, None]
            dist2 = offsets.real * offsets.real + offsets.imag * offsets.imag
            # No body is its own neighbour: with +inf on the diagonal every "within range"
            # test (dist2 < range^2) leaves it out without clearing it again. (What
            # np.fill_diagonal does, without its Python wrapper's checks.)
            dist2.flat[:: positions.size + 1] = np.inf
            return cls(positions, headings, offsets, dist2)
        if cutoff_m is None or not cutoff_m > 0.0:
            raise ValueError("the sparse geometry needs a positive cutoff_m")
        return cls(positions, headings, cutoff_m=float(cutoff_m),
                   _pairs=_cell_list_pairs(positions, float(cutoff_m)))

    @property
    def count(self) -> int:
        return int(self.positions.size)

    @property
    def dense(self) -> bool:
        return self.dist2 is not None

    def pairs(self, radius_m: float, strict: bool = False) -> Pairs:
        """Pairs closer than radius_m (dist2 < r^2 when strict, else <=), sorted by (i, j)."""
        if self.dist2 is not None:
            r2 = radius_m * radius_m
            i, j = (self.dist2 < r2 if strict else self.dist2 <= r2).nonzero()
            return Pairs(i, j, self.offsets[i, j], self.dist2[i, j])
        if radius_m > self.cutoff_m:
            raise ValueError(f"pairs within {radius_m} m asked of a geometry built for "
                             f"{self.cutoff_m} m")
        return self._pairs.within(radius_m, strict)


def _cell_list_pairs(positions: np.ndarray, cutoff_m: float) -> Pairs:
    """All ordered pairs closer than cutoff_m (dist2 <= cutoff^2), through a uniform cell list.

    Bodies are sorted by cell; for each of the nine neighbouring cell offsets every body looks
    up the run of bodies in that cell (searchsorted on the sorted cell keys), and the runs are
    expanded into candidate pairs with a few vectorised index operations.
    """
    n = positions.size
    cell = cutoff_m * _CELL_SLACK
    x, y = positions.real, positions.imag
    cx = np.floor((x - x.min()) / cell).astype(np.intp)
    cy = np.floor((y - y.min()) / cell).astype(np.intp)
    # A margin column and row on each side: every neighbour key of a body is a valid cell.
    rows = int(cy.max()) + 3
    cells = (int(cx.max()) + 3) * rows
    key = (cx + 1) * rows + (cy + 1)
    order = np.argsort(key, kind="stable")  # bodies by cell
    in_cell = np.bincount(key, minlength=cells)
    cell_start = np.cumsum(in_cell) - in_cell
    firsts, seconds = [], []
    body = np.arange(n)
    for dx in (-1, 0, 1):
        for dy in (-1, 0, 1):
            neighbour = key + (dx * rows + dy)
            count = in_cell[neighbour]
            total = int(count.sum())
            if total == 0:
                continue
            run_begin = np.cumsum(count) - count
            flat = np.repeat(cell_start[neighbour] - run_begin, count) + np.arange(total)
            firsts.append(np.repeat(body, count))
            seconds.append(order[flat])
    i = np.concatenate(firsts)
    j = np.concatenate(seconds)
    offsets = positions[j] - positions[i]
    dist2 = offsets.real * offsets.real + offsets.imag * offsets.imag
    keep = (dist2 <= cutoff_m * cutoff_m) & (i != j)
    i, j, offsets, dist2 = i[keep], j[keep], offsets[keep], dist2[keep]
    by_row = np.argsort(i * n + j)  # unique keys: the (i, j) order of the dense nonzero()
    return Pairs(i[by_row].astype(np.intp), j[by_row].astype(np.intp), offsets[by_row],
                 dist2[by_row])
