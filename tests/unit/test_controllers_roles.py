"""T, F and D controllers stepped tick by tick with hand-made sensor frames."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from swarm_nav.controllers import ALGORITHMS, Controller, make_controller, validate_params
from swarm_nav.core.params import ControllerParams, RobotPhysicsParams
from swarm_nav.core.streams import robot_streams
from swarm_nav.core.types import (
    CARDINALITY_UNKNOWN,
    ControlOutput,
    NavPayload,
    Reception,
    Role,
    SensorFrame,
)

LIMITS = RobotPhysicsParams()
DT = 0.1
CLEAR = (0.04,) * 8
WALK = {"walk_run", "walk_turn"}


def params(**changes: object) -> ControllerParams:
    return dataclasses.replace(ControllerParams(), **changes)


def controller(
    role: Role, seed: int = 1, robot_id: int = 5, **changes: object
) -> Controller:
    return make_controller(robot_id, role, params(**changes), robot_streams(seed, robot_id),
                           LIMITS)


def frame(
    tick: int,
    receptions: tuple[Reception, ...] = (),
    prox: tuple[float, ...] = CLEAR,
    robot_id: int = 5,
) -> SensorFrame:
    return SensorFrame(robot_id, tick, tuple(prox), 0.04, tuple(receptions))


def t_rx(
    freshness: int, range_m: float = 0.3, bearing_rad: float = 0.0, sender: int = 0
) -> Reception:
    return Reception(NavPayload(sender, Role.T, 0, True, 0, freshness, 0.0), range_m, bearing_rad)


def f_rx(
    sender: int,
    freshness: int,
    distance_m: float,
    cardinality: int,
    range_m: float = 0.2,
    bearing_rad: float = 0.0,
    emitting: bool = True,
) -> Reception:
    payload = NavPayload(sender, Role.F, 0, emitting, cardinality, freshness, distance_m)
    return Reception(payload, range_m, bearing_rad)


# ------------------------------------------------------------------------------------------- T
@pytest.mark.parametrize("algorithm", ALGORITHMS)
def test_target_is_stationary_and_increments_freshness(algorithm: str) -> None:
    t = controller(Role.T, algorithm=algorithm, robot_id=0)
    noisy = (0.01,) * 8  # T does not move even with obstacles all round
    for k in range(5):
        out = t.step(frame(k + 7, (f_rx(3, 99, 0.1, 1),), noisy, robot_id=0), DT)
        assert out.command.linear_mps == 0.0 and out.command.angular_radps == 0.0
        assert out.message == NavPayload(0, Role.T, k + 7, True, 0, k + 1, 0.0)
    assert t.state()["freshness"] == 5


# ------------------------------------------------------------------------------------------- F
# The algorithms whose foragers relay (hoff_cardinality's are walkers and beacons instead:
# tests/unit/test_controllers_adaptive_hoff.py).
RELAYING = tuple(a for a in ALGORITHMS if a != "hoff_cardinality")


@pytest.mark.parametrize("algorithm", RELAYING)
def test_forager_silent_until_it_hears_something(algorithm: str) -> None:
    f = controller(Role.F, algorithm=algorithm)
    for k in range(5):
        out = f.step(frame(k), DT)
        assert not out.message.emitting
        assert out.message.cardinality == CARDINALITY_UNKNOWN
        assert out.message.sender_id == 5 and out.message.tick == k and out.message.role == Role.F
        assert f.state()["mode"] in WALK
    # a silent payload carries nothing
    assert not f.step(frame(5, (f_rx(3, 9, 0.1, 1, emitting=False),)), DT).message.emitting
    out = f.step(frame(6, (t_rx(12, range_m=0.3),)), DT)
    assert out.message.emitting
    assert (out.message.cardinality, out.message.freshness) == (1, 12)
    assert out.message.distance_m == pytest.approx(0.3)


@pytest.mark.parametrize(
    ("heard", "expected"),
    [
        pytest.param((t_rx(20, 0.25),), (1, 20, 0.25), id="hears-T"),
        pytest.param((f_rx(3, 10, 0.5, 2, 0.2),), (3, 10, 0.7), id="hears-F"),
        pytest.param((f_rx(3, 10, 0.5, 2, 0.2), f_rx(4, 9, 0.1, 4, 0.3)), (3, 10, 0.4),
                     id="least-distance-least-card"),
        pytest.param((f_rx(3, 30, 0.5, 2, 0.2), f_rx(4, 9, 0.1, 1, 0.3)), (3, 30, 0.7),
                     id="stale-ignored"),
    ],
)
def test_forager_relays(heard: tuple[Reception, ...], expected: tuple[int, int, float]) -> None:
    out = controller(Role.F).step(frame(0, heard), DT)
    msg = out.message
    assert (msg.cardinality, msg.freshness) == expected[:2]
    assert msg.distance_m == pytest.approx(expected[2])


def test_forager_relay_hold_expires() -> None:
    f = controller(Role.F, relay_hold_s=0.3)
    emitting = [f.step(frame(0, (t_rx(4),)), DT).message.emitting]
    emitting += [f.step(frame(k), DT).message.emitting for k in range(1, 6)]
    # adopted at age 0, re-sent at 0.1 and 0.2, silent from age 0.3 on
    assert emitting == [True, True, True, False, False, False]
    assert f.state()["relay"] == "expired"


def test_cardinality_forager_corrects_can_forager_does_not() -> None:
    modes = {}
    for algorithm in ("cardinality", "can"):
        f = controller(Role.F, algorithm=algorithm)
        f.step(frame(0, (t_rx(1, range_m=0.35, bearing_rad=1.0),)), DT)
        out = f.step(frame(1, (f_rx(3, 1, 0.2, 1, bearing_rad=-2.0),)), DT)
        modes[algorithm] = (f.state()["mode"], out.command)
    mode, command = modes["cardinality"]
    assert mode == "correct"
    assert command.angular_radps > 0.0  # toward the stored bearing (+1 rad), not the new one
    assert modes["can"][0] in WALK


def test_forager_gives_up_and_forages_on() -> None:
    # corrective_max_s 0.5 at dt 0.1: five corrective ticks, then the walk, for good.
    f = controller(Role.F, corrective_max_s=0.5)
    f.step(frame(0, (t_rx(1, range_m=0.39, bearing_rad=math.pi),)), DT)
    modes = []
    for k in range(1, 60):
        f.step(frame(k), DT)
        modes.append(f.state()["mode"])
    assert modes[:5] == ["correct"] * 5
    assert all(m in WALK for m in modes[5:])
    state = f.state()
    assert state["reference_cardinality"] is None
    assert (state["corrective_moves"], state["corrective_give_ups"]) == (1, 1)


def test_forager_avoidance_overrides_corrective_move() -> None:
    f = controller(Role.F)
    f.step(frame(0, (t_rx(1, range_m=0.35, bearing_rad=0.0),)), DT)
    left_front = (0.04,) * 7 + (0.01,)
    out = f.step(frame(1, (), left_front), DT)
    assert f.state()["mode"] == "avoid"
    assert out.command.linear_mps == 0.0 and out.command.angular_radps < 0.0


# ------------------------------------------------------------------------------------------- D
A = f_rx(1, 100, 0.5, 3, range_m=0.3, bearing_rad=1.0)  # effective 0.8, cardinality 3, left
B = f_rx(2, 98, 0.2, 5, range_m=0.3, bearing_rad=-1.0)  # effective 0.5, cardinality 5, right


@pytest.mark.parametrize(
    ("algorithm", "window", "target", "turn_sign"),
    [
        ("can", 10, 2, -1.0),  # both comparably fresh: least effective distance (B)
        ("can", 0, 1, 1.0),  # strict freshness: A is the only freshest
        ("cardinality", 10, 1, 1.0),  # least cardinality (A) before distance
    ],
)
def test_seeker_heads_for_the_best_sender(
    algorithm: str, window: int, target: int, turn_sign: float
) -> None:
    d = controller(Role.D, algorithm=algorithm, freshness_window=window)
    out = d.step(frame(0, (A, B)), DT)
    assert d.state()["mode"] == "navigate" and d.state()["target_id"] == target
    assert math.copysign(1.0, out.command.angular_radps) == turn_sign
    assert out.command.angular_radps == pytest.approx(turn_sign * 3.0)  # gain 3 x 1 rad


@pytest.mark.parametrize("algorithm", ["can", "cardinality"])
def test_seeker_random_walks_when_nothing_heard(algorithm: str) -> None:
    d = controller(Role.D, algorithm=algorithm)
    for k in range(20):
        d.step(frame(k), DT)
        assert d.state()["mode"] in WALK and d.state()["target_id"] is None


@pytest.mark.parametrize("algorithm", ["can", "cardinality"])
def test_seeker_ignores_stale_messages(algorithm: str) -> None:
    d = controller(Role.D, algorithm=algorithm)
    d.step(frame(0, (t_rx(50),)), DT)
    for k in range(1, 20):
        d.step(frame(k, (f_rx(3, 39, 0.0, 1),)), DT)  # 39 < 50 - 10
        # Never steered by the stale message: still heading for where T was heard.
        assert d.state()["mode"] == "recall" and d.state()["target_id"] == 0


def test_seeker_remembers_briefly_then_walks() -> None:
    # nav_memory_s 0.3 at dt 0.1: three recalled ticks (ages 0.1, 0.2, 0.3), then the walk
    d = controller(Role.D, nav_memory_s=0.3)
    d.step(frame(0, (t_rx(1, range_m=0.35, bearing_rad=0.5),)), DT)
    modes = [d.state()["mode"]]
    for k in range(1, 6):
        d.step(frame(k), DT)
        modes.append(d.state()["mode"])
    assert modes[:4] == ["navigate", "recall", "recall", "recall"]
    assert all(m in WALK for m in modes[4:])


def test_random_walk_seeker_ignores_messages() -> None:
    deaf = controller(Role.D, algorithm="random_walk", seed=3)
    alone = controller(Role.D, algorithm="random_walk", seed=3)
    for k in range(100):
        heard = deaf.step(frame(k, (t_rx(k + 1, 0.2, 0.7), A, B)), DT)
        assert heard == alone.step(frame(k), DT)
        assert not heard.message.emitting
        assert deaf.state()["mode"] in WALK


@pytest.mark.parametrize(
    ("algorithm", "sender_role", "range_m", "expected_modes"),
    [
        ("can", Role.T, 0.10, {"navigate"}),  # closing in on T: T itself is not an obstacle
        ("cardinality", Role.T, 0.10, {"navigate"}),
        ("can", Role.T, 0.30, {"avoid"}),  # T far: what the front rays see is something else
        ("cardinality", Role.F, 0.10, {"avoid"}),  # never ram a relay
        # a random-walking D does not steer to T but recognises it on contact
        ("random_walk", Role.T, 0.10, WALK),
        ("random_walk", Role.F, 0.10, {"avoid"}),
    ],
)
def test_seeker_touches_target_but_avoids_others(
    algorithm: str, sender_role: Role, range_m: float, expected_modes: set[str]
) -> None:
    d = controller(Role.D, algorithm=algorithm)
    if sender_role == Role.T:
        heard = t_rx(5, range_m=range_m)
    else:
        heard = f_rx(3, 5, 0.1, 1, range_m=range_m)
    front = (0.01, 0.02, 0.04, 0.04, 0.04, 0.04, 0.02, 0.01)
    out = d.step(frame(0, (heard,), front), DT)
    assert d.state()["mode"] in expected_modes
    if expected_modes == {"avoid"}:
        assert out.command.linear_mps == 0.0 and out.command.angular_radps != 0.0


@pytest.mark.parametrize("d_transmits", [False, True])
def test_seeker_transmits_only_when_configured(d_transmits: bool) -> None:
    d = controller(Role.D, d_transmits=d_transmits)
    assert not d.step(frame(0), DT).message.emitting  # nothing to say yet either way
    msg = d.step(frame(1, (t_rx(7, range_m=0.3),)), DT).message
    assert msg.emitting is d_transmits
    assert (msg.role, msg.cardinality, msg.freshness) == (Role.D, 1, 7)


# ----------------------------------------------------------------------- all roles: invariants
def random_frame(
    rng: np.random.Generator, tick: int, robot_id: int, radio: bool = True
) -> SensorFrame:
    prox = tuple(float(x) if rng.random() < 0.3 else 0.04 for x in rng.uniform(0, 0.04, 8))
    receptions = []
    senders = rng.choice(np.arange(20, 30), size=int(rng.integers(0, 4)), replace=False)
    for sender in sorted(senders) if radio else ():
        role = Role.T if sender == 20 else Role.F
        card = 0 if role == Role.T else int(rng.integers(1, 6))
        payload = NavPayload(int(sender), role, tick, True, card,
                             int(tick + 1 - rng.integers(0, 15)), float(rng.uniform(0, 1.5)))
        receptions.append(Reception(payload, float(rng.uniform(0.05, 0.4)),
                                    float(rng.uniform(-math.pi, math.pi))))
    return SensorFrame(robot_id, tick, prox, 0.04, tuple(receptions))


def drive(
    role: Role, algorithm: str, seed: int, ticks: int = 300, radio: bool = True
) -> list[ControlOutput]:
    c = controller(role, seed=seed, algorithm=algorithm)
    frames = np.random.default_rng(99)  # the same world for every controller seed
    return [c.step(random_frame(frames, k, 5, radio), DT) for k in range(ticks)]


@pytest.mark.parametrize("algorithm", ALGORITHMS)
@pytest.mark.parametrize("role", [Role.T, Role.F, Role.D])
def test_velocity_limits_hold(role: Role, algorithm: str) -> None:
    for out in drive(role, algorithm, seed=4):
        cmd = out.command
        assert math.isfinite(cmd.linear_mps) and math.isfinite(cmd.angular_radps)
        wheel = abs(cmd.linear_mps) + abs(cmd.angular_radps) * LIMITS.axle_length_m / 2
        assert wheel <= LIMITS.max_linear_mps + 1e-12


@pytest.mark.parametrize("algorithm", ALGORITHMS)
@pytest.mark.parametrize("role", [Role.F, Role.D])
def test_deterministic_for_a_seed(role: Role, algorithm: str) -> None:
    assert drive(role, algorithm, seed=11) == drive(role, algorithm, seed=11)
    # and the seed matters: another robot stream walks differently (with the radio silent,
    # so that D random-walks too)
    assert drive(role, algorithm, 11, radio=False) == drive(role, algorithm, 11, radio=False)
    assert drive(role, algorithm, 11, radio=False) != drive(role, algorithm, 12, radio=False)


@pytest.mark.parametrize("role", [Role.T, Role.F, Role.D])
def test_state_has_the_logging_keys(role: Role) -> None:
    c = controller(role)
    c.step(frame(0, (t_rx(3),)), DT)
    state = c.state()
    assert {"mode", "cardinality", "freshness", "distance_m", "relay"} <= state.keys()
    # T counts its own transmissions (1 so far); F and D copy what they heard (3)
    assert state["freshness"] == (1 if role == Role.T else 3)


# -------------------------------------------------------------------------------- wiring errors
@pytest.mark.parametrize(
    ("changes", "key"),
    [
        ({"algorithm": "astar"}, "controller.algorithm"),
        ({"relay_hold_s": -1.0}, "controller.relay_hold_s"),
        ({"cruise_speed_mps": 0.0}, "controller.cruise_speed_mps"),
        ({"heading_gain": math.nan}, "controller.heading_gain"),
        ({"freshness_window": -1}, "controller.freshness_window"),
        ({"freshness_window": 2.5}, "controller.freshness_window"),
    ],
)
def test_bad_params_name_the_key(changes: dict[str, object], key: str) -> None:
    with pytest.raises(ValueError, match=key):
        validate_params(params(**changes))
    with pytest.raises(ValueError, match=key):
        controller(Role.F, **changes)


def test_wrong_frame_or_dt_is_a_wiring_error() -> None:
    f = controller(Role.F)
    with pytest.raises(ValueError):
        f.step(frame(0, robot_id=6), DT)
    with pytest.raises(ValueError):
        f.step(frame(0), 0.0)


def test_make_controller_validates_every_params_object_it_is_given() -> None:
    """A trial's robots share one params object, validated once; another object is validated
    again, so a bad one built after a good one is refused, and the good one still builds."""
    good = ControllerParams()
    bad = dataclasses.replace(good, cruise_speed_mps=-0.1)
    for robot_id in (1, 2):
        make_controller(robot_id, Role.F, good, robot_streams(1, robot_id), RobotPhysicsParams())
    with pytest.raises(ValueError, match=r"controller\.cruise_speed_mps"):
        make_controller(3, Role.F, bad, robot_streams(1, 3), RobotPhysicsParams())
    with pytest.raises(ValueError, match=r"controller\.cruise_speed_mps"):
        make_controller(4, Role.F, bad, robot_streams(1, 4), RobotPhysicsParams())
    seeker = make_controller(5, Role.D, good, robot_streams(1, 5), RobotPhysicsParams())
    assert seeker.role == Role.D
