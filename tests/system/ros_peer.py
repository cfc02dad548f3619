"""A stand-alone peer process for tests: `talk` publishes NavMessage, `listen` receives one.

Run as `python ros_peer.py talk SENDER_ID` or `python ros_peer.py listen EXPECTED_SENDER_ID`.
"""

from __future__ import annotations

import sys

import rclpy
from rclpy.node import Node
from swarm_nav_msgs.msg import NavMessage

TOPIC = "/swarm/tx"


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
    rclpy.spin(node)


def listen(expected_sender: int) -> int:
    node = Node("peer_listener")
    got: list[NavMessage] = []
    node.create_subscription(NavMessage, TOPIC, got.append, 10)
    print("READY", flush=True)
    while rclpy.ok() and not got:
        rclpy.spin_once(node, timeout_sec=0.1)
    msg = got[0]
    print(f"RECEIVED sender={msg.sender_id} tick={msg.tick} distance={msg.distance_m}", flush=True)
    return 0 if msg.sender_id == expected_sender else 3


def main() -> int:
    verb, arg = sys.argv[1], int(sys.argv[2])
    rclpy.init()
    try:
        if verb == "talk":
            talk(arg)
            return 0
        return listen(arg)
    except KeyboardInterrupt:
        return 0
    finally:
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
