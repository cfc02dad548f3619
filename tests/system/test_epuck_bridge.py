"""epuck_bridge as a real process: the whole chain world (playing the e-puck drivers) ->
epuck_bridge -> robot_node -> epuck_bridge -> world, and bad driver data."""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import rclpy
import waits
from geometry_msgs.msg import Twist, TwistStamped
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosbags.highlevel import AnyReader
from sensor_msgs.msg import Range
from std_msgs.msg import Header
from swarm_nav_msgs.msg import IrReception, IrReceptionArray, NavMessage, SensorFrame

from swarm_nav.core.params import ControllerParams, TimingParams, WorldParams
from swarm_nav.core.roster import roster_from_dicts
from swarm_nav.experiment.processes import run_trial_processes
from swarm_nav.experiment.trial import RuntimeOptions, TrialSpec

# T and D 0.36 m apart (within IR range: D homes in on T's range and bearing) and four foragers
# out of the way; D needs a few seconds of wall time to touch T, realtime as on hardware.
ROSTER = roster_from_dicts([
    {"id": 0, "role": "T", "x": 0.5, "y": 0.5, "theta": 0.0},
    {"id": 1, "role": "D", "x": 0.2, "y": 0.3, "theta": 3.0},
    {"id": 2, "role": "F", "x": -0.6, "y": -0.6, "theta": 0.0},
    {"id": 3, "role": "F", "x": -0.6, "y": 0.6, "theta": 1.0},
    {"id": 4, "role": "F", "x": 0.6, "y": -0.6, "theta": 2.0},
    {"id": 5, "role": "F", "x": -0.1, "y": -0.3, "theta": 0.5},
])


def test_six_robots_through_emulated_drivers_and_bridges_d_reaches_t(tmp_path: Path) -> None:
    world = WorldParams(timing=TimingParams(time_limit_s=60.0))
    spec = TrialSpec("chain", "cardinality", 6, 0, 0, 11, ROSTER, world, ControllerParams())
    options = RuntimeOptions(mode="realtime", emulate="epuck_ros2", trial_wall_timeout_s=180.0,
                             shutdown_timeout_s=30.0)  # a loaded machine may fsync slowly
    result = run_trial_processes(spec, tmp_path / "trial", options)
    assert result["outcome"] == "reached", (result["problems"], result["events"])
    assert result["time_to_target_s"] < 60.0
    # A node whose middleware teardown hung (exit -14 after its results: nodes/drain.py) is
    # in result["teardown_hangs"]; anything else is a problem and a failure.
    assert not result["problems"], result["problems"]
    bridges = {b["robot_id"]: b for b in result["bridges"]}
    assert sorted(bridges) == list(range(6))
    for b in bridges.values():
        assert b["frames"] > 10 and b["commands_forwarded"] > 10, b
        assert b["dropped_driver_messages"]["total"] == 0, b
    # T's messages went out through its bridge to its (emulated) board, and D heard them in
    # the frames its bridge built; D (which does not transmit) handed nothing to its board.
    assert bridges[0]["transmissions_forwarded"] > 10
    assert bridges[1]["receptions"] > 10 and bridges[1]["transmissions_forwarded"] == 0
    # The drivers' topics are in the bag with the standard types, decoded by rosbags.
    with AnyReader([tmp_path / "trial" / "bag"]) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        assert types["/robot_01/epuck/ps0"] == "sensor_msgs/msg/Range"
        assert types["/robot_01/epuck/cmd_vel"] == "geometry_msgs/msg/Twist"
        assert types["/robot_01/cmd_vel"] == "geometry_msgs/msg/TwistStamped"
        conns = [c for c in reader.connections if c.topic == "/robot_01/rab/receptions"]
        heard = [reader.deserialize(raw, c.msgtype) for c, _, raw in reader.messages(conns)]
    assert any(r.message.sender_id == 0 for msg in heard for r in msg.receptions)


ROBOT_ID = 4
NS = f"/robot_{ROBOT_ID:02d}"
GOOD = float(np.float32(0.02))  # Range.range is a float32
STALE = 4  # periods (0.4 s) of silence make a sensor stale
RELIABLE = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)


def _spawn(module: str, env: dict, *args: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", f"swarm_nav.nodes.{module}", "--ros-args", "-r", f"__ns:={NS}",
         "-p", f"robot_id:={ROBOT_ID}", *args],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def test_bad_driver_data_is_dropped_and_counted_and_the_robot_keeps_running(
        ros_env, ros_context, tmp_path: Path) -> None:
    """This process plays the e-puck driver and the board: NaN ranges on ps1, an out-of-order
    stamp on ps2, ps3 falls silent half way; the frames the robot gets never hold a NaN, ps3
    reads "nothing in range" once silent, and the robot answers every frame throughout."""
    env = dict(ros_env, ROS_LOG_DIR=str(tmp_path / "ros"))
    bridge = _spawn("epuck_bridge_node", env, "-p", f"summary_file:={tmp_path / 'bridge.json'}",
                    "-p", f"stale_after_periods:={STALE}")
    robot = _spawn("robot_node", env, "-p", "role:=F",
                   "-p", f"summary_file:={tmp_path / 'robot.json'}")
    node = rclpy.create_node("fake_epuck_driver", context=ros_context)
    executor = rclpy.executors.SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    frames: list[SensorFrame] = []
    twists: list[tuple[float, Twist]] = []
    ranges = [node.create_publisher(Range, f"{NS}/epuck/ps{i}", 10) for i in range(8)]
    board = node.create_publisher(IrReceptionArray, f"{NS}/rab/receptions", 10)
    node.create_subscription(SensorFrame, f"{NS}/sensors", frames.append, RELIABLE)
    node.create_subscription(Twist, f"{NS}/epuck/cmd_vel",
                             lambda m: twists.append((time.monotonic(), m)), 10)
    # The robot's own answers, each stamped with the frame it answers (reliable, as it sends).
    answered: set[int] = set()
    node.create_subscription(TwistStamped, f"{NS}/cmd_vel",
                             lambda m: answered.add(_ns(m.header.stamp)), RELIABLE)
    sent = {"nan": 0, "old": 0}

    def publish_all(k: int, silent: set[int], clean: bool = False) -> None:
        for i, pub in enumerate(ranges):
            if i in silent:
                continue
            nan = not clean and i == 1 and k % 2 == 1
            value = math.nan if nan else 0.02
            sent["nan"] += nan
            pub.publish(Range(header=Header(stamp=_stamp(k)), range=value, min_range=0.0,
                              max_range=0.04, field_of_view=0.26))
        if not clean and k % 5 == 4:  # an old reading arrives late on ps2
            ranges[2].publish(Range(header=Header(stamp=_stamp(k - 3)), range=0.001,
                                    min_range=0.0, max_range=0.04))
            sent["old"] += 1
        board.publish(IrReceptionArray(header=Header(stamp=_stamp(k)), robot_id=ROBOT_ID,
                                       receptions=[_t_reception(k)]))

    try:
        # Every publisher matched, each topic is discovered on its own: a NaN sent on ps1
        # before the bridge's ps1 subscription matched would be lost, not dropped and counted.
        waits.wait_until(lambda: (all(p.get_subscription_count() >= 1 for p in [*ranges, board])
                                  and node.count_subscribers(f"{NS}/sensors") >= 2), 30,
                         "the bridge and the robot subscribed", bridge,
                         step=lambda: executor.spin_once(timeout_sec=0.05))
        # Our side matching first does not mean the bridge's best-effort readers have matched
        # us: a sample sent in between is lost, not dropped and counted. So clean readings,
        # none of them counted, until a frame of the bridge shows that each of its nine readers
        # has taken one of ours: every sensor reads GOOD (unheard reads 0.04) and T is heard.
        k = 0

        def every_reader_heard_us() -> bool:
            return any(all(r == GOOD for r in f.proximity_m)
                       and any(rec.message.sender_id == 0 for rec in f.receptions)
                       for f in frames)

        def publish_clean() -> None:
            nonlocal k
            publish_all(k, set(), clean=True)
            k += 1
            stop = time.monotonic() + 0.05
            while time.monotonic() < stop:
                executor.spin_once(timeout_sec=0.01)

        waits.wait_until(every_reader_heard_us, 30, "a frame built from all our readings",
                         bridge, step=publish_clean)
        silent_since = None
        end = time.monotonic() + 3.3
        while time.monotonic() < end:
            if silent_since is None and time.monotonic() > end - 1.8:
                silent_since = time.monotonic()
            publish_all(k, {3} if silent_since else set())
            k += 1
            stop = time.monotonic() + 0.05
            while time.monotonic() < stop:
                executor.spin_once(timeout_sec=0.01)
        stopped_wall = time.time()
        # Let the bridge take what was just sent (its subscriptions are best effort, and a
        # loaded machine delays it): three more of its periods, each of which drains every
        # ready subscription, before it is stopped.
        settled = len(frames) + 3
        deadline = time.monotonic() + 10
        while len(frames) < settled and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        # The frames the robot is held to answer: every one up to the last seen here, once its
        # answer to that one has come back (the bridge goes on building frames until it is
        # stopped, together with the robot: those after it may go unanswered).
        held = list(frames)
        waits.wait_until(lambda: _ns(held[-1].header.stamp) in answered, 20,
                         "the robot's answer to the last frame seen", robot,
                         step=lambda: executor.spin_once(timeout_sec=0.05))
    finally:
        outs = [out for _, out, _ in waits.stop_output([robot, bridge], signal.SIGINT, 40)]
        node.destroy_node()
    assert waits.stopped_cleanly(robot.returncode), outs
    assert waits.stopped_cleanly(bridge.returncode), outs
    summary = json.loads((tmp_path / "bridge.json").read_text())
    dropped = summary["dropped_driver_messages"]["by_reason"]
    # Every NaN and every late reading reached the bridge and was dropped and counted (the test's
    # own reliable publishers: none is lost on loopback).
    assert dropped == {"nan_range": sent["nan"], "out_of_order_stamp": sent["old"]}, summary
    stale = summary["stale_inputs"]["by_reason"]
    assert stale.get("ps3", 0) >= 3 and stale.get("ps3", 0) > stale.get("ps0", 0), summary
    assert all(not any(math.isnan(v) for v in f.proximity_m) for f in frames)
    # Each reading is the last good one, or "nothing in range" (0.04) when this process was
    # too slow to publish within STALE periods on a loaded machine: never the late 1 mm on ps2.
    assert all(f.proximity_m[i] in (GOOD, 0.04) for f in frames for i in range(8))
    assert sum(f.proximity_m[2] == GOOD for f in frames) > 20
    # Half a second after ps3 fell silent (STALE periods and more), it reads nothing in range.
    late = [f for f in frames
            if _wall(silent_since) + 0.1 * STALE + 0.5 < _secs(f.header.stamp) < stopped_wall]
    assert late and all(f.proximity_m[3] == 0.04 for f in late)
    assert any(f.proximity_m[0] == GOOD for f in late)  # while the others still talk
    # The robot answered every frame: its commands kept reaching the driver after ps3 stopped.
    robot_summary = json.loads((tmp_path / "robot.json").read_text())
    stamps = [_ns(f.header.stamp) for f in held]
    first = next(i for i, s in enumerate(stamps) if s in answered)  # our reader matched by then
    assert [s for s in stamps[first:] if s not in answered] == []
    assert robot_summary["ticks"] >= len(stamps) - first and robot_summary["ticks"] > 20
    assert sum(1 for when, _ in twists if when > silent_since + 0.5) >= 5
    assert any(f.receptions and f.receptions[0].message.sender_id == 0 for f in frames)


def _stamp(k: int):
    return rclpy.time.Time(nanoseconds=1_000_000_000 + k * 50_000_000).to_msg()


def _ns(stamp) -> int:
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def _secs(stamp) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


def _wall(monotonic_s: float) -> float:
    return time.time() - (time.monotonic() - monotonic_s)


def _t_reception(k: int) -> IrReception:
    nav = NavMessage(tick=k, sender_id=0, role=NavMessage.ROLE_T, emitting=True,
                     cardinality=0, freshness=k, distance_m=0.0)
    return IrReception(message=nav, range_m=0.3, bearing_rad=0.4)
