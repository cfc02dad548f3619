"""Where every body is at one instant, in the form the sensors and the medium both need.

Positions and headings are complex numbers (x + iy, e^{i theta}): a 2D rotation or offset is
one numpy operation instead of two, which matters at a dozen robots, where every numpy call
costs more than its arithmetic. Built once per tick and shared by proximity and the medium.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, slots=True)
class Geometry:
    positions: np.ndarray  # (N,) complex, x + iy in metres
    headings: np.ndarray  # (N,) complex unit vectors e^{i theta}
    offsets: np.ndarray  # (N, N) complex: offsets[i, j] = position j - position i
    dist2: np.ndarray  # (N, N) squared centre distances, m^2; +inf on the diagonal

    @classmethod
    def of(cls, poses: np.ndarray) -> Geometry:
        """Geometry of poses (N, 3): x, y, heading per row."""
        poses = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
        positions = poses[:, 0] + 1j * poses[:, 1]
        offsets = positions[None, :] - positions[:, None]
        dist2 = offsets.real * offsets.real + offsets.imag * offsets.imag
        # No body is its own neighbour: with +inf on the diagonal every "within range" test
        # (dist2 < range^2) leaves it out without clearing it again.
        np.fill_diagonal(dist2, np.inf)
        return cls(positions, np.exp(1j * poses[:, 2]), offsets, dist2)

    @property
    def count(self) -> int:
        return int(self.positions.size)
