"""The rosbag2 bag of an in-process trial: the topics a process run records, the same bytes.

Every message is encoded with the project's CDR codec (record/cdr.py), the codec the world and
robot nodes publish with, so /world/state, the sensor frames, /swarm/tx, cmd_vel, /clock and
the events are byte for byte what a process run of the same trial carries. Channels, schemas,
type hashes and the offered QoS are those of the ROS graph (one profile per publisher, as rmw
reports them), so `swarm-nav bag info`, `metrics --check`, `render`, `replay`, rosbags and
mcap_ros2 read the bag unchanged.

Time (decision). log_time and publish_time are the SIM time of the tick a message belongs to
(ns; tick k at k x control period): there is no wall clock worth recording in a run that takes
milliseconds per sim second. A process bag's log_time is the wall-clock receive time instead
(recorder_node.py); tools read the tick from header.stamp in both. metadata.yaml's custom_data
says which (`log_time`).

What a process bag has and this one has not: /rosout and /parameter_events (no nodes), and
/world/markers (a viewer aid the world publishes at a wall-clock rate, about 5 Hz, whatever
the sim speed: there is no wall clock to pace it by here, and no viewer). With a map both have
/map, once at time 0.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

from swarm_nav.core import types as t
from swarm_nav.record import cdr
from swarm_nav.record.writer import DURATION_INFINITE_NS, BagWriter, qos_profiles_yaml

NAV_TYPE = "swarm_nav_msgs/msg/NavMessage"
FRAME_TYPE = "swarm_nav_msgs/msg/SensorFrame"
STATE_TYPE = "swarm_nav_msgs/msg/WorldState"
EVENT_TYPE = "swarm_nav_msgs/msg/TrialEvent"
TWIST_TYPE = "geometry_msgs/msg/TwistStamped"
CLOCK_TYPE = "rosgraph_msgs/msg/Clock"


def offered_qos(spec: Mapping[str, object], publishers: int = 1) -> str:
    """A publisher's offered QoS as rmw reports it (history unknown, depth 0, infinite
    durations: what a process run's recorder writes), once per publisher."""
    infinite = {"sec": DURATION_INFINITE_NS // 10**9, "nsec": DURATION_INFINITE_NS % 10**9}
    one = {"history": "unknown", "depth": 0, "reliability": spec["reliability"],
           "durability": spec["durability"], "deadline": infinite, "lifespan": infinite,
           "liveliness": "automatic", "liveliness_lease_duration": infinite,
           "avoid_ros_namespace_conventions": False}
    return qos_profiles_yaml([one] * publishers)


class SimBag:
    """A Tap (inprocess.Tap) that writes the trial's bag in `bag_dir`."""

    def __init__(self, bag_dir: Path, roster: Sequence[t.RobotSpec], period_s: float,
                 map_path: str = "") -> None:
        """map_path: the arena's map, written once on /map at tick 0 (record/mapgrid.py)."""
        self._period_ns = round(period_s * 1e9)
        self._writer = BagWriter(bag_dir, custom_data={
            "recorded_by": "swarm_nav in-process runner",
            "log_time": "sim time of the message's tick (header.stamp)"})
        data = offered_qos(t.DATA_QOS_SPEC)
        w = self._writer
        w.add_topic(t.CLOCK_TOPIC, CLOCK_TYPE, data, type_hash=None)
        w.add_topic(t.STATE_TOPIC, STATE_TYPE, data, type_hash=None)
        w.add_topic(t.EVENTS_TOPIC, EVENT_TYPE, offered_qos(t.EVENTS_QOS_SPEC), type_hash=None)
        w.add_topic(t.TX_TOPIC, NAV_TYPE, offered_qos(t.DATA_QOS_SPEC, len(roster)),
                    type_hash=None)
        ids = sorted(r.robot_id for r in roster)
        self._sensors = {rid: f"{t.robot_namespace(rid)}/sensors" for rid in ids}
        self._cmd = {rid: f"{t.robot_namespace(rid)}/cmd_vel" for rid in ids}
        for rid in ids:
            w.add_topic(self._sensors[rid], FRAME_TYPE, data, type_hash=None)
            w.add_topic(self._cmd[rid], TWIST_TYPE, data, type_hash=None)
        if map_path:
            from swarm_nav.core.rosmap import load_map
            from swarm_nav.record.mapgrid import (
                MAP_QOS_SPEC,
                MAP_TOPIC,
                MAP_TYPE,
                encode_occupancy_grid,
            )
            w.add_topic(MAP_TOPIC, MAP_TYPE, offered_qos(MAP_QOS_SPEC), type_hash=None)
            w.write(MAP_TOPIC, encode_occupancy_grid(load_map(map_path)), 0)

    def on_events(self, events: Sequence[t.TrialEvent]) -> None:
        for event in events:
            stamp = event.tick * self._period_ns
            self._writer.write(t.EVENTS_TOPIC, cdr.encode_trial_event(event, self._period_ns),
                               stamp)

    def on_tick(self, tick: int, frames: Mapping[int, t.SensorFrame],
                snapshot: t.WorldSnapshot) -> None:
        # The order the world publishes in: the frames, then /clock and /world/state.
        stamp = tick * self._period_ns
        write = self._writer.write
        for rid, frame in frames.items():
            write(self._sensors[rid], cdr.encode_sensor_frame(frame, self._period_ns), stamp)
        write(t.CLOCK_TOPIC, cdr.encode_clock(stamp), stamp)
        write(t.STATE_TOPIC, cdr.encode_world_state(snapshot, self._period_ns), stamp)

    def on_replies(self, tick: int, transmissions: Mapping[int, t.NavPayload],
                   commands: Mapping[int, t.VelocityCommand]) -> None:
        stamp = tick * self._period_ns
        write = self._writer.write
        for payload in transmissions.values():
            write(t.TX_TOPIC, cdr.encode_nav(payload, stamp), stamp)
        for rid, command in commands.items():
            write(self._cmd[rid], cdr.encode_twist_stamped(command, rid, stamp), stamp)

    def close(self) -> None:
        self._writer.close()
