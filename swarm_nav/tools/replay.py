"""`swarm-nav bag replay`: publish a bag's messages again, as `ros2 bag play` does.

- Data: the recorded CDR bytes, published as they are (`Publisher.publish(bytes)`), so nothing
  is decoded and every installed message type works.
- QoS: what the recorded publishers offered (tools/bag.py `replay_qos`): reliable unless all
  were best effort, transient_local when all were, keep-last 100.
- Timing: message k goes out at start + (log_time_k - log_time_0) / rate. The recorder's
  log_time is the wall-clock receive time, so rate 1 reproduces the pace of the recording: a
  lockstep run recorded at 20x sim speed replays at 20x too; `--rate 0.05` shows it at about
  sim speed.
- /clock: the recorded /clock messages, at their recorded place in the stream (also when
  --topics leaves /clock out, unless --no-clock); a bag without /clock gets one synthesized from
  the log times at --clock-hz, as `ros2 bag play --clock` does. Consumers with use_sim_time see
  the recorded time either way.
- A bag whose recorder was killed is recovered into a temporary copy first (the original is
  never touched) and what was recovered is printed.
- `--foxglove [PORT]` (serve_foxglove): the same messages at the same pace, served over
  Foxglove WebSocket instead of published on ROS (no rclpy).
"""

from __future__ import annotations

import fnmatch
import os
import sys
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any, TextIO

from swarm_nav.core.types import CLOCK_TOPIC
from swarm_nav.nodes.message_types import message_class
from swarm_nav.record.reader import Bag, BagInfo, BagMessage, BagReader, open_bag
from swarm_nav.tools.bag import ReplayQos, playable, replay_qos
from swarm_nav.tools.ros_env import ToolError, init_rclpy

CLOCK_TYPE = "rosgraph_msgs/msg/Clock"


def select_topics(info: BagInfo, patterns: Iterable[str] | None) -> list[str]:
    """The bag's topics named by `patterns` (exact names or fnmatch patterns); all without."""
    available = sorted(info.topics)
    if not patterns:
        return available
    chosen: list[str] = []
    for pattern in patterns:
        matches = [t for t in available if t == pattern or fnmatch.fnmatchcase(t, pattern)]
        if not matches:
            raise ToolError(f"--topics {pattern}: not in the bag (it has {', '.join(available)})")
        chosen += [m for m in matches if m not in chosen]
    return sorted(chosen)


def _qos_profile(qos: ReplayQos) -> Any:
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=qos.depth,
        reliability=ReliabilityPolicy.RELIABLE if qos.reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=(DurabilityPolicy.TRANSIENT_LOCAL if qos.transient_local
                    else DurabilityPolicy.VOLATILE))


@dataclass
class ReplayResult:
    published: dict[str, int] = field(default_factory=dict)
    skipped: dict[str, str] = field(default_factory=dict)
    loops: int = 0
    wall_s: float = 0.0
    synthesized_clock: int = 0

    @property
    def message_count(self) -> int:
        return sum(self.published.values())


class _Clock:
    """A /clock synthesized from the log times when the bag has none."""

    def __init__(self, publisher: Any, clock_type: type, hz: float) -> None:
        self.publisher, self.clock_type = publisher, clock_type
        self.period_s = 1.0 / hz
        self.next_wall = 0.0
        self.count = 0

    def publish(self, bag_time_ns: int) -> None:
        from builtin_interfaces.msg import Time

        msg = self.clock_type(clock=Time(sec=bag_time_ns // 1_000_000_000,
                                         nanosec=bag_time_ns % 1_000_000_000))
        self.publisher.publish(msg)
        self.count += 1


Sleep = Callable[[float], None]  # time.sleep, or StopSignals.sleep (a stop cuts it short)


def _sleep_until(target: float, clock: _Clock | None, bag_time_at: Any, sleep: Sleep) -> None:
    while True:
        now = time.monotonic()
        if clock is not None and now >= clock.next_wall:
            clock.publish(bag_time_at(now))
            clock.next_wall = now + clock.period_s
        if now >= target:
            return
        wake = target if clock is None else min(target, clock.next_wall)
        sleep(max(0.0, wake - now))


def _play_once(send: Callable[[BagMessage], None], topics: set[str], bag: Bag,
               rate: float, clock: _Clock | None, result: ReplayResult,
               sleep: Sleep = time.sleep) -> None:
    """Every message of `topics` to `send`, message k at start + (log_time_k - log_time_0) /
    rate: the pacing of a replay, to ROS or to Foxglove alike."""
    first_log: int | None = None
    start = time.monotonic()

    def bag_time_at(wall: float) -> int:
        return (first_log or 0) + int((wall - start) * rate * 1e9)

    with open_bag(bag) as reader:
        for message in reader.messages(topics):
            if first_log is None:
                first_log = message.log_time_ns
            target = start + (message.log_time_ns - first_log) / 1e9 / rate
            _sleep_until(target, clock, bag_time_at, sleep)
            send(message)
            result.published[message.topic] = result.published.get(message.topic, 0) + 1
    if clock is not None and first_log is not None:
        clock.publish(bag_time_at(time.monotonic()))


def _say_recovered(source: Any, out: TextIO) -> None:
    if source.report is not None:
        out.write(f"bag {source.original} was not closed (recorder killed?); recovered a "
                  f"copy: {source.report}\n")
        out.flush()


def _wait_for_subscribers(publishers: dict[str, Any], clock: _Clock | None, topics: list[str],
                          timeout_s: float, err: TextIO, sleep: Sleep) -> None:
    """Block until each topic's publisher has matched a subscription (ros2 topic pub's
    --wait-matching-subscriptions): a fixed delay is a guess that a loaded machine can miss."""
    def matched(topic: str) -> bool:
        pub = publishers.get(topic) or (clock.publisher if clock is not None else None)
        return pub is not None and pub.get_subscription_count() >= 1

    deadline = time.monotonic() + timeout_s
    waiting = [t for t in topics if not matched(t)]
    while waiting:
        if time.monotonic() >= deadline:
            err.write(f"replay: no subscriber of {', '.join(waiting)} after {timeout_s:g} s: "
                      "replaying anyway\n")
            return
        sleep(0.02)  # matching happens in the middleware's threads: nothing to spin
        waiting = [t for t in waiting if not matched(t)]


def replay(bag: str | os.PathLike[str], domain_id: int | None = None, rate: float = 1.0,
           topics: list[str] | None = None, loop: bool = False, delay_s: float = 0.5,
           clock_hz: float = 40.0, publish_clock: bool = True,
           out: TextIO = sys.stdout, err: TextIO = sys.stderr,
           wait_for: list[str] | None = None, wait_timeout_s: float = 60.0) -> int:
    if not rate > 0:
        raise ToolError(f"--rate {rate}: must be > 0")
    if not clock_hz > 0:
        raise ToolError(f"--clock-hz {clock_hz}: must be > 0")
    with playable(bag) as source, BagReader(source.path) as reader:
        _say_recovered(source, out)
        info = reader.info
        selected = select_topics(info, topics)
        unknown = [t for t in wait_for or () if t not in selected
                   and not (t == CLOCK_TOPIC and publish_clock)]
        if unknown:
            raise ToolError(f"--wait-for-subscriber {unknown[0]}: not a replayed topic")
        return _replay(reader, info, selected, domain_id, rate, loop, delay_s, clock_hz,
                       publish_clock, out, err, list(wait_for or ()), wait_timeout_s)


def _replay(reader: BagReader, info: BagInfo, selected: list[str], domain_id: int | None,
            rate: float, loop: bool, delay_s: float, clock_hz: float, publish_clock: bool,
            out: TextIO, err: TextIO, wait_for: list[str], wait_timeout_s: float) -> int:
    import rclpy
    from rclpy.duration import Duration
    from rclpy.node import Node

    from swarm_nav.nodes.drain import Interrupted

    has_clock = CLOCK_TOPIC in info.topics and info.topics[CLOCK_TOPIC].type == CLOCK_TYPE
    if publish_clock and has_clock and CLOCK_TOPIC not in selected:
        selected = sorted([*selected, CLOCK_TOPIC])
    elif not publish_clock:
        selected = [t for t in selected if t != CLOCK_TOPIC]
    result = ReplayResult()
    stop = init_rclpy(domain_id)
    node = None
    clock = None
    try:
        node = Node("swarm_nav_replay", start_parameter_services=False)
        publishers: dict[str, Any] = {}
        for topic in selected:
            meta = info.topics[topic]
            try:
                msg_type = message_class(meta.type)
            except (LookupError, ValueError) as exc:
                result.skipped[topic] = str(exc)
                err.write(f"replay: not replaying {topic}: {exc}\n")
                continue
            publishers[topic] = node.create_publisher(
                msg_type, topic, _qos_profile(replay_qos(meta.offered_qos_profiles)))
        if publish_clock and not has_clock:
            clock_type = message_class(CLOCK_TYPE)
            clock = _Clock(node.create_publisher(clock_type, CLOCK_TOPIC, 10), clock_type,
                           clock_hz)
        if not publishers:
            raise ToolError("nothing to replay: no selected topic has an installed type")
        span_s = ((info.end_ns or 0) - (info.start_ns or 0)) / 1e9
        where = f"domain {domain_id}" if domain_id is not None else "the environment's domain"
        out.write(f"replaying {sum(info.topics[t].message_count for t in publishers)} messages "
                  f"on {len(publishers)} topics (the bag spans {span_s:.3f} s) at rate {rate:g} "
                  f"into {where}" + (", looping" if loop else "") + "\n")
        out.flush()
        _wait_for_subscribers(publishers, clock, wait_for, wait_timeout_s, err, stop.sleep)
        stop.sleep(delay_s)  # let subscribers match before the first message
        started = time.monotonic()

        def send(message: BagMessage) -> None:
            stop.check()  # also between messages that come too close together to sleep
            publishers[message.topic].publish(message.data)

        while True:
            _play_once(send, set(publishers), reader, rate, clock, result, stop.sleep)
            result.loops += 1
            if not loop or not rclpy.ok():
                break
        result.wall_s = time.monotonic() - started
        for pub in publishers.values():  # reliable delivery of the tail before we leave
            pub.wait_for_all_acked(Duration(seconds=2.0))
    except Interrupted:
        out.write("replay: interrupted\n")
    finally:
        if clock is not None:
            result.synthesized_clock = clock.count
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    _report(result, out)
    return 0


def _report(result: ReplayResult, out: TextIO) -> None:
    per_topic = ", ".join(f"{t}: {n}" for t, n in sorted(result.published.items()))
    extra = (f"; synthesized {result.synthesized_clock} /clock messages"
             if result.synthesized_clock else "")
    out.write(f"replayed {result.message_count} messages in {result.wall_s:.3f} s "
              f"({per_topic}){extra}\n")
    out.flush()


# -- to Foxglove ------------------------------------------------------------------------------

def serve_foxglove(bag: str | os.PathLike[str], port: int, rate: float = 1.0,
                   topics: list[str] | None = None, loop: bool = False, delay_s: float = 0.5,
                   host: str = "127.0.0.1", out: TextIO = sys.stdout,
                   err: TextIO = sys.stderr) -> int:
    """Serve a bag over Foxglove WebSocket, as the live bridge serves a trial: a channel per
    topic with the ros2msg definition the bag carries (no message type need be installed),
    the recorded CDR bytes, each message at its log time, paced by the log times / rate. The
    server's time is the bag's log time. Playback starts `delay_s` after the first client
    subscribes (Foxglove subscribes to its panels' topics one after the other), so a viewer
    that connects late misses nothing; a topic recorded as transient local (/map) is latched
    for a client that subscribes after its message went out (foxglove_ws.Viewers). No rclpy."""
    from swarm_nav.nodes.foxglove_ws import Viewers, ros2msg_channel, start_server
    from swarm_nav.record.schema import message_definition

    if not rate > 0:
        raise ToolError(f"--rate {rate}: must be > 0")
    with playable(bag) as source, BagReader(source.path) as reader:
        _say_recovered(source, out)
        info = reader.info
        channels: dict[str, Any] = {}
        result = ReplayResult()
        for topic in select_topics(info, topics):
            meta = info.topics[topic]
            definition = meta.definition
            if not definition:
                try:
                    definition = message_definition(meta.type)
                except (LookupError, ValueError) as exc:
                    result.skipped[topic] = str(exc)
                    err.write(f"replay: not serving {topic}: no definition ({exc})\n")
                    continue
            channels[topic] = ros2msg_channel(topic, meta.type, definition)
        if not channels:
            raise ToolError("nothing to serve: no selected topic has a message definition")
        viewers = Viewers()
        for topic in channels:  # a recorded transient-local topic stays latched
            if replay_qos(info.topics[topic].offered_qos_profiles).transient_local:
                viewers.latch(channels[topic])
        try:
            server = start_server(host, port, viewers)
        except ValueError as exc:
            raise ToolError(str(exc)) from None
        try:
            out.write(f"serving {sum(info.topics[t].message_count for t in channels)} messages "
                      f"on {len(channels)} topics at rate {rate:g} on ws://{host}:{port}"
                      + (", looping" if loop else "") + "; waiting for a Foxglove client\n")
            out.flush()
            while not viewers.first_subscription.wait(0.2):
                pass
            time.sleep(max(0.0, delay_s))

            def send(message: BagMessage) -> None:
                viewers.log(channels[message.topic], message.data, message.log_time_ns)
                server.broadcast_time(message.log_time_ns)

            started = time.monotonic()
            while True:
                _play_once(send, set(channels), reader, rate, None, result)
                result.loops += 1
                if not loop:
                    break
            result.wall_s = time.monotonic() - started
            time.sleep(0.5)  # the last messages leave the per-client queues before we close
        except KeyboardInterrupt:
            out.write("replay: interrupted\n")
        finally:
            server.stop()
            for channel in channels.values():
                channel.close()
    _report(result, out)
    return 0
