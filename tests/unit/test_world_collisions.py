"""Contacts: robots driven into each other or into walls stall there, never pass through.

Tolerance: discs may overlap by at most 2 mm (2r - 2 mm between centres) and a body may reach
at most 2 mm beyond a wall's inner face, checked at every tick of a long push.
"""

from __future__ import annotations

import itertools
import math

import pytest

from swarm_nav.core.params import WorldParams
from swarm_nav.core.types import Pose2D, RobotSpec, Role, VelocityCommand
from swarm_nav.world.world import World

PARAMS = WorldParams()
R = PARAMS.robot.radius_m
HALF = PARAMS.arena.side_m / 2
TOL = 0.002
FULL = VelocityCommand(1.0, 0.0)  # clamped to the top speed


def poses(world: World) -> dict[int, Pose2D]:
    return {r.robot_id: r.pose for r in world.snapshot().robots}


def centre_gap(a: Pose2D, b: Pose2D) -> float:
    return math.hypot(a.x_m - b.x_m, a.y_m - b.y_m)


def worst_wall_excess(p: Pose2D) -> float:
    """How far the disc reaches beyond the nearest wall face (negative: clear of it)."""
    return max(abs(p.x_m), abs(p.y_m)) + R - HALF


def test_head_on_robots_stall_against_each_other() -> None:
    roster = [
        RobotSpec(0, Role.T, Pose2D(0.9, 0.9, 0.0)),
        RobotSpec(1, Role.D, Pose2D(-0.15, 0.0, 0.0)),
        RobotSpec(2, Role.F, Pose2D(0.15, 0.0, math.pi)),
    ]
    world = World(PARAMS, roster, seed=1)
    closest = math.inf
    for _ in range(150):  # 15 s of pushing at full motor force
        world.step({1: FULL, 2: FULL}, {})
        p = poses(world)
        closest = min(closest, centre_gap(p[1], p[2]))
    assert closest >= 2 * R - TOL
    final = poses(world)
    assert centre_gap(final[1], final[2]) <= 2 * R + 0.001  # they are in contact, pushing
    # Equal and opposite pushes: neither wins, the pair stays near where they met.
    assert abs(final[1].x_m + final[2].x_m) / 2 < 0.005


@pytest.mark.parametrize("heading_deg", [0.0, 30.0, 80.0])
def test_robot_driven_into_a_wall_stays_inside(heading_deg: float) -> None:
    roster = [
        RobotSpec(0, Role.T, Pose2D(-0.9, -0.9, 0.0)),
        RobotSpec(1, Role.D, Pose2D(0.8, 0.0, math.radians(heading_deg))),
    ]
    world = World(PARAMS, roster, seed=1)
    worst = -math.inf
    for _ in range(200):
        world.step({1: FULL}, {})
        worst = max(worst, worst_wall_excess(poses(world)[1]))
    assert worst <= TOL
    assert worst >= -0.001  # it did reach the wall and pressed on it


def test_robot_driven_into_a_corner_stays_inside() -> None:
    roster = [
        RobotSpec(0, Role.T, Pose2D(-0.9, -0.9, 0.0)),
        RobotSpec(1, Role.D, Pose2D(0.7, 0.7, math.pi / 4)),
    ]
    world = World(PARAMS, roster, seed=1)
    for _ in range(150):
        world.step({1: FULL}, {})
        p = poses(world)[1]
        assert p.x_m + R <= HALF + TOL
        assert p.y_m + R <= HALF + TOL


@pytest.mark.parametrize("count", [3, 9])
def test_pile_up_against_a_wall_keeps_every_disc_apart_and_inside(count: int) -> None:
    # A row of robots pushed toward the +x wall: the front one is squeezed between the wall
    # and every pusher behind it, the hardest case for the contact solver.
    movers = range(1, count + 1)
    roster = [RobotSpec(0, Role.T, Pose2D(-0.9, -0.9, 0.0))] + [
        RobotSpec(i, Role.D if i == 1 else Role.F, Pose2D(0.85 - 0.08 * (i - 1), 0.0, 0.0))
        for i in movers
    ]
    world = World(PARAMS, roster, seed=1)
    for _ in range(200):
        world.step({i: FULL for i in movers}, {})
        p = poses(world)
        for a, b in itertools.combinations(movers, 2):
            assert centre_gap(p[a], p[b]) >= 2 * R - TOL
        assert all(worst_wall_excess(p[i]) <= TOL for i in movers)


def test_robot_pushing_the_target_cannot_move_it_or_enter_it() -> None:
    roster = [
        RobotSpec(0, Role.T, Pose2D(0.0, 0.0, 0.0)),
        RobotSpec(1, Role.D, Pose2D(-0.2, 0.01, 0.0)),
        RobotSpec(2, Role.F, Pose2D(0.2, -0.01, math.pi)),
    ]
    world = World(PARAMS, roster, seed=1)
    start = poses(world)[0]
    for _ in range(150):
        world.step({1: FULL, 2: FULL}, {})
        p = poses(world)
        assert p[0] == start
        assert centre_gap(p[0], p[1]) >= 2 * R - TOL
        assert centre_gap(p[0], p[2]) >= 2 * R - TOL


def test_stopped_robot_is_shoved_by_a_pusher_but_not_entered() -> None:
    # A robot whose motors hold it still is an obstacle with finite grip: the drive's
    # max_force resists, and a pusher with the same force cannot overlap it.
    roster = [
        RobotSpec(0, Role.T, Pose2D(0.9, 0.9, 0.0)),
        RobotSpec(1, Role.D, Pose2D(-0.2, 0.0, 0.0)),
        RobotSpec(2, Role.F, Pose2D(0.0, 0.0, 0.0)),
    ]
    world = World(PARAMS, roster, seed=1)
    for _ in range(100):
        world.step({1: FULL}, {})
        p = poses(world)
        assert centre_gap(p[1], p[2]) >= 2 * R - TOL
