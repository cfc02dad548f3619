"""The topic contract's QoS profiles (docs/hardware.md), shared by the world and the robots."""

from __future__ import annotations

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

# Reliable with a deep history: in lockstep at most a few messages per topic are in flight, and
# the recorder must never lose one when it falls a little behind.
DATA_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=200, reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.VOLATILE,
)
# Late joiners (echo, a recorder started late) still get every event of the trial.
EVENTS_QOS = QoSProfile(
    history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE,
    durability=DurabilityPolicy.TRANSIENT_LOCAL,
)
