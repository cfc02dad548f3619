"""The example arenas of config/maps/ and placement in a map (experiment/placement.py with
experiment/freespace.py): the open map is the built-in square bit for bit (rosters and a whole
in-process trajectory), robots sit on free space only, D and T at the free corners or the
farthest free pair or named poses, and a map where they cannot be placed is a ConfigError."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from swarm_nav.core.params import ArenaParams, ControllerParams, WorldParams
from swarm_nav.core.rosmap import load_map, write_pgm
from swarm_nav.experiment.config import ConfigError, load_experiment
from swarm_nav.experiment.freespace import FreeSpace
from swarm_nav.experiment.inprocess import run_trial
from swarm_nav.experiment.placement import PlacementSpec, count_arrangements, place
from swarm_nav.experiment.sweep import trial_specs
from swarm_nav.resources import config_file

MAPS = ("open_2m", "two_rooms", "cluttered")
R = 0.037


def _free(name: str) -> FreeSpace:
    return FreeSpace(load_map(config_file(f"maps/{name}.yaml")))


@pytest.mark.parametrize("mode", ["lattice", "random"])
def test_the_open_map_places_as_the_built_in_square(mode):
    free = _free("open_2m")
    spec = PlacementSpec(mode=mode, max_arrangements=4, seed=3)
    for population in (3, 6, 12, 30):
        count = count_arrangements(spec, 2.0, population)
        assert count_arrangements(spec, 2.0, population, free) == count
        for arrangement in range(count):
            assert (place(spec, 2.0, R, population, arrangement, free)
                    == place(spec, 2.0, R, population, arrangement))


def test_the_open_map_gives_the_built_in_trajectory_bit_for_bit():
    plain = WorldParams()
    mapped = dataclasses.replace(
        plain, arena=ArenaParams(map=str(config_file("maps/open_2m.yaml"))))
    spec = PlacementSpec(seed=1)
    roster = place(spec, 2.0, R, 9, 1, _free("open_2m"))
    params = ControllerParams(algorithm="can")
    a = run_trial(plain, params, roster, seed=7, max_ticks=600)
    b = run_trial(mapped, params, roster, seed=7, max_ticks=600)
    assert a.poses.shape == b.poses.shape and a.poses.shape[0] > 100
    assert a.poses.tobytes() == b.poses.tobytes()
    assert (a.outcome, a.events) == (b.outcome, b.events)


@pytest.mark.parametrize("name", MAPS)
def test_each_example_config_loads_and_places_robots_on_free_space(name):
    experiment = load_experiment(config_file(f"maps/run_{name}.yaml"))
    free = experiment.free_space()
    specs = trial_specs(experiment)
    assert len(specs) > 0
    for spec in specs:
        for robot in spec.roster:
            assert free.clear(robot.pose.x_m, robot.pose.y_m, R), (spec.trial_id, robot)
    # D and T at the arena's corners: they are free in every example map.
    t, d = specs[0].roster[0].pose, specs[0].roster[1].pose
    assert (t.x_m, t.y_m, d.x_m, d.y_m) == pytest.approx((0.85, 0.85, -0.85, -0.85))


def test_obstacles_change_the_trial_in_the_cluttered_map():
    experiment = load_experiment(config_file("maps/run_cluttered.yaml"),
                                 ["algorithms=[can]", "populations=[12]"])
    spec = trial_specs(experiment)[0]
    plain = dataclasses.replace(spec.world, arena=ArenaParams(side_m=2.0))
    a = run_trial(spec.world, spec.controller, spec.roster, spec.seed, max_ticks=300)
    b = run_trial(plain, spec.controller, spec.roster, spec.seed, max_ticks=300)
    assert a.poses.tobytes() != b.poses.tobytes()


def _blocked_corners_map(tmp_path, free_box=None) -> None:
    """A 2 m map, occupied except a free band y in [-0.2, 0.2] (or free_box as cells)."""
    gray = np.zeros((100, 100), dtype=np.uint8)
    if free_box is None:
        gray[40:60, :] = 254
    else:
        r0, r1, c0, c1 = free_box
        gray[r0:r1, c0:c1] = 254
    write_pgm(tmp_path / "m.pgm", gray)
    (tmp_path / "m.yaml").write_text("image: m.pgm\nresolution: 0.02\n"
                                     "origin: [-1.0, -1.0, 0.0]\n")


def _experiment(tmp_path, extra="", population=4):
    path = tmp_path / "exp.yaml"
    path.write_text(f"name: m\nalgorithms: [can]\npopulations: [{population}]\n"
                    "arena:\n  map: m.yaml\n" + extra)
    return load_experiment(path)


def test_d_and_t_go_to_the_farthest_free_pair_when_the_corners_are_not_free(tmp_path):
    _blocked_corners_map(tmp_path)
    experiment = _experiment(tmp_path)
    roster = trial_specs(experiment)[0].roster
    t, d = roster[0].pose, roster[1].pose
    # The band's two far ends, 0.15 m (corner_margin_m) inside the side walls.
    assert (t.x_m, d.x_m) == pytest.approx((0.85, -0.85))
    assert abs(t.y_m) < 0.2 and abs(d.y_m) < 0.2
    free = experiment.free_space()
    assert all(free.clear(r.pose.x_m, r.pose.y_m, 0.06) for r in roster)


def test_named_poses(tmp_path):
    _blocked_corners_map(tmp_path)
    experiment = _experiment(tmp_path, "placement:\n  t_pose: [0.5, 0.0, 1.0]\n"
                                       "  d_pose: [-0.5, 0.05]\n")
    roster = trial_specs(experiment)[0].roster
    assert (roster[0].pose.x_m, roster[0].pose.y_m, roster[0].pose.theta_rad) == (0.5, 0.0, 1.0)
    assert (roster[1].pose.x_m, roster[1].pose.y_m) == (-0.5, 0.05)
    with pytest.raises(ConfigError, match=r"T at \(0.500, 0.500\) is not in the map's free"):
        _experiment(tmp_path, "placement:\n  t_pose: [0.5, 0.5, 1.0]\n")


def test_a_map_without_room_for_d_and_t_names_the_problem(tmp_path):
    _blocked_corners_map(tmp_path, free_box=(48, 53, 48, 53))  # one 10 cm free patch
    with pytest.raises(ConfigError, match=r"arena.map: .*no two free positions for D and T"):
        _experiment(tmp_path)


def test_a_map_without_room_for_the_f_robots_names_the_problem(tmp_path):
    _blocked_corners_map(tmp_path, free_box=(45, 55, 0, 100))  # a 20 cm corridor
    _experiment(tmp_path, population=6)  # room for six
    with pytest.raises(ConfigError, match="free space holds no lattice of 59 sites"):
        _experiment(tmp_path, population=60)
    with pytest.raises(ConfigError, match=r"cannot fit 58 F-robots .*in the map's free space"):
        _experiment(tmp_path, "placement:\n  mode: random\n", population=60)
