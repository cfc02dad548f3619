"""The paper's placements: D and T in opposite corners, F-robots spread over the arena."""

from __future__ import annotations

import itertools
import math

import pytest

from swarm_nav.core.types import Role
from swarm_nav.experiment.placement import (
    PlacementError,
    PlacementSpec,
    count_arrangements,
    grid_shape,
    lattice_sites,
    place,
)

SIDE, RADIUS = 2.0, 0.037


@pytest.mark.parametrize("population", [2, 3, 5, 6, 9, 12])
@pytest.mark.parametrize("mode", ["lattice", "random"])
def test_roles_corners_and_clearance(population: int, mode: str) -> None:
    spec = PlacementSpec(mode=mode)
    for arrangement in range(count_arrangements(spec, SIDE, population)):
        roster = place(spec, SIDE, RADIUS, population, arrangement)
        roles = [r.role for r in roster]
        assert roles.count(Role.T) == 1 and roles.count(Role.D) == 1
        assert len(roster) == population
        t = next(r for r in roster if r.role == Role.T).pose
        d = next(r for r in roster if r.role == Role.D).pose
        # Opposite corners: the worst case, the whole diagonal apart.
        expected = math.sqrt(2) * (SIDE - 2 * spec.corner_margin_m)
        assert math.hypot(t.x_m - d.x_m, t.y_m - d.y_m) == pytest.approx(expected)
        assert t.x_m > 0 and t.y_m > 0 and d.x_m < 0 and d.y_m < 0
        for a, b in itertools.combinations(roster, 2):
            assert math.hypot(a.pose.x_m - b.pose.x_m, a.pose.y_m - b.pose.y_m) >= 2 * RADIUS
        for r in roster:
            assert abs(r.pose.x_m) <= SIDE / 2 - RADIUS and abs(r.pose.y_m) <= SIDE / 2 - RADIUS


def test_lattice_leaves_a_site_free_so_arrangements_differ() -> None:
    # 6 robots: a 3x3 grid, 7 sites for 4 F-robots -> C(7, 4) = 35 arrangements, 4 taken.
    assert grid_shape(7) == (3, 3)
    assert len(lattice_sites(SIDE, 6)) == 7
    spec = PlacementSpec(max_arrangements=4)
    assert count_arrangements(spec, SIDE, 6) == 4
    layouts = {tuple((r.pose.x_m, r.pose.y_m) for r in place(spec, SIDE, RADIUS, 6, a)[2:])
               for a in range(4)}
    assert len(layouts) == 4
    assert count_arrangements(PlacementSpec(max_arrangements=1000), SIDE, 6) == math.comb(7, 4)


def test_reproducible_and_seed_dependent() -> None:
    a = place(PlacementSpec(mode="random", seed=3), SIDE, RADIUS, 8, 1)
    b = place(PlacementSpec(mode="random", seed=3), SIDE, RADIUS, 8, 1)
    c = place(PlacementSpec(mode="random", seed=4), SIDE, RADIUS, 8, 1)
    assert a == b
    assert a != c


def test_impossible_placements_raise() -> None:
    with pytest.raises(PlacementError, match="at least a T and a D"):
        place(PlacementSpec(), SIDE, RADIUS, 1, 0)
    with pytest.raises(PlacementError, match="overlap"):
        place(PlacementSpec(), 0.3, RADIUS, 12, 0)
    with pytest.raises(PlacementError, match="arrangement 7"):
        place(PlacementSpec(max_arrangements=4), SIDE, RADIUS, 6, 7)
