"""world_node with real robot_node processes: lockstep ticks, and a robot killed mid-run."""

from __future__ import annotations

import json
import math
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
import rclpy.executors
import waits
import yaml

from swarm_nav.core.params import RobotPhysicsParams, TimingParams

ROSTER = {"robots": [
    {"id": 0, "role": "T", "x": 0.8, "y": 0.8, "theta": 0.0},
    {"id": 1, "role": "D", "x": -0.8, "y": -0.8, "theta": 1.0},
    {"id": 2, "role": "F", "x": 0.0, "y": 0.0, "theta": 2.0},
]}


def start(module: str, env: dict, log: Path, *ros_args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", f"swarm_nav.nodes.{module}", "--ros-args", *ros_args],
        env=env, stdout=open(log, "wb"), stderr=subprocess.STDOUT, start_new_session=True)


def start_robots(env: dict, tmp_path: Path, robots: list[dict],
                 *extra: str) -> dict[int, subprocess.Popen]:
    procs = {}
    for r in robots:
        rid = r["id"]
        procs[rid] = start(
            "robot_node", env, tmp_path / f"robot_{rid}.log", "-r", f"__ns:=/robot_{rid:02d}",
            "-p", f"robot_id:={rid}", "-p", f"role:={r['role']}", "-p", "seed:=5",
            "-p", f"summary_file:={tmp_path / f'robot_{rid}.json'}", *extra)
    return procs


def stop(procs) -> None:
    waits.stop(procs, signal.SIGINT, 10)


@pytest.fixture
def roster_file(tmp_path: Path) -> Path:
    path = tmp_path / "roster.yaml"
    path.write_text(yaml.safe_dump(ROSTER))
    return path


def test_lockstep_trial_runs_every_tick(ros_env, tmp_path: Path, roster_file: Path) -> None:
    robots = start_robots(ros_env, tmp_path, ROSTER["robots"])
    result_file = tmp_path / "world.json"
    world = start("world_node", ros_env, tmp_path / "world.log",
                  "-p", f"roster_file:={roster_file}", "-p", "timing.time_limit_s:=15.0",
                  "-p", f"result_file:={result_file}", "-p", "seed:=5")
    try:
        assert world.wait(timeout=120) == 0, (tmp_path / "world.log").read_text()
    finally:
        stop([world, *robots.values()])
    result = json.loads(result_file.read_text())
    kinds = [e["kind"] for e in result["events"]]
    assert kinds[0] == "TRIAL_STARTED"
    # D cannot cover the gap to T at top wheel speed within the 15 s: a timeout, exactly at
    # the limit (tick 150), whatever the controllers do.
    physics, timing = RobotPhysicsParams(), TimingParams()
    (t_robot, d_robot) = (ROSTER["robots"][0], ROSTER["robots"][1])
    gap = math.dist((t_robot["x"], t_robot["y"]), (d_robot["x"], d_robot["y"]))
    assert physics.max_linear_mps * 15.0 < gap - 2 * physics.radius_m - timing.touch_margin_m
    assert result["outcome"] == "timeout" and result["ticks"] == 150
    assert result["events"][-1] == {"kind": "TIMEOUT", "tick": 150,
                                    "sim_time_s": 150 * timing.control_period_s,
                                    "robot_id": -1, "detail": "time limit reached"}
    assert result["unresponsive"] == []
    # Every robot answered every tick the world stepped (plus the final frame).
    for rid in robots:
        summary = json.loads((tmp_path / f"robot_{rid}.json").read_text())
        assert summary["last_tick"] >= result["ticks"] - 1
        assert summary["dropped_messages"]["total"] == 0


def test_killed_robot_is_declared_unresponsive(ros_env, ros_context, tmp_path: Path,
                                               roster_file: Path) -> None:
    from swarm_nav_msgs.msg import WorldState

    from swarm_nav.nodes.qos import DATA_QOS

    # D crawls (1 mm/s, 2.3 m from T): the trial cannot end before the robot is declared.
    robots = start_robots(ros_env, tmp_path, ROSTER["robots"],
                          "-p", "controller.cruise_speed_mps:=0.001")
    # The world's states, to see it step past tick 0 (every robot has answered tick 0 then).
    node = rclpy.create_node("state_watch", context=ros_context)
    executor = rclpy.executors.SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    ticks: list[int] = []
    node.create_subscription(WorldState, "/world/state", lambda s: ticks.append(s.tick),
                             DATA_QOS)
    result_file = tmp_path / "world.json"
    timeout_s = 2.0
    world = start("world_node", ros_env, tmp_path / "world.log",
                  "-p", f"roster_file:={roster_file}", "-p", "timing.time_limit_s:=600.0",
                  "-p", f"unresponsive_timeout_s:={timeout_s}",
                  "-p", f"result_file:={result_file}")
    log = tmp_path / "world.log"
    try:
        waits.wait_until(lambda: ticks and max(ticks) >= 1, 120, "a /world/state past tick 0",
                         world, step=lambda: executor.spin_once(timeout_sec=0.05))
        node.destroy_node()  # no reader of ours on the graph while the world declares
        robots[2].send_signal(signal.SIGKILL)
        killed_at = time.time()
        robots[2].wait(timeout=5)
        assert world.wait(timeout=300) == 0, log.read_text()
    finally:
        stop([world, *robots.values()])
        node.destroy_node()
    result = json.loads(result_file.read_text())
    events = [e for e in result["events"] if e["kind"] == "ROBOT_UNRESPONSIVE"]
    assert [e["robot_id"] for e in events] == [2]
    assert result["unresponsive"] == [2]
    # Declared at the tick it stopped answering, and the trial went on to its own end.
    assert 0 < events[0]["tick"] < result["ticks"]
    assert result["outcome"] in ("reached", "timeout")
    # Declared about the timeout after the kill (the log line carries the wall time), with
    # slack a loaded machine cannot use up; never before the timeout could have expired.
    line = next(x for x in log.read_text().splitlines() if "event ROBOT_UNRESPONSIVE" in x)
    declared_at = float(re.search(r"\[(\d+\.\d+)\]", line).group(1))
    assert timeout_s - 0.5 <= declared_at - killed_at <= timeout_s + 10.0, line


# --- forged input, from a peer that plays the robots --------------------------------------------

PAIR = {"robots": [
    {"id": 0, "role": "T", "x": 0.8, "y": 0.8, "theta": 0.0},
    {"id": 1, "role": "D", "x": -0.8, "y": -0.8, "theta": 1.0},
]}
FORGE_TICK = 3
LIMIT_TICKS = 12


def fake_pair(ros_context, name: str):
    """A node of this process that plays robots 0 and 1 of PAIR: its executor, and per robot a
    /swarm/tx writer (one per robot, as real robots have: the world counts them at start-up)
    and a cmd_vel writer."""
    from geometry_msgs.msg import TwistStamped
    from swarm_nav_msgs.msg import NavMessage

    from swarm_nav.nodes.qos import DATA_QOS

    node = rclpy.create_node(name, context=ros_context)
    executor = rclpy.executors.SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    tx = {rid: node.create_publisher(NavMessage, "/swarm/tx", DATA_QOS) for rid in (0, 1)}
    cmd = {rid: node.create_publisher(TwistStamped, f"/robot_{rid:02d}/cmd_vel", DATA_QOS)
           for rid in (0, 1)}
    return node, executor, tx, cmd


def test_forged_tx_and_cmd_vel_are_dropped_and_counted(ros_env, ros_context,
                                                       tmp_path: Path) -> None:
    """The test process answers the world's frames as robots 0 and 1 would (standing still).
    While the world waits for tick FORGE_TICK it also publishes, over DDS, a /swarm/tx message
    from an unknown sender, a truncated one, one with an unknown role, a NaN distance, an
    impossible cardinality and a future tick, and on robot 1's cmd_vel a truncated command, a
    NaN one, a future one and one stamped between two ticks (driving forward), and holds back
    robot 1's real command until the world sends the frame again. Each is dropped, for its own
    reason, and the badly stamped command never moves the robot."""
    from ros_peer import PERIOD_NS, forged_cmd, forged_tx, nav, twist
    from swarm_nav_msgs.msg import NavMessage, SensorFrame, WorldState

    from swarm_nav.nodes.qos import DATA_QOS

    roster_file = tmp_path / "pair.yaml"
    roster_file.write_text(yaml.safe_dump(PAIR))
    result_file = tmp_path / "world.json"
    # DDS keeps one writer's messages in order, so the forged ones reach the world before
    # robot 1's real answer.
    node, executor, tx, cmd = fake_pair(ros_context, "fake_robots")
    seen: dict[tuple[int, int], int] = {}
    states: list = []
    forged = forged_tx(FORGE_TICK, 1) + forged_cmd(FORGE_TICK)

    def on_frame(frame) -> None:
        key = (frame.robot_id, frame.tick)
        seen[key] = seen.get(key, 0) + 1
        tick, rid = frame.tick, frame.robot_id
        if key == (1, FORGE_TICK) and seen[key] == 1:
            for msg, _ in forged_tx(tick, rid):
                tx[rid].publish(msg)
            for msg, _ in forged_cmd(tick):
                cmd[rid].publish(msg)
            tx[rid].publish(nav(tick, rid, role=NavMessage.ROLE_D, emitting=False))
            return  # no real command yet: the badly stamped one must not stand in for it
        role = NavMessage.ROLE_T if rid == 0 else NavMessage.ROLE_D
        tx[rid].publish(nav(tick, rid, role=role, emitting=rid == 0, cardinality=0,
                       distance_m=0.0))
        cmd[rid].publish(twist(tick * PERIOD_NS))

    for rid in (0, 1):
        node.create_subscription(SensorFrame, f"/robot_{rid:02d}/sensors", on_frame, DATA_QOS)
    node.create_subscription(WorldState, "/world/state", states.append, DATA_QOS)
    world = start("world_node", ros_env, tmp_path / "world.log",
                  "-p", f"roster_file:={roster_file}",
                  "-p", f"timing.time_limit_s:={LIMIT_TICKS / 10}",
                  "-p", f"result_file:={result_file}", "-p", "resend_period_s:=0.3",
                  # Far beyond any load: only the resend may unblock the held-back tick.
                  "-p", "unresponsive_timeout_s:=120.0", "-p", "markers_rate_hz:=0.0")
    try:
        deadline = time.monotonic() + 120
        while world.poll() is None and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        assert world.wait(timeout=30) == 0, (tmp_path / "world.log").read_text()
        # The final state was acknowledged by this reader before the world exited.
        deadline = time.monotonic() + 10
        while not (states and states[-1].tick == LIMIT_TICKS) and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.1)
    finally:
        stop([world])
        node.destroy_node()
    result = json.loads(result_file.read_text())
    # Reason by reason, the whole mapping: one each, two future ticks and two truncations.
    assert [reason for _, reason in forged] == [
        "unknown_sender", "malformed", "unknown_role", "bad_distance", "bad_cardinality",
        "future_tick", "malformed", "bad_twist", "future_tick", "bad_stamp"]
    assert result["dropped_messages"] == {"total": 10, "by_reason": {
        "bad_cardinality": 1, "bad_distance": 1, "bad_stamp": 1, "bad_twist": 1,
        "future_tick": 2, "malformed": 2, "unknown_role": 1, "unknown_sender": 1}}
    assert result["outcome"] == "timeout" and result["ticks"] == LIMIT_TICKS
    assert result["unresponsive"] == []
    # The world waited for the real command: it sent frame FORGE_TICK again.
    assert seen[(1, FORGE_TICK)] >= 2
    # Robot 1 was only ever told to stand still.
    assert [s.tick for s in states[-1:]] == [LIMIT_TICKS]
    d_poses = {(r.pose.x, r.pose.y, r.pose.theta) for s in states for r in s.robots
               if r.robot_id == 1}
    assert len(d_poses) == 1, sorted(d_poses)[:3]
    assert np.allclose(d_poses.pop(), (-0.8, -0.8, 1.0), rtol=0.0, atol=1e-12)



def test_realtime_trial_starts_only_once_every_robot_has_answered(ros_env, ros_context,
                                                                  tmp_path: Path) -> None:
    """Real-time mode: the test process plays robots 0 and 1, and robot 1 stays silent until
    the world has sent it its tick-0 frame three times. The world must not step before that
    answer (a robot whose link matched late would otherwise find the others already moving),
    and it runs the trial to its limit after it."""
    from ros_peer import PERIOD_NS, nav, twist
    from swarm_nav_msgs.msg import NavMessage, SensorFrame, WorldState

    from swarm_nav.nodes.qos import DATA_QOS

    roster_file = tmp_path / "pair.yaml"
    roster_file.write_text(yaml.safe_dump(PAIR))
    result_file = tmp_path / "world.json"
    node, executor, tx, cmd = fake_pair(ros_context, "late_robots")
    frames_of_1: list[int] = []
    answered_1 = {"at_state": None}
    states: list[int] = []

    def answer(rid: int, tick: int) -> None:
        tx[rid].publish(nav(tick, rid, role=NavMessage.ROLE_T if rid == 0 else NavMessage.ROLE_D,
                            emitting=rid == 0, cardinality=0, distance_m=0.0))
        cmd[rid].publish(twist(tick * PERIOD_NS))

    def on_frame(frame) -> None:
        if frame.robot_id == 1:
            frames_of_1.append(frame.tick)
            if len(frames_of_1) < 3:
                return  # silent: the link to robot 1 "has not matched" yet
            if answered_1["at_state"] is None:
                answered_1["at_state"] = len(states)
        answer(frame.robot_id, frame.tick)

    for rid in (0, 1):
        node.create_subscription(SensorFrame, f"/robot_{rid:02d}/sensors", on_frame, DATA_QOS)
    node.create_subscription(WorldState, "/world/state", lambda s: states.append(s.tick),
                             DATA_QOS)
    world = start("world_node", ros_env, tmp_path / "world.log",
                  "-p", f"roster_file:={roster_file}", "-p", "mode:=realtime",
                  "-p", f"timing.time_limit_s:={LIMIT_TICKS / 10}",
                  "-p", f"result_file:={result_file}", "-p", "markers_rate_hz:=0.0")
    try:
        waits.wait_until(lambda: world.poll() is not None, 120, "the world's exit",
                         step=lambda: executor.spin_once(timeout_sec=0.05))
        assert world.wait(timeout=30) == 0, (tmp_path / "world.log").read_text()
    finally:
        stop([world])
        node.destroy_node()
    result = json.loads(result_file.read_text())
    # Robot 1's first three frames were all tick 0: the world repeated the starting readings
    # and did not step while robot 1 was silent; no /world/state went out before its answer.
    assert frames_of_1[:3] == [0, 0, 0], frames_of_1[:5]
    assert answered_1["at_state"] == 0, states[:5]
    assert result["unresponsive"] == []
    assert result["outcome"] == "timeout" and result["ticks"] == LIMIT_TICKS
    assert result["events"][0]["kind"] == "TRIAL_STARTED"
