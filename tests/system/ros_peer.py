"""A peer for tests: a stand-alone process (`talk` publishes NavMessage, `listen` receives one)
and the forged, malformed and misaddressed messages a test publishes at a node over DDS.

Run as `python ros_peer.py talk SENDER_ID` or `python ros_peer.py listen EXPECTED_SENDER_ID`.
"""

from __future__ import annotations

import math
import signal
import sys

import rclpy
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from swarm_nav_msgs.msg import NavMessage

from swarm_nav.nodes.drain import arm_teardown_deadline

TOPIC = "/swarm/tx"
PERIOD_NS = 100_000_000

# Bytes no CDR reader can take for a whole message: a little-endian CDR encapsulation header,
# then less than a header's stamp.
TRUNCATED_CDR = bytes([0, 1, 0, 0, 7, 0, 0])


def stamp(ns: int):
    from builtin_interfaces.msg import Time

    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def nav(tick: int, sender_id: int, **fields) -> NavMessage:
    msg = NavMessage(tick=tick, sender_id=sender_id, role=NavMessage.ROLE_F, emitting=True,
                     cardinality=1, freshness=tick, distance_m=0.5)
    msg.header.stamp = stamp(tick * PERIOD_NS)
    for key, value in fields.items():
        setattr(msg, key, value)
    return msg


def twist(stamp_ns: int, linear: float = 0.0, angular: float = 0.0):
    from geometry_msgs.msg import TwistStamped

    msg = TwistStamped()
    msg.header.stamp = stamp(stamp_ns)
    msg.twist.linear.x, msg.twist.angular.z = linear, angular
    return msg


def forged_tx(tick: int, robot_id: int) -> list[tuple[NavMessage | bytes, str]]:
    """What an impostor puts on /swarm/tx while the world waits for `tick`, each with the
    reason the world must drop it for."""
    return [
        (nav(tick, 42), "unknown_sender"),  # not in the roster
        (TRUNCATED_CDR, "malformed"),
        (nav(tick, robot_id, role=7), "unknown_role"),
        (nav(tick, robot_id, distance_m=math.nan), "bad_distance"),
        (nav(tick, robot_id, cardinality=5000), "bad_cardinality"),
        (nav(tick + 1000, robot_id), "future_tick"),  # nobody can answer an unpublished tick
    ]


def forged_cmd(tick: int) -> list[tuple[object, str]]:
    """The same for a robot's cmd_vel; the last one (a stamp between two ticks, driving at
    0.1 m/s) would complete the barrier for `tick` if it were taken."""
    return [
        (TRUNCATED_CDR, "malformed"),
        (twist(tick * PERIOD_NS, linear=math.nan), "bad_twist"),
        (twist((tick + 1000) * PERIOD_NS), "future_tick"),
        (twist(tick * PERIOD_NS + 1, linear=0.1), "bad_stamp"),
    ]


def talk(sender_id: int) -> None:
    node = Node("peer_talker")
    pub = node.create_publisher(NavMessage, TOPIC, 10)
    count = 0

    def publish() -> None:
        nonlocal count
        count += 1
        pub.publish(NavMessage(tick=count, sender_id=sender_id, role=NavMessage.ROLE_F,
                               emitting=True, cardinality=1, freshness=count, distance_m=0.5))

    node.create_timer(0.05, publish)
    while not STOP:  # until SIGINT
        rclpy.spin_once(node, timeout_sec=0.1)


def listen(expected_sender: int) -> int:
    node = Node("peer_listener")
    got: list[NavMessage] = []
    node.create_subscription(NavMessage, TOPIC, got.append, 10)
    print("READY", flush=True)
    while not got and not STOP:
        rclpy.spin_once(node, timeout_sec=0.1)
    if not got:
        return 4
    msg = got[0]
    print(f"RECEIVED sender={msg.sender_id} tick={msg.tick} distance={msg.distance_m}", flush=True)
    return 0 if msg.sender_id == expected_sender else 3


# Set by SIGINT. The handler only sets it: an exception raised from a signal lands in whatever
# Python code runs at that moment, rclpy's executor included, and rclpy is not safe against
# that. With rclpy's own handler, a spin between its ok() check and its wait set raised
# RCLError (s16-burn-1); with Python's KeyboardInterrupt, a talker stopped just as its
# listener left never reached its `finally` (s17-idle-1 and a check run of 19e375d: SIGKILLed
# after 10 s, no STOPPING). An exception inside rclpy is the likely cause, not proven: a hang
# of another kind shows up the same way again. The loops look at this between waits of at
# most 0.1 s.
STOP: list[int] = []


def main() -> int:
    verb, arg = sys.argv[1], int(sys.argv[2])
    signal.signal(signal.SIGINT, lambda signum, _frame: STOP.append(signum))
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    try:
        if verb == "talk":
            talk(arg)
            return 0
        return listen(arg)
    finally:
        # Done: what follows is the middleware's teardown, which Fast DDS 2.14 can deadlock. As
        # in the nodes, the kernel ends such a teardown with SIGALRM (exit -14), and STOPPING
        # tells the test that everything before it was done.
        print("STOPPING", file=sys.stderr, flush=True)
        arm_teardown_deadline()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
