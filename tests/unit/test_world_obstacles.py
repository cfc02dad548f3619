"""A map's obstacles in the world (world/obstacles.py): they stop robots, the proximity rays
read them, they cut the IR line of sight; the ray and segment tests against pymunk's own."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pymunk
import pytest

from swarm_nav.core.params import ArenaParams, WorldParams
from swarm_nav.core.rosmap import write_pgm
from swarm_nav.core.types import NavPayload, Pose2D, RobotSpec, Role, VelocityCommand
from swarm_nav.world.obstacles import Obstacles
from swarm_nav.world.world import World

PARAMS = WorldParams()
R = PARAMS.robot.radius_m
RES = 0.02


def wall_map(tmp_path) -> str:
    """The 2 m arena with a wall x in [0, 0.04), y in [-0.5, 0.5)."""
    gray = np.full((100, 100), 254, dtype=np.uint8)
    rows = slice(100 - 75, 100 - 25)  # image rows top down: y from 0.5 down to -0.5
    gray[rows, 50:52] = 0
    write_pgm(tmp_path / "wall.pgm", gray)
    path = tmp_path / "wall.yaml"
    path.write_text("image: wall.pgm\nresolution: 0.02\norigin: [-1.0, -1.0, 0.0]\n"
                    "occupied_thresh: 0.65\nfree_thresh: 0.196\nnegate: 0\n")
    return str(path)


def params_with(map_path: str) -> WorldParams:
    return dataclasses.replace(PARAMS, arena=ArenaParams(map=map_path))


def roster(t, d, *f):
    specs = [RobotSpec(0, Role.T, Pose2D(*t)), RobotSpec(1, Role.D, Pose2D(*d))]
    specs += [RobotSpec(2 + k, Role.F, Pose2D(*p)) for k, p in enumerate(f)]
    return specs


def msg(rid):
    return NavPayload(rid, Role.F, 0, True, 2, 0, 0.4)


def heard(params, specs):
    world = World(params, specs, seed=1)
    world.step({}, {s.robot_id: msg(s.robot_id) for s in specs})
    return {rid: sorted(r.payload.sender_id for r in f.receptions)
            for rid, f in world.sense().items()}


def test_the_wall_cuts_the_line_of_sight(tmp_path):
    across = roster((0.9, 0.9, 0.0), (-0.15, 0.0, 0.0), (0.19, 0.0, 0.0))  # 0.34 m apart
    above = roster((0.9, 0.9, 0.0), (-0.15, 0.7, 0.0), (0.19, 0.7, 0.0))
    with_map = params_with(wall_map(tmp_path))
    assert heard(PARAMS, across)[1] == [2]
    assert heard(with_map, across)[1] == []
    assert heard(with_map, across)[2] == []
    assert heard(with_map, above)[1] == [2] == heard(PARAMS, above)[1]


def test_proximity_reads_the_obstacle(tmp_path):
    # Sensor 7 points 17 degrees left of the heading: turn the robot so it points along +x.
    angle = math.radians(PARAMS.proximity.angles_deg[7])
    specs = roster((0.9, 0.9, 0.0), (-0.06, 0.1, -angle))
    open_frame = World(PARAMS, specs, seed=1).sense()[1]
    frame = World(params_with(wall_map(tmp_path)), specs, seed=1).sense()[1]
    assert open_frame.proximity_m[7] == PARAMS.proximity.range_m
    assert frame.proximity_m[7] == pytest.approx(0.06 - R, abs=1e-12)


def test_a_robot_driven_into_the_obstacle_stops_at_it(tmp_path):
    specs = roster((0.9, 0.9, 0.0), (-0.2, 0.1, 0.0))
    ends = {}
    for name, params in (("open", PARAMS), ("map", params_with(wall_map(tmp_path)))):
        world = World(params, specs, seed=1)
        for _ in range(60):  # 3 s at 0.128 m/s: 0.38 m, past the wall's face 0.2 m ahead
            world.advance({1: VelocityCommand(0.2, 0.0)}, {})
        ends[name] = world.poses()[1, 0]
    assert ends["open"] > 0.1
    assert -R - 0.002 < ends["map"] <= -R + 0.002


def test_a_robot_placed_on_an_obstacle_is_refused(tmp_path):
    with pytest.raises(ValueError, match=r"robot 2 at .* overlaps an obstacle"):
        World(params_with(wall_map(tmp_path)),
              roster((0.9, 0.9, 0.0), (-0.5, 0.0, 0.0), (0.03, 0.0, 0.0)), seed=1)


def _pymunk_space(boxes):
    space = pymunk.Space()
    for x0, y0, x1, y1 in boxes:
        space.add(pymunk.Poly(space.static_body, [(x0, y0), (x1, y0), (x1, y1), (x0, y1)]))
    return space


def test_ray_and_segment_tests_agree_with_pymunk():
    rng = np.random.default_rng(29)
    corner = rng.uniform(-1, 1, size=(30, 2))
    size = rng.uniform(0.02, 0.3, size=(30, 2))
    boxes = np.hstack([corner, corner + size])
    obstacles = Obstacles(boxes)
    space = _pymunk_space(boxes.tolist())
    starts = rng.uniform(-1.2, 1.2, size=200) + 1j * rng.uniform(-1.2, 1.2, size=200)
    # Axis-parallel directions too: the slab method's division by zero.
    angles = np.concatenate([rng.uniform(-math.pi, math.pi, 150),
                             np.repeat([0.0, math.pi / 2, math.pi, -math.pi / 2], 13)[:50]])
    dirs = np.exp(1j * angles)
    reach = 0.5
    inside = obstacles.distance_to(starts).min(axis=1) == 0.0
    ray = obstacles.nearest_along_rays(starts, starts[:, None], dirs[:, None], 10.0)[:, 0]
    ends = starts + reach * dirs
    blocked = obstacles.blocks(starts, ends)
    checked = 0
    for k in np.flatnonzero(~inside):
        a, b = starts[k], starts[k] + 10.0 * dirs[k]
        hit = space.segment_query_first((a.real, a.imag), (b.real, b.imag), 0.0,
                                        pymunk.ShapeFilter())
        expected = math.inf if hit is None else hit.alpha * 10.0
        assert ray[k] == pytest.approx(expected, abs=1e-9), k
        assert blocked[k] == (expected <= reach), k
        checked += 1
    assert checked > 100 and np.isfinite(ray).sum() > 30 and blocked.sum() > 10
