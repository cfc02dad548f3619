"""world_node: the simulated arena as a ROS node, in deterministic lockstep.

Tick k (docs/architecture.md §4): publish every robot's SensorFrame, then /clock and /world/state;
wait until every live robot has answered tick k with a NavMessage on /swarm/tx and a
TwistStamped on its cmd_vel (matched by tick, never by arrival order); step the world; go on.
A robot that has not answered after `unresponsive_timeout_s` of wall time is declared
unresponsive (TrialEvent), stopped, and no longer waited for. Those rules are
world/lockstep.py's LockstepBarrier; this node decodes what arrives, publishes what the barrier
asks for and spins. Its parameters: core/params.py WorldParams and core/runparams.py
WorldRunParams.

In `realtime` mode the world is paced by the wall clock instead and uses whatever command each
robot sent last (demos, hardware-in-the-loop); there is no determinism in that mode.
With `emulate:=epuck_ros2` (realtime only) it plays every robot's e-puck2 driver and IR board
instead (nodes/epuck_emulation.py): epuck_bridge nodes then stand between it and the robots.
"""

from __future__ import annotations

import signal
import sys
import time
from pathlib import Path

import yaml
from geometry_msgs.msg import TwistStamped
from nav_msgs.msg import OccupancyGrid
from rclpy.duration import Duration
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from swarm_nav_msgs.msg import NavMessage, SensorFrame, TrialEvent, WorldState
from visualization_msgs.msg import MarkerArray

from swarm_nav.core import types as t
from swarm_nav.core.files import write_json_atomic
from swarm_nav.core.params import WorldParams
from swarm_nav.core.roster import roster_from_dicts
from swarm_nav.core.runparams import WorldRunParams, check_run_params
from swarm_nav.core.validation import DropCounter
from swarm_nav.nodes import convert
from swarm_nav.nodes.drain import (
    INTERRUPTED,
    DrainLoop,
    StopSignals,
    lockstep_node_options,
    run_node,
    teardown,
)
from swarm_nav.nodes.epuck_emulation import EpuckDriverEmulation
from swarm_nav.nodes.markers import build_markers
from swarm_nav.nodes.qos import DATA_QOS, EVENTS_QOS, profile
from swarm_nav.nodes.ros_params import declare_dataclass
from swarm_nav.record import cdr
from swarm_nav.record.mapgrid import MAP_QOS_SPEC, MAP_TOPIC, encode_occupancy_grid
from swarm_nav.testhold import armed
from swarm_nav.world.lockstep import LockstepBarrier
from swarm_nav.world.world import World, validate_roster

# What the event that ended the trial makes of it (trial.json says the same).
OUTCOMES = {t.EventKind.TARGET_REACHED: "reached", t.EventKind.TIMEOUT: "timeout",
            t.EventKind.TRIAL_ABORTED: "interrupted"}
MARKERS_MAX_SHARE = 0.05  # of the wall time, at most, spent on /world/markers (_publish_tick)


class WorldNode(Node):
    def __init__(self, stop: StopSignals) -> None:
        super().__init__("world", **lockstep_node_options())
        self.params: WorldParams = declare_dataclass(self, WorldParams())
        run: WorldRunParams = declare_dataclass(self, WorldRunParams())
        check_run_params(run)
        self.settings = run

        self.roster = self._load_roster(run)
        validate_roster(self.params, self.roster)
        self.world = World(self.params, self.roster, self.settings.seed,
                           avoid_distance_m=self.settings.avoid_distance_m)
        self.period_ns = round(self.params.timing.control_period_s * 1e9)
        self.drops = DropCounter()
        self.ids = [r.robot_id for r in self.roster]

        self.clock_pub = self.create_publisher(Clock, t.CLOCK_TOPIC, DATA_QOS)
        self.state_pub = self.create_publisher(WorldState, t.STATE_TOPIC, DATA_QOS)
        self.markers_pub = self.create_publisher(MarkerArray, t.MARKERS_TOPIC, 10)
        self.events_pub = self.create_publisher(TrialEvent, t.EVENTS_TOPIC, EVENTS_QOS)
        self.map_pub = None
        if self.params.arena.map:  # once, transient local: a late viewer or recorder gets it
            from swarm_nav.core.rosmap import load_map
            self.map_pub = self.create_publisher(OccupancyGrid, MAP_TOPIC, profile(MAP_QOS_SPEC))
            self.map_pub.publish(encode_occupancy_grid(load_map(self.params.arena.map)))
        self.barrier = LockstepBarrier(self.ids, self.period_ns, self.drops,
                                       run.unresponsive_timeout_s, run.resend_period_s)
        self.sensor_pubs = {}
        self.emulation = None
        if self.settings.emulate == "epuck_ros2":
            self.emulation = EpuckDriverEmulation(
                self, self.ids, self.params.proximity.range_m, self.barrier.commands, self.drops)
        else:
            self.sensor_pubs = {
                rid: self.create_publisher(
                    SensorFrame, f"{t.robot_namespace(rid)}/sensors", DATA_QOS)
                for rid in self.ids
            }
            self.create_subscription(NavMessage, t.TX_TOPIC, self._on_tx, DATA_QOS, raw=True)
            for rid in self.ids:
                self.create_subscription(
                    TwistStamped, f"{t.robot_namespace(rid)}/cmd_vel",
                    lambda data, rid=rid: self._on_cmd(rid, data), DATA_QOS, raw=True)
        self.loop = DrainLoop(self, stop)
        # Test-only, None unless SWARM_NAV_TEST_HOLD_AT_TICK is set (swarm_nav/testhold.py); the
        # marker goes beside the result file, in the trial's directory.
        self.test_hold = (armed(Path(run.result_file).parent, wait=self.loop.spin_once)
                          if run.result_file else None)
        self.stop = stop
        self.wall_start = time.monotonic()
        self.first_tick_wall: float | None = None
        self.first_tick_unix: float | None = None
        self.last_tick_wall: float | None = None
        self.next_markers_wall = 0.0
        self.markers_sent = False  # the first frame starts with DELETEALL (nodes/markers.py)
        self.get_logger().info(
            f"{len(self.ids)} robots, seed {self.settings.seed}, mode {self.settings.mode}, "
            f"IR range {self.params.medium.ir_range_m} m")

    # --- parameters ---------------------------------------------------------------------------

    @staticmethod
    def _load_roster(run: WorldRunParams) -> tuple[t.RobotSpec, ...]:
        if run.roster_file:
            # libyaml's parser where PyYAML has it: the pure-Python one took seconds of the
            # start-up for a roster of 96 robots.
            loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
            data = yaml.load(Path(run.roster_file).read_text(), Loader=loader)
            return roster_from_dicts(data["robots"])
        poses = run.robot_poses
        return roster_from_dicts(
            {"id": i, "role": r, "x": poses[3 * k], "y": poses[3 * k + 1],
             "theta": poses[3 * k + 2]}
            for k, (i, r) in enumerate(zip(run.robot_ids, run.robot_roles, strict=True)))

    # --- inbound ------------------------------------------------------------------------------

    # The per-tick messages travel as CDR bytes through record/cdr.py: building rclpy message
    # objects cost about 1 ms of the world's time per tick at 12 robots, the codec 0.06 ms.

    def _on_tx(self, data: bytes) -> None:
        payload = cdr.decode_nav(data)
        if isinstance(payload, str):
            self.drops.add(payload)
        else:
            self.barrier.offer_transmission(payload)

    def _on_cmd(self, robot_id: int, data: bytes) -> None:
        decoded = cdr.decode_twist_stamped(data)
        if isinstance(decoded, str):
            self.drops.add(decoded)
            return
        self.barrier.offer_command(robot_id, *decoded)

    # --- outbound -----------------------------------------------------------------------------

    def _publish_tick(self, frames: dict[int, t.SensorFrame], snapshot: t.WorldSnapshot) -> None:
        # The frames first: they are the tick's critical path (every robot waits for its own),
        # while /clock and /world/state only feed the recorder and tools, so they go out while
        # the robots compute. Each publish costs about 50 us of CPU here.
        tick = self.world.tick
        self._publish_frames(frames)
        self.clock_pub.publish(cdr.encode_clock(tick * self.period_ns))
        self.state_pub.publish(cdr.encode_world_state(snapshot, self.period_ns))
        if self.settings.markers_rate_hz > 0:
            now = time.monotonic()
            if now >= self.next_markers_wall:
                self.markers_pub.publish(build_markers(
                    snapshot, self.period_ns, self.params.robot.radius_m,
                    self.params.medium.ir_range_m, first=not self.markers_sent))
                self.markers_sent = True
                # A MarkerArray costs about 0.15 ms of this node's time per robot (message
                # objects built and converted in Python): at 96 robots, markers at 5 Hz took
                # half the world's CPU, on the tick's critical path. So they get at most
                # MARKERS_MAX_SHARE of the wall time; small swarms still get markers_rate_hz.
                cost = time.monotonic() - now
                self.next_markers_wall = now + max(1.0 / self.settings.markers_rate_hz,
                                                   cost / MARKERS_MAX_SHARE)

    def _publish_frames(self, frames: dict[int, t.SensorFrame]) -> None:
        if self.emulation is not None:
            self.emulation.publish(frames, self.world.tick, self.period_ns)
        else:
            for rid, frame in frames.items():
                self.sensor_pubs[rid].publish(cdr.encode_sensor_frame(frame, self.period_ns))

    def _publish_events(self, events) -> None:
        for event in events:
            self.events_pub.publish(convert.event_to_msg(event, self.period_ns))
            self.get_logger().info(
                f"event {event.kind.name} at {event.sim_time_s:.1f} s"
                + (f" robot {event.robot_id}" if event.robot_id >= 0 else "")
                + (f": {event.detail}" if event.detail else ""))

    # --- start-up -----------------------------------------------------------------------------

    def counted_subscribers(self, topic: str) -> int:
        """Subscribers that count for start-up: all but those of `uncounted_subscriber`."""
        if not self.settings.uncounted_subscriber:
            return self.count_subscribers(topic)
        return sum(1 for info in self.get_subscriptions_info_by_topic(topic)
                   if info.node_name != self.settings.uncounted_subscriber)

    def _missing_endpoints(self) -> list[int]:
        extra = 1 if self.settings.expect_recorder else 0
        missing = []
        if self.emulation is not None:
            missing = self.emulation.missing(self.ids)
        else:
            for rid in self.ids:
                ns = t.robot_namespace(rid)
                if (self.counted_subscribers(f"{ns}/sensors") < 1 + extra
                        or self.count_publishers(f"{ns}/cmd_vel") < 1
                        or self.counted_subscribers(f"{ns}/cmd_vel") < 1 + extra):
                    missing.append(rid)
        if self.count_publishers(t.TX_TOPIC) < len(self.ids) - len(missing):
            # Some robot's /swarm/tx publisher is still unknown: wait for everybody.
            missing = missing or list(self.ids)
        if extra and (self.counted_subscribers(t.STATE_TOPIC) < 1
                      or self.counted_subscribers(t.CLOCK_TOPIC) < 1
                      or self.counted_subscribers(t.TX_TOPIC) < 2
                      or self.counted_subscribers(t.EVENTS_TOPIC) < 1):
            missing = missing or list(self.ids)
        return missing

    def wait_for_swarm(self) -> None:
        deadline = time.monotonic() + self.settings.startup_timeout_s
        missing = self._missing_endpoints()
        while missing and time.monotonic() < deadline:
            self.loop.spin_once(0.05)
            missing = self._missing_endpoints()
        for rid in missing:
            self._publish_events([self.world.mark_unresponsive(rid, "never came up")])

    def _wait_for_first_answers(self, frames: dict[int, t.SensorFrame]) -> None:
        """Real-time mode: the trial's clock starts once every robot has answered its first
        readings. The graph (wait_for_swarm) only says that every endpoint exists, not that
        every link between them has matched: in emulation the bridge's frames may not reach its
        robot_node for a second or more on a loaded machine, while the other robots already
        drive, and a T that starts talking late leaves a D that began within its range out of
        it. Until then the starting pose's readings go out every period, as a driver publishes
        before anyone listens, and nothing moves. A robot still silent after
        `startup_timeout_s` is declared unresponsive, as one that never came up is."""
        period = self.params.timing.control_period_s
        deadline = time.monotonic() + self.settings.startup_timeout_s

        def silent() -> list[int]:
            return [r for r in self.world.responsive_ids if r not in self.barrier.commands]

        while (waiting := silent()) and time.monotonic() < deadline:
            self._publish_frames(frames)
            end = time.monotonic() + period
            while (remaining := end - time.monotonic()) > 0 and silent():
                self.loop.spin_once(remaining)
        for rid in waiting:
            self._publish_events([self.world.mark_unresponsive(
                rid, f"no answer to its first readings within "
                     f"{self.settings.startup_timeout_s:g} s")])

    # --- the loop -----------------------------------------------------------------------------

    def run(self) -> None:
        self.wait_for_swarm()
        frames, snapshot = self.world.sense(), self.world.snapshot()
        if self.settings.mode != "lockstep":
            self._wait_for_first_answers(frames)
        self._publish_events([self.world.start_event()])
        self.first_tick_wall = time.monotonic()
        self.first_tick_unix = time.time()
        self.get_logger().info(
            f"tick 0 after {self.first_tick_wall - self.wall_start:.2f} s of start-up")
        lockstep = self.settings.mode == "lockstep"
        step = self._lockstep_replies if lockstep else self._realtime_replies
        hold_tick = None if self.test_hold is None else self.test_hold.tick
        while not self.world.finished:
            if self.world.tick == hold_tick:
                self.test_hold()  # spins until released; a stop signal raises Interrupted
            self._pace()
            self._publish_tick(frames, snapshot)
            commands, transmissions = step(frames)
            result = self.world.step(commands, transmissions)
            self.barrier.tick = self.world.tick
            frames, snapshot = result.frames, result.snapshot
            self._publish_events(result.events)
        self.last_tick_wall = time.monotonic()
        self._publish_tick(frames, snapshot)  # the final state, for the recorder and tools
        # Reliable delivery of the last messages before the process may exit.
        for pub in (self.state_pub, self.events_pub):
            pub.wait_for_all_acked(Duration(seconds=2.0))
        if not self.settings.exit_on_finish:
            while True:
                self.loop.spin_once(1.0)

    def _lockstep_replies(self, frames):
        barrier = self.barrier
        barrier.open(self.world.responsive_ids, time.monotonic())
        while not (poll := barrier.poll(time.monotonic())).done:
            # A frame may have been published before the robot's reader matched.
            for rid in poll.resend:
                if rid in frames:
                    self.sensor_pubs[rid].publish(
                        cdr.encode_sensor_frame(frames[rid], self.period_ns))
            self.loop.spin_once(barrier.wait_s)
        for rid in poll.unresponsive:
            self._publish_events([self.world.mark_unresponsive(
                rid, barrier.unresponsive_detail())])
        return barrier.replies(self.world.responsive_ids)

    def _pace(self) -> None:
        """Paced lockstep (a live view): tick k goes out no earlier than k periods / rate after
        tick 0. Only the wall time of a tick changes, never what happens in it."""
        rate = self.settings.realtime_rate
        if self.settings.mode != "lockstep" or rate <= 0:
            return
        due = self.first_tick_wall + self.world.tick * self.params.timing.control_period_s / rate
        while (remaining := due - time.monotonic()) > 0:
            self.loop.spin_once(remaining)  # stays responsive to a stop signal

    def _realtime_replies(self, frames):
        deadline = time.monotonic() + (self.params.timing.control_period_s
                                       / (self.settings.realtime_rate or 1.0))
        self.barrier.transmissions.clear()
        while (remaining := deadline - time.monotonic()) > 0:
            self.loop.spin_once(remaining)
        if self.emulation is not None:
            return dict(self.barrier.commands), self.emulation.transmissions(self.world.tick)
        return dict(self.barrier.commands), dict(self.barrier.transmissions)

    def abort(self) -> None:
        """Stopped from outside before the referee ended the trial: TRIAL_ABORTED goes out (the
        recorder, stopped after the world, records it) and into the result file."""
        signum = self.stop.requested
        how = f"stopped by {signal.Signals(signum).name}" if signum else "stopped from outside"
        event = self.world.abort(how)
        if event is None:
            return
        self._publish_events([event])
        self.events_pub.wait_for_all_acked(Duration(seconds=2.0))

    # --- results ------------------------------------------------------------------------------

    def summary(self, status: str) -> dict:
        now = time.monotonic()
        first = self.first_tick_wall
        events = [
            {"kind": e.kind.name, "tick": e.tick, "sim_time_s": e.sim_time_s,
             "robot_id": e.robot_id, "detail": e.detail}
            for e in self.world.events
        ]
        ended = next((e for e in self.world.events if e.ends_trial), None)
        return {
            "status": status,
            "outcome": OUTCOMES.get(ended.kind, "error") if ended else "error",
            "ticks": self.world.tick,
            "sim_time_s": self.world.sim_time_s,
            "startup_s": (first - self.wall_start) if first else None,
            "first_tick_unix_s": self.first_tick_unix,
            # tick 0 to the referee's end (not the final flush that follows)
            "wall_run_s": ((self.last_tick_wall or now) - first) if first else None,
            "events": events,
            "unresponsive": [r for r in self.ids if r not in self.world.responsive_ids],
            "dropped_messages": self.drops.as_dict(),
            "crowding": self.world.crowding(),
        }

    def write_result(self, status: str) -> None:
        if not self.settings.result_file:
            return
        path = Path(self.settings.result_file)
        write_json_atomic(path, self.summary(status))

    def finish(self, status: str) -> None:
        if status == INTERRUPTED:
            self.abort()
        self.write_result(status)

    def teardown(self) -> None:
        teardown(self.loop, [self])


def main(args: list[str] | None = None) -> int:
    return run_node(WorldNode, "world_node", args)


if __name__ == "__main__":
    sys.exit(main())
