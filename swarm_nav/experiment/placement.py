"""Initial placements of the paper's protocol (Section 3.1).

D and T sit at the worst-case positions, opposite corners of the arena; the F-robots are spread
uniformly over it. "Uniformly" is made concrete in two ways:

- `lattice` (the paper's "every arrangement"): the arena is cut into a grid of equal cells; the
  two corner cells hold D and T, every other cell is a site, and an arrangement is one choice of
  which sites hold the F-robots. The grid is the smallest near-square one with at least
  `population + 1` cells, so at least one site stays empty and there are several arrangements;
  they are enumerated in a fixed order (itertools.combinations) and, when there are more than
  `max_arrangements`, that many are taken evenly spaced through the enumeration.
- `random`: F-robots at independent uniform positions (rejection sampling keeps them clear of
  each other and of the walls), one arrangement per index, reproducible from the seed.

With a map (arena.map, experiment/freespace.py) every robot sits on free cells: D and T at the
corners as above when both are free, else at the farthest-apart pair of free positions (or at
the poses the config names: `t_pose`, `d_pose`); the lattice keeps only its free sites and
grows until there are enough, the random draws are rejected off free space too. A map whose free
space is the whole arena gives the placements without it, bit for bit.

Headings (D's too) are uniform random, drawn from the placement seed, so an arrangement is the same
for every algorithm (common random numbers make the comparison sharper).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from swarm_nav.core.seeding import placement_rng
from swarm_nav.core.types import Pose2D, RobotSpec, Role
from swarm_nav.experiment.freespace import FreeSpace

T_ID, D_ID = 0, 1  # F-robots are 2 .. population-1


@dataclass(frozen=True, slots=True)
class PlacementSpec:
    mode: str = "lattice"  # lattice | random
    corner_margin_m: float = 0.15  # D and T centres this far from both walls of their corner
    wall_margin_m: float = 0.06  # F centres at least this far from the walls
    max_arrangements: int = 4
    seed: int = 0
    t_pose: tuple[float, float, float] | None = None  # named T pose (x, y, heading), maps only
    d_pose: tuple[float, float] | None = None  # named D position (its heading stays random)


class PlacementError(ValueError):
    pass


def grid_shape(cells_needed: int) -> tuple[int, int]:
    cols = math.ceil(math.sqrt(cells_needed))
    rows = math.ceil(cells_needed / cols)
    return rows, cols


def corner_poses(side_m: float, margin_m: float, d_heading_rad: float) -> tuple[Pose2D, Pose2D]:
    """(T, D): T at the top-right corner, D at the bottom-left.

    D's heading is drawn at random like everyone's: facing T from the start would hand D the
    answer before any message was exchanged."""
    c = side_m / 2 - margin_m
    return Pose2D(c, c, math.pi + math.pi / 4), Pose2D(-c, -c, d_heading_rad)


def lattice_sites(side_m: float, population: int) -> list[tuple[float, float]]:
    rows, cols = grid_shape(population + 1)
    dx, dy = side_m / cols, side_m / rows
    sites = []
    for r in range(rows):
        for c in range(cols):
            if (r, c) in ((0, 0), (rows - 1, cols - 1)):
                continue  # D's and T's cells
            sites.append((-side_m / 2 + (c + 0.5) * dx, -side_m / 2 + (r + 0.5) * dy))
    return sites


def count_arrangements(spec: PlacementSpec, side_m: float, population: int,
                       free: FreeSpace | None = None) -> int:
    if spec.mode == "random":
        return spec.max_arrangements
    if free is None:
        n_sites = len(lattice_sites(side_m, population))
    else:
        t_pose, d_pose = _map_corners(spec, side_m, free, 0.0)
        n_sites = len(free_lattice_sites(spec, side_m, population, free, t_pose, d_pose))
    return min(math.comb(n_sites, population - 2), spec.max_arrangements)


def _map_corners(spec: PlacementSpec, side_m: float, free: FreeSpace,
                 d_heading: float) -> tuple[Pose2D, Pose2D]:
    """(T, D) in a map: the named poses, else the corners when both are free, else the
    farthest-apart pair of free positions."""
    t_pose, d_pose = corner_poses(side_m, spec.corner_margin_m, d_heading)
    margin = spec.wall_margin_m
    if spec.t_pose is not None:
        t_pose = Pose2D(*(float(v) for v in spec.t_pose))
    if spec.d_pose is not None:
        d_pose = Pose2D(float(spec.d_pose[0]), float(spec.d_pose[1]), d_heading)
    if spec.t_pose is None and spec.d_pose is None and not (
            free.clear(t_pose.x_m, t_pose.y_m, margin)
            and free.clear(d_pose.x_m, d_pose.y_m, margin)):
        pair = free.farthest_pair(side_m, spec.corner_margin_m, margin)
        if pair is None:
            raise PlacementError("the map has no two free positions for D and T (each needs "
                                 f"a free disc of {margin} m, placement.wall_margin_m)")
        (tx, ty), (dx, dy) = pair
        t_pose = Pose2D(tx, ty, math.atan2(dy - ty, dx - tx))
        d_pose = Pose2D(dx, dy, d_heading)
    for name, pose in (("T", t_pose), ("D", d_pose)):
        if not free.clear(pose.x_m, pose.y_m, margin):
            raise PlacementError(f"{name} at ({pose.x_m:.3f}, {pose.y_m:.3f}) is not in the "
                                 f"map's free space (a free disc of {margin} m)")
    return t_pose, d_pose


def free_lattice_sites(spec: PlacementSpec, side_m: float, population: int, free: FreeSpace,
                       t_pose: Pose2D, d_pose: Pose2D) -> list[tuple[float, float]]:
    """lattice_sites in a map: the sites with a free disc of wall_margin_m, D's and T's cells
    left out; the grid grows until it has at least population - 1 of them."""
    needed = population + 1
    default_corners = spec.t_pose is None and spec.d_pose is None and (t_pose, d_pose) == \
        corner_poses(side_m, spec.corner_margin_m, d_pose.theta_rad)
    while True:
        rows, cols = grid_shape(needed)
        dx, dy = side_m / cols, side_m / rows
        if default_corners:
            taken = {(0, 0), (rows - 1, cols - 1)}
        else:
            taken = {(min(max(int((p.y_m + side_m / 2) // dy), 0), rows - 1),
                      min(max(int((p.x_m + side_m / 2) // dx), 0), cols - 1))
                     for p in (t_pose, d_pose)}
        sites = []
        for r in range(rows):
            for c in range(cols):
                x, y = -side_m / 2 + (c + 0.5) * dx, -side_m / 2 + (r + 0.5) * dy
                if (r, c) not in taken and free.clear(x, y, spec.wall_margin_m):
                    sites.append((x, y))
        if len(sites) >= population - 1:
            return sites
        needed = max(needed + 1, math.ceil(needed * 1.25))
        rows, cols = grid_shape(needed)
        # A finer grid would put neighbouring sites closer than two wall margins (>= radii).
        if min(side_m / cols, side_m / rows) < 2.0 * spec.wall_margin_m:
            raise PlacementError(f"the map's free space holds no lattice of {population - 1} "
                                 f"sites (free sites {len(sites)}, cells at least "
                                 f"{2.0 * spec.wall_margin_m:g} m wide)")


def _lattice_choice(n_sites: int, n_f: int, index: int, wanted: int) -> tuple[int, ...]:
    total = math.comb(n_sites, n_f)
    # Evenly spaced ranks through the enumeration; rank 0 is always included.
    rank = (index * total) // wanted
    return _combination_at(n_sites, n_f, rank)


def _combination_at(n: int, k: int, rank: int) -> tuple[int, ...]:
    """The rank-th k-combination of range(n) in itertools.combinations order, without walking
    the enumeration (the combinatorial number system): the same tuple as
    next(islice(combinations(range(n), k), rank, None)), in O(n) steps instead of O(rank),
    which for hundreds of robots is astronomically many."""
    chosen = []
    x = 0
    for slot in range(k):
        while True:
            # How many combinations put x in this slot (the rest chosen from above x).
            starting_here = math.comb(n - x - 1, k - slot - 1)
            if rank < starting_here:
                break
            rank -= starting_here
            x += 1
        chosen.append(x)
        x += 1
    return tuple(chosen)


class _Grid:
    """Points in square cells `cell_m` wide: the points that can lie closer than cell_m to a
    point are in its own cell or the eight around it."""

    def __init__(self, cell_m: float) -> None:
        self._cell = cell_m
        self._cells: dict[tuple[int, int], list[int]] = {}
        self.points: list[tuple[float, float]] = []

    def _key(self, x: float, y: float) -> tuple[int, int]:
        return math.floor(x / self._cell), math.floor(y / self._cell)

    def add(self, x: float, y: float) -> None:
        self._cells.setdefault(self._key(x, y), []).append(len(self.points))
        self.points.append((x, y))

    def near(self, x: float, y: float) -> list[int]:
        """Indices of the points in the 3 x 3 cells around (x, y), ascending."""
        cx, cy = self._key(x, y)
        found = []
        for dx in (-1, 0, 1):
            for dy in (-1, 0, 1):
                found += self._cells.get((cx + dx, cy + dy), ())
        return sorted(found)


def place(
    spec: PlacementSpec, side_m: float, radius_m: float, population: int, arrangement: int,
    free: FreeSpace | None = None,
) -> tuple[RobotSpec, ...]:
    """The roster of one arrangement: T is robot 0, D robot 1, F-robots 2 and up; only on the
    free space of a map when `free` is given."""
    if population < 2:
        raise PlacementError(f"population {population}: needs at least a T and a D robot")
    n_f = population - 2
    wanted = count_arrangements(spec, side_m, population, free)
    if not 0 <= arrangement < wanted:
        raise PlacementError(f"arrangement {arrangement} not in 0..{wanted - 1}")
    if spec.corner_margin_m < radius_m or spec.wall_margin_m < radius_m:
        raise PlacementError("margins must be at least the robot radius")
    rng = placement_rng(spec.seed * 1_000_003 + population * 1009 + arrangement)
    d_heading = float(rng.uniform(-math.pi, math.pi))
    if free is None:
        t_pose, d_pose = corner_poses(side_m, spec.corner_margin_m, d_heading)
    else:
        t_pose, d_pose = _map_corners(spec, side_m, free, d_heading)
    if spec.mode == "lattice":
        if free is None:
            sites = lattice_sites(side_m, population)
        else:
            sites = free_lattice_sites(spec, side_m, population, free, t_pose, d_pose)
        chosen = [sites[i] for i in _lattice_choice(len(sites), n_f, arrangement, wanted)]
    elif spec.mode == "random":
        chosen = _random_sites(rng, side_m, radius_m, spec.wall_margin_m, n_f,
                               [(t_pose.x_m, t_pose.y_m), (d_pose.x_m, d_pose.y_m)], free)
    else:
        raise PlacementError(f"placement mode {spec.mode!r}; allowed: lattice, random")
    headings = rng.uniform(-math.pi, math.pi, size=n_f)
    roster = [RobotSpec(T_ID, Role.T, t_pose), RobotSpec(D_ID, Role.D, d_pose)]
    for k, ((x, y), th) in enumerate(zip(chosen, headings, strict=True)):
        roster.append(RobotSpec(2 + k, Role.F, Pose2D(float(x), float(y), float(th))))
    _check_clear(roster, side_m, radius_m)
    return tuple(roster)


def _random_sites(rng: np.random.Generator, side_m: float, radius_m: float, margin_m: float,
                  n: int, taken: list[tuple[float, float]],
                  free: FreeSpace | None = None) -> list[tuple[float, float]]:
    half = side_m / 2 - margin_m
    clearance = 2 * radius_m + 0.01
    # Only sites in the neighbouring cells can be closer than the clearance: the same test
    # against every site placed so far, the same draws, in time linear in the robots.
    grid = _Grid(clearance * (1.0 + 1e-9))
    for a, b in taken:
        grid.add(a, b)
    for _ in range(n):
        for _attempt in range(10_000):
            x, y = rng.uniform(-half, half, size=2)
            points = grid.points
            if all(math.hypot(x - points[k][0], y - points[k][1]) >= clearance
                   for k in grid.near(x, y)) and (
                       free is None or free.clear(float(x), float(y), margin_m)):
                grid.add(float(x), float(y))
                break
        else:
            where = " (in the map's free space)" if free is not None else ""
            raise PlacementError(f"cannot fit {n} F-robots in a {side_m} m arena{where}")
    return grid.points[len(taken):]


def _check_clear(roster: list[RobotSpec], side_m: float, radius_m: float) -> None:
    half = side_m / 2
    for r in roster:
        if abs(r.pose.x_m) > half - radius_m or abs(r.pose.y_m) > half - radius_m:
            raise PlacementError(f"robot {r.robot_id} does not fit inside the arena")
    grid = _Grid(2 * radius_m * (1.0 + 1e-9))
    overlaps = []
    for b, r in enumerate(roster):
        x, y = r.pose.x_m, r.pose.y_m
        for a in grid.near(x, y):
            ax, ay = grid.points[a]
            if math.hypot(ax - x, ay - y) < 2 * radius_m:
                overlaps.append((a, b))
        grid.add(x, y)
    if overlaps:
        a, b = min(overlaps)  # the first pair in itertools.combinations order
        raise PlacementError(
            f"robots {roster[a].robot_id} and {roster[b].robot_id} overlap: arena too small for "
            f"{len(roster)} robots")
