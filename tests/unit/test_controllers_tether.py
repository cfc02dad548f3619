"""The cardinality algorithm's corrective move: trigger, release, give-up, dead reckoning."""

from __future__ import annotations

import math

import pytest

from swarm_nav.controllers.tether import CorrectiveMove
from swarm_nav.core.types import CARDINALITY_UNKNOWN, NavPayload, Reception, Role, VelocityCommand

STILL = VelocityCommand(0.0, 0.0)
DT = 0.1


def rx(sender: int, cardinality: int, range_m: float = 0.3, bearing_rad: float = 0.0) -> Reception:
    role = Role.T if cardinality == 0 else Role.F
    payload = NavPayload(sender, role, 0, True, cardinality, 10, 0.1 * cardinality)
    return Reception(payload, range_m, bearing_rad)


def run(move: CorrectiveMove, ticks: list[list[Reception]]) -> list[bool]:
    """Observe each tick's messages, stand still, and report whether the move was active."""
    active = []
    for heard in ticks:
        move.observe(heard)
        active.append(move.active)
        move.advance(STILL, DT)
    return active


@pytest.mark.parametrize(
    ("ticks", "expected_active", "expected_reference"),
    [
        pytest.param([[]] * 3, [False] * 3, None, id="never-anchored-no-move"),
        pytest.param([[rx(1, 0)], [rx(2, 1)]], [False, True], 0, id="lost-T-hears-worse"),
        pytest.param([[rx(1, 0)], []], [False, True], 0, id="lost-T-hears-nothing"),
        # the same cardinality from another sender is not a loss
        pytest.param([[rx(2, 1)], [rx(3, 1)]], [False, False], 1, id="same-card-other-sender"),
        pytest.param([[rx(2, 2)], [rx(3, 1)]], [False, False], 1, id="better-improves-ref"),
        pytest.param([[rx(2, 2)], [rx(3, 1), rx(4, 5)]], [False, False], 1, id="best-of-tick"),
        pytest.param([[rx(2, CARDINALITY_UNKNOWN)]], [False], None, id="unknown-not-anchor"),
        # release: the stored cardinality is heard again
        pytest.param([[rx(1, 0)], [], [rx(1, 0)]], [False, True, False], 0, id="release"),
    ],
)
def test_trigger_and_release(
    ticks: list[list[Reception]], expected_active: list[bool], expected_reference: int | None
) -> None:
    move = CorrectiveMove(max_s=4.0, arrive_m=0.05)
    assert run(move, ticks) == expected_active
    assert move.reference_cardinality == expected_reference


def test_release_counts_a_recovery() -> None:
    move = CorrectiveMove(max_s=4.0, arrive_m=0.05)
    run(move, [[rx(1, 0)], [], [], [rx(1, 0, range_m=0.39)]])
    assert (move.started, move.recovered, move.given_up) == (1, 1, 0)
    assert move.reference_point == pytest.approx((0.39, 0.0))


@pytest.mark.parametrize(
    ("max_s", "active_ticks"),
    [
        # remaining 0.3 s: active on 3 ticks (0.3, 0.2, 0.1 left), given up on the 4th
        (0.3, 3),
        (1.0, 10),
        (0.0, 0),  # 0 disables the move: it gives up the moment it starts
    ],
)
def test_give_up_after_max_duration(max_s: float, active_ticks: int) -> None:
    move = CorrectiveMove(max_s=max_s, arrive_m=0.05)
    active = run(move, [[rx(1, 0)]] + [[]] * (active_ticks + 5))
    assert active == [False] + [True] * active_ticks + [False] * 5
    assert move.given_up == 1
    # gone for good: nothing is stored, so no further move can ever start (no robot frozen)
    assert move.reference_cardinality is None and move.started == 1


def test_give_up_reanchors_to_the_best_heard_now() -> None:
    move = CorrectiveMove(max_s=0.2, arrive_m=0.05)
    active = run(move, [[rx(1, 0)], [rx(5, 3)], [rx(5, 3)], [rx(5, 3)], [rx(5, 3)]])
    assert active == [False, True, True, False, False]
    assert move.reference_cardinality == 3  # now tethered to the cardinality it can hear


def test_give_up_when_the_stored_point_is_reached() -> None:
    # the neighbour was 4 cm away; it is not heard although the robot is there: gone
    move = CorrectiveMove(max_s=4.0, arrive_m=0.05)
    active = run(move, [[rx(1, 0, range_m=0.04)], []])
    assert active == [False, False]
    assert (move.started, move.given_up) == (1, 1)


def test_driving_toward_the_point_reaches_it() -> None:
    move = CorrectiveMove(max_s=10.0, arrive_m=0.055)
    move.observe([rx(1, 0, range_m=0.3)])
    move.advance(STILL, DT)
    ticks = 0
    while True:
        move.observe([])
        if not move.active:
            break
        move.advance(VelocityCommand(0.1, 0.0), DT)  # straight at it, 1 cm per tick
        ticks += 1
    # 0.30 m -> within 0.055 m after 25 ticks of 0.01 m (24 leave 0.06 m)
    assert ticks == 25 and move.given_up == 1


def test_stored_bearing_follows_the_robots_turn() -> None:
    move = CorrectiveMove(max_s=4.0, arrive_m=0.05)
    move.observe([rx(1, 0, range_m=0.3, bearing_rad=math.pi / 2)])  # T on the left
    move.advance(VelocityCommand(0.0, math.pi / 2), 1.0)  # robot turns 90 deg left
    move.observe([])
    assert move.target() == pytest.approx((0.3, 0.0), abs=1e-12)  # T now dead ahead
