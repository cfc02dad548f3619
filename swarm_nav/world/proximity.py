"""The e-puck's 8 IR proximity sensors as rays, for all robots in one numpy batch.

Each ray starts on the robot's body surface and points along the sensor's direction; it reads
the distance to the nearest wall or other robot disc, or range_m when nothing is that close.
Casting the rays through pymunk (one segment query each) costs about 12 us of Python per ray;
the closed-form intersections below cost a few numpy calls for the whole swarm.
"""

from __future__ import annotations

import numpy as np

from swarm_nav.core import libm
from swarm_nav.core.params import ProximityParams
from swarm_nav.world.geometry import Geometry
from swarm_nav.world.obstacles import Obstacles


class ProximitySensors:
    """Ray caster for a square arena centred at the origin and equal discs of `radius_m`."""

    def __init__(self, params: ProximityParams, arena_side_m: float, radius_m: float,
                 obstacles: Obstacles | None = None) -> None:
        """obstacles: a map's boxes (world/obstacles.py), seen like walls; none by default."""
        self._obstacles = obstacles if obstacles else None
        self._range = float(params.range_m)
        self._noise_std = float(params.noise_std_m)
        self._half = 0.5 * float(arena_side_m)
        self._radius = float(radius_m)
        angles = np.radians(np.asarray(params.angles_deg, dtype=np.float64))
        self._sensor_dirs = libm.cis(angles)[None, :]
        # Beyond this centre distance a disc is out of reach of every ray of the other robot.
        self._reach = self._range + 2.0 * self._radius

    @property
    def reach_m(self) -> float:
        """The largest centre distance at which one robot's rays can meet another's disc."""
        return self._reach

    @property
    def range_m(self) -> float:
        return self._range

    @property
    def noisy(self) -> bool:
        """Whether read() needs normals."""
        return self._noise_std > 0.0

    def read(self, geometry: Geometry, normals: np.ndarray | None = None) -> np.ndarray:
        """(N, K) readings in metres, K = len(angles_deg), rows in the geometry's order.

        With noise_std_m > 0 and `normals` ((N, K) standard normals, the world's per robot, ray
        and tick: streams.WorldStreams.ray_normals), every ray that sees something gets
        noise_std_m times its normal, clipped to [0, range_m]; a clear ray keeps reading exactly
        range_m, because controllers take range_m to mean "nothing there" and noise on an empty
        view would fake obstacles.
        """
        return self.read_with_sources(geometry, normals)[0]

    def read_with_sources(
        self, geometry: Geometry, normals: np.ndarray | None = None,
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """read()'s readings (the same numbers, the same noise), with two arrays of ground truth
        no robot sees, for the crowding measures (world/crowding.py): the readings before noise
        and what each ray would read with the walls alone (a disc is what a ray sees where the
        first is below the second). All (N, K)."""
        directions = libm.mul(geometry.headings[:, None], self._sensor_dirs)
        wall = self._walls(geometry.positions, directions)
        if self._obstacles is not None:  # a map's obstacles count as walls
            origins = geometry.positions[:, None] + self._radius * directions
            np.minimum(wall, self._obstacles.nearest_along_rays(
                geometry.positions, origins, directions, self._range + self._radius), out=wall)
        reading = wall.copy()
        if geometry.count > 1:
            self._discs(geometry, directions, reading)
        np.minimum(reading, self._range, out=reading)
        return self._noisy(reading, normals), reading, wall

    def disc_distances(self, geometry: Geometry, i: int, j: int) -> np.ndarray:
        """(K,) distances along robot i's rays to robot j's disc (inf where a ray misses it),
        by the same arithmetic as the readings."""
        directions = libm.mul(geometry.headings[i:i + 1], self._sensor_dirs[0])
        offset = geometry.positions[j:j + 1] - geometry.positions[i:i + 1]
        return _hit_distances(*libm.mul_conj(offset, directions), self._radius)

    def _noisy(self, reading: np.ndarray, normals: np.ndarray | None) -> np.ndarray:
        if self._noise_std > 0.0 and normals is not None:
            noise = normals * self._noise_std
            hit = reading < self._range
            reading = np.where(hit, np.clip(reading + noise, 0.0, self._range), reading)
        return reading

    def _walls(self, positions: np.ndarray, directions: np.ndarray) -> np.ndarray:
        # Inside a convex box the first wall hit is the nearer of the two faces the ray heads
        # for: t = (half - o * sign(d)) / |d| along each axis, o the ray's surface origin. A
        # ray parallel to an axis divides a positive number by zero there: +inf, never hit.
        origins = positions[:, None] + self._radius * directions
        # Both axes in one pass: a complex array viewed as floats is (x, y) pairs, (N, K, 2).
        o = _as_xy(origins)
        d = _as_xy(directions)
        with np.errstate(divide="ignore"):
            t = (self._half - o * np.sign(d)) / np.abs(d)
        t = np.minimum(t[..., 0], t[..., 1])
        # A surface origin already beyond a wall (a body pressed into it) reads zero.
        return np.maximum(t, 0.0, out=t)

    def _discs(self, geometry: Geometry, directions: np.ndarray, reading: np.ndarray) -> None:
        if geometry.dense:
            near = geometry.dist2 < self._reach * self._reach
            i_idx, j_idx = near.nonzero()
            offsets = geometry.offsets[i_idx, j_idx]
        else:  # the same pairs, in the same order (geometry.py)
            pairs = geometry.pairs(self._reach, strict=True)
            i_idx, offsets = pairs.i, pairs.offsets
        if i_idx.size == 0:
            return
        # Disc j seen along ray (i, k): rotating the centre offset p_j - p_i into the ray's
        # frame (multiply by conj(d)) gives its distance along the ray (real part) and its
        # distance from the ray's line (imaginary part). The ray starts on robot i's surface,
        # so the near intersection is at  along - r - sqrt(r^2 - across^2).
        t = _hit_distances(*libm.mul_conj(offsets[:, None], directions[i_idx]), self._radius)
        # Each ray keeps the nearest of its wall and every disc it meets. (The minimum of a set
        # of numbers does not depend on the order they are taken in: none is NaN or -0.0.)
        np.minimum.at(reading, i_idx, t)


def _hit_distances(along: np.ndarray, across: np.ndarray, r: float) -> np.ndarray:
    """Distance along each ray to a disc of radius r whose centre is at (along, across) in the
    ray's frame (along the ray from the robot's centre, and across it), inf where the ray
    misses it: the near intersection at  along - r - sqrt(r^2 - across^2)."""
    half_chord2 = (r * r) - across * across
    hit = half_chord2 >= 0.0
    # (Negative where the ray's line misses the disc; r^2 - x can never be -0.0 or NaN.)
    half_chord = np.sqrt(np.maximum(half_chord2, 0.0))
    # Behind the ray when even the far intersection is; an overlapping disc reads zero.
    beyond_surface = along - r
    hit &= beyond_surface + half_chord > 0.0
    return np.where(hit, np.maximum(beyond_surface - half_chord, 0.0), np.inf)


def _as_xy(values: np.ndarray) -> np.ndarray:
    """A complex (N, K) array as an (N, K, 2) float view of its real and imaginary parts."""
    return values.view(np.float64).reshape((*values.shape, 2))
