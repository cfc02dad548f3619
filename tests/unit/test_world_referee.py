"""Referee: D touching T ends the trial in success, the sim-time limit in failure, once each."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from swarm_nav.core.params import TimingParams, WorldParams
from swarm_nav.core.types import EventKind, Pose2D, RobotSpec, Role, VelocityCommand
from swarm_nav.world.referee import Referee
from swarm_nav.world.world import World

R = 0.037
MARGIN = TimingParams().touch_margin_m
TOUCH = 2 * R + MARGIN  # centre distance at which D counts as touching T


def poses(d_distance: float) -> np.ndarray:
    """T at the origin (row 0), D `d_distance` away along a diagonal (row 1)."""
    c = d_distance / math.sqrt(2)
    return np.array([(0.0, 0.0, 0.0), (c, c, 0.0)])


def test_touch_within_the_margin_succeeds_once() -> None:
    referee = Referee(TimingParams(), R, t_index=0, d_index=1, d_robot_id=4)
    assert referee.judge(1, 0.1, poses(TOUCH + 0.001)) == ()
    (event,) = referee.judge(2, 0.2, poses(TOUCH - 0.0005))
    assert event.kind is EventKind.TARGET_REACHED
    assert (event.tick, event.sim_time_s, event.robot_id) == (2, 0.2, 4)
    assert event.ends_trial
    assert referee.judge(3, 0.3, poses(TOUCH - 0.001)) == ()
    assert referee.ended == event


def test_time_limit_times_out_once() -> None:
    timing = TimingParams(time_limit_s=2.0)  # 20 ticks of 0.1 s
    referee = Referee(timing, R, 0, 1)
    far = poses(0.5)
    assert all(referee.judge(k, k * 0.1, far) == () for k in range(1, 20))
    (event,) = referee.judge(20, 20 * 0.1, far)
    assert event.kind is EventKind.TIMEOUT
    assert event.tick == 20
    assert referee.judge(21, 2.1, far) == ()
    assert referee.judge(22, 2.2, poses(TOUCH - 0.001)) == ()  # no success after failure


def test_touch_on_the_limit_tick_counts_as_success() -> None:
    referee = Referee(TimingParams(time_limit_s=1.0), R, 0, 1)
    (event,) = referee.judge(10, 1.0, poses(TOUCH))
    assert event.kind is EventKind.TARGET_REACHED


def test_world_reports_success_when_d_drives_into_t() -> None:
    gap = 0.05  # surface to surface, D heading straight at T
    roster = [
        RobotSpec(0, Role.T, Pose2D(0.0, 0.0, 0.0)),
        RobotSpec(1, Role.D, Pose2D(2 * R + gap, 0.0, math.pi)),
    ]
    world = World(WorldParams(), roster, seed=0)
    v = 0.05
    found = []
    for _ in range(40):
        found.extend(world.step({1: VelocityCommand(v, 0.0)}, {}).events)
    (event,) = found
    assert event.kind is EventKind.TARGET_REACHED and event.robot_id == 1
    assert world.finished
    # D closes the gap minus the margin at v, starting one 10 ms substep late (latency).
    expected_s = (gap - MARGIN) / v + 0.01
    assert event.tick == math.ceil(expected_s / 0.1)  # the first tick at or after contact
    assert event.sim_time_s == pytest.approx(event.tick * 0.1)
    assert [e for e in world.events if e.ends_trial] == [event]


def test_world_times_out_at_the_limit() -> None:
    params = dataclasses.replace(
        WorldParams(), timing=dataclasses.replace(TimingParams(), time_limit_s=1.5)
    )
    roster = [
        RobotSpec(0, Role.T, Pose2D(-0.5, 0.0, 0.0)),
        RobotSpec(1, Role.D, Pose2D(0.5, 0.0, 0.0)),
    ]
    world = World(params, roster, seed=0)
    events = [e for _ in range(25) for e in world.step({}, {}).events]
    (event,) = events
    assert event.kind is EventKind.TIMEOUT
    assert event.tick == 15 and event.sim_time_s == pytest.approx(1.5)
    assert world.finished
