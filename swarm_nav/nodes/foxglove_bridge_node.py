"""foxglove_bridge_node: every topic of the ROS graph served live to Foxglove over WebSocket.

What foxglove_bridge does for a ROS 2 graph, built on the Foxglove SDK from PyPI (foxglove-sdk:
the WebSocket server and its protocol are Foxglove's own code; no apt ROS is needed):
- Each topic with a publisher becomes a channel: message encoding `cdr`, schema `ros2msg` with
  the rosbag2 definition text of its type (swarm_nav/record/schema.py, the same text our bags
  carry), so Foxglove decodes every message itself.
- Subscriptions are raw (`raw=True`): the CDR bytes go to the client as DDS delivered them, with
  no conversion; their QoS adapts to the publishers' offers, as the recorder's does.
- Latched topics: a topic whose publishers offer transient-local durability (`/map`) keeps
  its last message, sent to every client that subscribes later (foxglove_ws.Viewers), as
  ROS gives a late subscriber the last message of a transient-local publisher.
- Time: the server advertises the `time` capability and broadcasts the newest /clock, and every
  message is logged at that sim time, so Foxglove's timeline, plots and marker stamps all run
  on the trial's sim time (foxglove_bridge does the same with use_sim_time). Before the first
  /clock the log time is 0.
- New topics are found by polling the graph every `discovery_period_s`; the bridge never waits
  for anyone, so the lockstep's tick barrier does not notice it, and a slow or misbehaving
  client only loses messages of its own (the SDK buffers per client and drops the oldest).
- A lockstep-style node: no executor, one DrainLoop takes every ready message; SIGINT/SIGTERM
  stop it cleanly (nodes/drain.py StopSignals).

Run: `ros2 run swarm_nav foxglove_bridge_node --ros-args -p port:=8765`, then in Foxglove: Open
connection, Foxglove WebSocket, ws://localhost:8765 (layout: config/foxglove/swarm_nav.json).
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import Any

from rclpy.node import Node

from swarm_nav.nodes.drain import (
    DrainLoop,
    StopSignals,
    lockstep_node_options,
    run_node,
    teardown,
)
from swarm_nav.nodes.foxglove_ws import DEFAULT_PORT, Viewers, ros2msg_channel, start_server
from swarm_nav.nodes.message_types import message_class
from swarm_nav.nodes.qos import adapted_policies, subscription_qos
from swarm_nav.nodes.ros_params import declare
from swarm_nav.record import cdr, schema

CLOCK_TYPE = "rosgraph_msgs/msg/Clock"


class FoxgloveBridgeNode(Node):
    def __init__(self, stop: StopSignals) -> None:
        super().__init__("foxglove_bridge", **lockstep_node_options())
        self.host = declare(self, "host", "127.0.0.1",
                            "address to listen on (127.0.0.1: this machine only)")
        self.port = declare(self, "port", DEFAULT_PORT, "WebSocket port (Foxglove's default)")
        self.discovery_period_s = declare(
            self, "discovery_period_s", 0.5, "wall seconds between looks for new topics")
        self.qos_depth = declare(self, "qos_depth", 100, "history depth of each subscription")
        if not 1 <= self.port <= 65535:
            raise ValueError(f"parameter port: {self.port}; must be in 1..65535")
        if not self.discovery_period_s > 0:
            raise ValueError(f"parameter discovery_period_s: {self.discovery_period_s}; "
                             f"must be > 0")
        self.channels: dict[str, Any] = {}  # foxglove.Channel by topic
        self.skipped: set[str] = set()
        self.sim_time_ns = 0
        self.forwarded = 0
        self.viewers = Viewers()  # latched channels (/map) reach viewers that join late
        self.server = start_server(self.host, self.port, self.viewers)
        self.loop = DrainLoop(self, stop)
        self.get_logger().info(f"serving Foxglove WebSocket on ws://{self.host}:{self.port}")

    # --- discovery ----------------------------------------------------------------------------

    def _skip(self, topic: str, why: str) -> None:
        self.skipped.add(topic)
        self.get_logger().warning(f"not serving {topic}: {why}")

    def discover(self) -> None:
        for topic, _types in self.get_topic_names_and_types():
            if topic in self.channels or topic in self.skipped:
                continue
            infos = self.get_publishers_info_by_topic(topic)
            if not infos:
                continue  # only subscribers so far: nothing to forward
            type_name = infos[0].topic_type
            try:
                msg_type = message_class(type_name)
                definition = schema.message_definition(type_name)
            except (LookupError, ValueError) as exc:
                self._skip(topic, str(exc))
                continue
            channel = ros2msg_channel(topic, type_name, definition)
            reliable, transient = adapted_policies(
                i for i in infos if i.topic_type == type_name)
            if transient:
                self.viewers.latch(channel)
            forward: Callable[[bytes], None] = (
                self._on_clock if type_name == CLOCK_TYPE
                else self._forwarder(channel, latched=transient))
            if type_name == CLOCK_TYPE:
                self.clock_channel = channel
            self.create_subscription(msg_type, topic, forward,
                                     subscription_qos(reliable, transient, self.qos_depth),
                                     raw=True)
            self.channels[topic] = channel
            self.get_logger().info(f"serving {topic} [{type_name}]")

    # --- forwarding ---------------------------------------------------------------------------

    def _forwarder(self, channel: Any, latched: bool = False) -> Callable[[bytes], None]:
        if latched:  # kept for a viewer that subscribes later (foxglove_ws.Viewers)
            def forward_latched(data: bytes) -> None:
                self.viewers.log(channel, data, self.sim_time_ns)
                self.forwarded += 1
            return forward_latched
        log = channel.log

        def forward(data: bytes) -> None:
            log(data, log_time=self.sim_time_ns)
            self.forwarded += 1
        return forward

    def _on_clock(self, data: bytes) -> None:
        try:
            now_ns = cdr.decode_clock(data)
        except cdr.CdrError:
            return  # a malformed /clock moves no time; Foxglove still gets nothing worse
        if now_ns > self.sim_time_ns:
            self.sim_time_ns = now_ns
            self.server.broadcast_time(now_ns)
        self.clock_channel.log(data, log_time=self.sim_time_ns)
        self.forwarded += 1

    # --- loop ---------------------------------------------------------------------------------

    def run(self) -> None:
        next_discovery = 0.0
        while True:
            now = time.monotonic()
            if now >= next_discovery:
                self.discover()
                next_discovery = now + self.discovery_period_s
            self.loop.spin_once(next_discovery - now)

    def close(self) -> str:
        self.server.stop()
        for channel in self.channels.values():
            channel.close()
        return (f"foxglove_bridge: forwarded {self.forwarded} messages on "
                f"{len(self.channels)} topics")

    def finish(self, status: str) -> None:
        print(self.close(), flush=True)

    def teardown(self) -> None:
        teardown(self.loop, [self])


def main(args: list[str] | None = None) -> int:
    # A ValueError, exit 2: bad parameters, or the port is taken.
    return run_node(FoxgloveBridgeNode, "foxglove_bridge_node", args)


if __name__ == "__main__":
    sys.exit(main())
