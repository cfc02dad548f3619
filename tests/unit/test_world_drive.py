"""Differential drive: wheel limits and the kinematics the physics delivers when unobstructed.

Expected values come from the e-puck's geometry (wheel radius, axle) and plain kinematics, with
tolerances that allow for the one-substep actuation latency pymunk's integration order gives.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarm_nav.core.params import RobotPhysicsParams, WorldParams
from swarm_nav.core.types import Pose2D, RobotSpec, Role, VelocityCommand
from swarm_nav.world.kinematics import clamp_twist, clamp_twist_float, wheel_speeds_radps
from swarm_nav.world.world import World

ROBOT = RobotPhysicsParams()
TOP_WHEEL_RADPS = 6.28
WHEEL_R = 0.0205
HALF_AXLE = 0.053 / 2
TOP_LINEAR = TOP_WHEEL_RADPS * WHEEL_R  # 0.128 m/s
TOP_ANGULAR = TOP_LINEAR / HALF_AXLE  # 4.86 rad/s, wheels opposite at full speed
MM = 1e-3


def wrap(a: float) -> float:
    return math.atan2(math.sin(a), math.cos(a))


def lone_world(pose: Pose2D) -> tuple[World, int]:
    """A world whose mover (the D-robot, id 1) is far from T (id 0) and from the walls."""
    roster = [
        RobotSpec(0, Role.T, Pose2D(0.9, 0.9, 0.0)),
        RobotSpec(1, Role.D, pose),
    ]
    return World(WorldParams(), roster, seed=3), 1


def drive(world: World, rid: int, command: VelocityCommand, seconds: float) -> None:
    ticks = round(seconds / world.params.timing.control_period_s)
    for _ in range(ticks):
        world.step({rid: command}, {})


def settle(world: World, rid: int) -> None:
    # One stop tick lets the velocity solved in the last substep of the run act (latency).
    world.step({rid: VelocityCommand()}, {})


def pose_of(world: World, rid: int) -> Pose2D:
    return next(r.pose for r in world.snapshot().robots if r.robot_id == rid)


# -- wheel limits ------------------------------------------------------------------------------


def test_wheel_speeds_match_differential_drive_geometry() -> None:
    left, right = wheel_speeds_radps(np.array([0.1]), np.array([2.0]), ROBOT)
    assert left[0] == pytest.approx((0.1 - 2.0 * HALF_AXLE) / WHEEL_R)
    assert right[0] == pytest.approx((0.1 + 2.0 * HALF_AXLE) / WHEEL_R)


def test_commands_within_limits_pass_unchanged() -> None:
    v, w = clamp_twist(np.array([0.05, -0.1, 0.0]), np.array([1.0, 0.0, -3.0]), ROBOT)
    assert v.tolist() == [0.05, -0.1, 0.0]
    assert w.tolist() == [1.0, 0.0, -3.0]


def test_too_fast_straight_and_spin_are_cut_to_the_wheel_limit() -> None:
    v, w = clamp_twist(np.array([1.0, -1.0, 0.0]), np.array([0.0, 0.0, 50.0]), ROBOT)
    assert v[0] == pytest.approx(TOP_LINEAR)
    assert v[1] == pytest.approx(-TOP_LINEAR)
    assert w[2] == pytest.approx(TOP_ANGULAR)


def test_clamping_keeps_the_curvature_and_saturates_one_wheel() -> None:
    v_in, w_in = 0.1, 4.0  # fastest wheel (0.1 + 4 * 0.0265) / 0.0205 = 10 rad/s
    v, w = clamp_twist(np.array([v_in]), np.array([w_in]), ROBOT)
    left, right = wheel_speeds_radps(v, w, ROBOT)
    assert max(abs(left[0]), abs(right[0])) == pytest.approx(TOP_WHEEL_RADPS)
    assert v[0] / w[0] == pytest.approx(v_in / w_in)  # same turning radius


def test_non_finite_commands_become_a_stop() -> None:
    v, w = clamp_twist(np.array([math.nan, 0.1]), np.array([1.0, math.inf]), ROBOT)
    assert v.tolist() == [0.0, 0.0]
    assert w.tolist() == [0.0, 0.0]


def test_the_float_clamp_is_the_array_clamp_bit_for_bit() -> None:
    """The world clamps each command with clamp_twist_float: the same numbers as clamp_twist,
    on requests within, at and beyond the limits, signed zeros and non-finite ones."""
    rng = np.random.default_rng(11)
    v = np.concatenate([rng.uniform(-0.3, 0.3, 2000), [0.0, -0.0, TOP_LINEAR, -TOP_LINEAR,
                                                      math.nan, 0.1, math.inf, 1e300]])
    w = np.concatenate([rng.uniform(-12.0, 12.0, 2000), [-0.0, 0.0, 0.0, TOP_ANGULAR,
                                                         0.2, -math.inf, 0.3, 1e300]])
    v[:500] *= 1e-3  # well within the limits: unchanged
    array_v, array_w = clamp_twist(v, w, ROBOT)
    floats = [clamp_twist_float(a, b, ROBOT) for a, b in zip(v.tolist(), w.tolist(), strict=True)]
    assert np.array([f[0] for f in floats]).tobytes() == array_v.tobytes()
    assert np.array([f[1] for f in floats]).tobytes() == array_w.tobytes()
    assert (np.abs(array_v) < np.abs(np.nan_to_num(v))).sum() > 500  # many were cut


# -- kinematics through the physics ------------------------------------------------------------


@pytest.mark.parametrize("heading", [0.0, 2.0, -2.5])
def test_straight_run_covers_v_times_t(heading: float) -> None:
    start = Pose2D(-0.3, -0.2, heading)
    world, rid = lone_world(start)
    v, seconds = 0.08, 4.0
    drive(world, rid, VelocityCommand(v, 0.0), seconds)
    settle(world, rid)
    end = pose_of(world, rid)
    along = (end.x_m - start.x_m) * math.cos(heading) + (end.y_m - start.y_m) * math.sin(heading)
    across = -(end.x_m - start.x_m) * math.sin(heading) + (end.y_m - start.y_m) * math.cos(heading)
    assert along == pytest.approx(v * seconds, abs=1 * MM)
    assert abs(across) < 0.1 * MM
    assert wrap(end.theta_rad - heading) == pytest.approx(0.0, abs=1e-6)


def test_reverse_run_goes_backwards() -> None:
    world, rid = lone_world(Pose2D(0.0, 0.0, 0.0))
    drive(world, rid, VelocityCommand(-0.05, 0.0), 2.0)
    settle(world, rid)
    assert pose_of(world, rid).x_m == pytest.approx(-0.1, abs=1 * MM)


def test_command_above_the_limit_moves_at_top_speed() -> None:
    world, rid = lone_world(Pose2D(-0.5, 0.0, 0.0))
    drive(world, rid, VelocityCommand(1.0, 0.0), 3.0)
    settle(world, rid)
    assert pose_of(world, rid).x_m - -0.5 == pytest.approx(TOP_LINEAR * 3.0, abs=1 * MM)
    state = next(r for r in world.snapshot().robots if r.robot_id == rid)
    assert state.linear_mps == pytest.approx(0.0, abs=1e-9)  # stopped after settle


def test_reported_velocity_is_the_clamped_command_mid_run() -> None:
    world, rid = lone_world(Pose2D(0.0, 0.0, 1.0))
    drive(world, rid, VelocityCommand(1.0, 0.0), 0.5)
    state = next(r for r in world.snapshot().robots if r.robot_id == rid)
    assert state.linear_mps == pytest.approx(TOP_LINEAR, rel=1e-6)
    assert state.angular_radps == pytest.approx(0.0, abs=1e-9)


def test_spin_in_place_turns_w_times_t_and_stays_put() -> None:
    start = Pose2D(0.1, -0.1, 0.3)
    world, rid = lone_world(start)
    w, seconds = 2.0, 1.5
    drive(world, rid, VelocityCommand(0.0, w), seconds)
    settle(world, rid)
    end = pose_of(world, rid)
    assert wrap(end.theta_rad - (start.theta_rad + w * seconds)) == pytest.approx(0.0, abs=1e-3)
    assert math.hypot(end.x_m - start.x_m, end.y_m - start.y_m) < 0.1 * MM


def test_spin_above_the_limit_turns_at_the_top_rate() -> None:
    world, rid = lone_world(Pose2D(0.0, 0.0, 0.0))
    drive(world, rid, VelocityCommand(0.0, -20.0), 0.5)
    settle(world, rid)
    expected = wrap(-TOP_ANGULAR * 0.5)
    assert wrap(pose_of(world, rid).theta_rad - expected) == pytest.approx(0.0, abs=1e-3)


def test_constant_twist_follows_the_circular_arc() -> None:
    start = Pose2D(-0.2, 0.0, 0.4)
    world, rid = lone_world(start)
    v, w, seconds = 0.08, 1.2, 3.0  # fastest wheel 5.5 rad/s: within the limit
    drive(world, rid, VelocityCommand(v, w), seconds)
    settle(world, rid)
    end = pose_of(world, rid)
    radius = v / w  # centre of the circle is one radius to the left of the start heading
    cx = start.x_m - radius * math.sin(start.theta_rad)
    cy = start.y_m + radius * math.cos(start.theta_rad)
    final_heading = start.theta_rad + w * seconds
    expected_x = cx + radius * math.sin(final_heading)
    expected_y = cy - radius * math.cos(final_heading)
    assert math.hypot(end.x_m - expected_x, end.y_m - expected_y) < 1 * MM
    assert wrap(end.theta_rad - final_heading) == pytest.approx(0.0, abs=1e-3)


def test_target_robot_never_moves_whatever_it_is_told() -> None:
    world, _ = lone_world(Pose2D(0.0, 0.0, 0.0))
    before = pose_of(world, 0)
    for _ in range(20):
        world.step({0: VelocityCommand(0.1, 3.0), 1: VelocityCommand(0.05, 0.0)}, {})
    assert pose_of(world, 0) == before


def test_clamped_curve_keeps_its_turning_circle() -> None:
    start = Pose2D(0.0, 0.0, 0.0)
    world, rid = lone_world(start)
    v, w = 0.1, 4.0  # fastest wheel 10 rad/s: both wheels slowed by 6.28 / 10.05
    for _ in range(15):
        world.step({rid: VelocityCommand(v, w)}, {})
        end = pose_of(world, rid)
        # The circle the command asks for: radius v / w, centre to the left of the start.
        assert math.hypot(end.x_m - 0.0, end.y_m - v / w) == pytest.approx(v / w, abs=0.2 * MM)
    slowed_w = w * TOP_WHEEL_RADPS / ((v + w * HALF_AXLE) / WHEEL_R)
    state = next(r for r in world.snapshot().robots if r.robot_id == rid)
    assert state.angular_radps == pytest.approx(slowed_w, rel=1e-6)


def test_batch_and_per_body_state_reads_agree_bit_for_bit() -> None:
    from swarm_nav.world.physics import ArenaPhysics

    params = WorldParams()
    start = np.array([(0.0, 0.0, 0.0), (0.2, 0.1, 1.0), (-0.3, 0.4, -2.0)])
    runs = []
    for batch in (True, False):
        physics = ArenaPhysics(
            params.arena, params.robot, params.timing, start, [True, False, False]
        )
        physics.use_batch_reads(batch)
        for k in range(30):
            physics.drive(np.array([0.0, 0.1, -0.05]), np.array([0.0, 0.5 * k % 3, 1.0]))
            physics.advance()
        runs.append((physics.poses.copy(), physics.velocities.copy()))
    assert runs[0][0].tobytes() == runs[1][0].tobytes()
    assert runs[0][1].tobytes() == runs[1][1].tobytes()


def test_direct_chipmunk_calls_and_the_public_api_agree_bit_for_bit() -> None:
    from swarm_nav.world.physics import ArenaPhysics

    params = WorldParams()
    # Two robots driven into each other and a third into a wall: contacts as well as driving.
    start = np.array([(0.0, 0.0, 0.0), (0.1, 0.0, math.pi), (0.9, 0.5, 0.3), (-0.5, -0.5, 2.0)])
    runs = []
    for direct in (True, False):
        physics = ArenaPhysics(
            params.arena, params.robot, params.timing, start, [True, False, False, False]
        )
        physics.use_direct_calls(direct)
        for k in range(40):
            physics.drive(
                np.array([0.0, 0.12, 0.1, -0.05]), np.array([0.0, 0.0, 0.5 * (k % 3), 3.0])
            )
            physics.advance()
        runs.append((physics.poses.copy(), physics.velocities.copy()))
    assert runs[0][0].tobytes() == runs[1][0].tobytes()
    assert runs[0][1].tobytes() == runs[1][1].tobytes()


def test_batch_and_per_robot_drive_agree_bit_for_bit() -> None:
    """The batch drive (numpy and one pymunk.batch call, used past BATCH_DRIVE_ABOVE robots)
    and the per-robot loop set the same Chipmunk state: robots pushing each other and a wall,
    turning and driving straight, stopped and backing, with T fixed among them; and a robot
    that drives straight at heading 0 and then turns, whose pivot anchor changes in y alone
    (the batch drive sets only the anchors that changed)."""
    from swarm_nav.world.physics import ArenaPhysics

    params = WorldParams()
    start = np.array([(0.0, 0.0, 0.0), (0.1, 0.0, math.pi), (0.9, 0.5, 0.3), (-0.5, -0.5, 2.0),
                      (0.3, 0.3, -1.0), (-0.2, 0.6, 0.5), (-0.7, 0.2, 0.0)])
    fixed = [False, False, True, False, False, False, False]
    runs = []
    for batch in (True, False):
        physics = ArenaPhysics(params.arena, params.robot, params.timing, start, fixed)
        physics.use_batch_drive(batch)
        for k in range(60):
            physics.drive(
                [0.12, 0.1, 0.0, -0.05, 0.0, 0.08 * (k % 2), 0.1],
                [0.0, 0.5 * (k % 3), 0.0, 3.0, -2.0, 1e-12 * k, 0.0 if k < 5 else 1.0])
            physics.advance()
        runs.append((physics.poses.copy(), physics.velocities.copy()))
    assert runs[0][0].tobytes() == runs[1][0].tobytes()
    assert runs[0][1].tobytes() == runs[1][1].tobytes()
    assert np.ptp(runs[0][0][:, 0]) > 0.1  # they moved


def test_a_massless_robot_is_refused() -> None:
    from swarm_nav.world.physics import ArenaPhysics

    params = WorldParams()
    with pytest.raises(ValueError, match="mass"):
        ArenaPhysics(
            params.arena, RobotPhysicsParams(mass_kg=0.0), params.timing,
            np.zeros((1, 3)), [False],
        )
