"""The Foxglove WebSocket side shared by the live bridge (nodes/foxglove_bridge_node.py) and
`swarm-nav bag replay --foxglove` (tools/replay.py): foxglove-sdk, no rclpy.

foxglove-sdk 0.30 speaks the `foxglove.sdk.v1` subprotocol (a client asking only for the older
`foxglove.websocket.v1` is refused; current Foxglove asks for both). A channel carries ROS 2
messages as their CDR bytes, described by the rosbag2 `ros2msg` definition text of the type,
exactly as foxglove_bridge and rosbag2 MCAP files describe them, so Foxglove decodes them itself.
"""

from __future__ import annotations

import threading

import foxglove

from swarm_nav.record.schema import ENCODING

DEFAULT_PORT = 8765  # Foxglove's default
SERVER_NAME = "swarm_nav"


def ros2msg_channel(topic: str, type_name: str, definition: str) -> foxglove.Channel:
    """A channel of CDR messages of the ROS 2 type `pkg/msg/Type` with its .msg definition."""
    return foxglove.Channel(
        topic, message_encoding="cdr",
        schema=foxglove.Schema(name=type_name, encoding=ENCODING, data=definition.encode()))


class Viewers(foxglove.ServerListener):
    """What the server's clients have asked for, and latched channels for late viewers.

    - `first_subscription` is set once any client has subscribed to a channel (a replay waits
      for its viewer before it starts).
    - A latched channel is one whose ROS publishers offer transient-local durability (`/map`):
      ROS hands its last message to a subscriber that joins late, and Foxglove, which connects
      whenever its user opens it, expects the same. `log()` keeps the last message of a
      latched channel, and a client that subscribes to it is sent that message at once, with
      its original log time. The SDK logs to every subscriber of a channel, so a client
      already subscribed receives that message again (the same map, the same time: Foxglove
      shows it once).
    """

    def __init__(self) -> None:
        self.first_subscription = threading.Event()
        self._latched: dict[int, foxglove.Channel] = {}
        self._last: dict[int, tuple[bytes, int]] = {}

    def latch(self, channel: foxglove.Channel) -> None:
        self._latched[channel.id()] = channel

    def log(self, channel: foxglove.Channel, data: bytes, log_time: int) -> None:
        """channel.log, and the message kept first if the channel is latched (a client that
        subscribes between the two gets it twice, never not at all)."""
        if channel.id() in self._latched:
            self._last[channel.id()] = (data, log_time)
        channel.log(data, log_time=log_time)

    def on_subscribe(self, client, channel) -> None:  # the SDK's thread
        self.first_subscription.set()
        last = self._last.get(channel.id)
        if last is not None:
            self._latched[channel.id].log(last[0], log_time=last[1])


def start_server(host: str, port: int,
                 listener: foxglove.ServerListener | None = None) -> foxglove.WebSocketServer:
    """A WebSocket server that also broadcasts time (the `time` capability: the sender's clock,
    sim time or a bag's log time, drives Foxglove's timeline). ValueError, one line, when it
    cannot listen (a port in use)."""
    try:
        return foxglove.start_server(name=SERVER_NAME, host=host, port=port,
                                     capabilities=[foxglove.Capability.Time],
                                     server_listener=listener)
    except Exception as exc:  # the SDK raises its own error type for a busy port
        raise ValueError(f"cannot serve Foxglove WebSocket on {host}:{port}: {exc}") from None
