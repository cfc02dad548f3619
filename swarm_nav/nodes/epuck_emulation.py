"""The world node playing every robot's e-puck2 driver and range-and-bearing board
(world_node `emulate:=epuck_ros2`, realtime mode only).

Instead of a SensorFrame per robot and tick, the world publishes what the real drivers would:
each robot's eight proximity sensors as sensor_msgs/Range on /robot_<id>/epuck/ps0..ps7 (the
e-puck's 15 degree field of view, the calibration's quantisation, +inf when nothing is within
the useful range) and its IR receptions as an IrReceptionArray on /robot_<id>/rab/receptions;
it drives each robot by the geometry_msgs/Twist on /robot_<id>/epuck/cmd_vel and carries the
NavMessages the robot's bridge hands to /robot_<id>/rab/tx. epuck_bridge then makes the
SensorFrames, as it would on a real robot: world -> bridge -> robot_node -> bridge -> world.
"""

from __future__ import annotations

import math

from geometry_msgs.msg import Twist
from rclpy.node import Node
from sensor_msgs.msg import Range
from swarm_nav_msgs.msg import IrReception, IrReceptionArray, NavMessage

from swarm_nav.core import types as t
from swarm_nav.core.validation import DropCounter, command_from_twist
from swarm_nav.hardware.epuck import driver_range
from swarm_nav.nodes import convert
from swarm_nav.record import cdr

DRIVER_NS = "epuck"
BOARD_NS = "rab"
FIELD_OF_VIEW_RAD = math.radians(15.0)  # epuck_ros2's and Webots' value for ps0..ps7
# A board keeps emitting its current packet: a message handed over in world tick k is still
# on the air in tick k+1 (the bridge's and the world's periods are not in phase, so a robot's
# answer may fall into either tick).
HOLD_TICKS = 1


class EpuckDriverEmulation:
    def __init__(self, node: Node, ids: list[int], useful_range_m: float,
                 pending_cmd: dict[int, t.VelocityCommand], drops: DropCounter) -> None:
        self._node = node
        self._useful = useful_range_m
        self._pending_cmd = pending_cmd
        self._drops = drops
        self._tx: dict[int, tuple[t.NavPayload, int]] = {}
        self._tick = 0
        self._ranges = {}
        self._boards = {}
        for rid in ids:
            ns = t.robot_namespace(rid)
            self._ranges[rid] = [
                node.create_publisher(Range, f"{ns}/{DRIVER_NS}/ps{i}", 1)
                for i in range(t.NUM_PROXIMITY_SENSORS)]
            self._boards[rid] = node.create_publisher(
                IrReceptionArray, f"{ns}/{BOARD_NS}/receptions", 1)
            node.create_subscription(Twist, f"{ns}/{DRIVER_NS}/cmd_vel",
                                     lambda msg, rid=rid: self._on_twist(rid, msg), 10)
            node.create_subscription(NavMessage, f"{ns}/{BOARD_NS}/tx",
                                     lambda data, rid=rid: self._on_board_tx(rid, data), 10,
                                     raw=True)

    def _on_twist(self, rid: int, msg: Twist) -> None:
        command = command_from_twist(msg.linear.x, msg.angular.z)
        if isinstance(command, str):
            self._drops.add(command)
            return
        self._pending_cmd[rid] = command

    def _on_board_tx(self, rid: int, data: bytes) -> None:
        payload = cdr.decode_nav(data)
        if isinstance(payload, str):
            self._drops.add(payload)
        elif payload.sender_id != rid:
            self._drops.add("forged_sender")  # a board emits its own robot's messages only
        else:
            self._tx[rid] = (payload, self._tick)

    def transmissions(self, tick: int) -> dict[int, t.NavPayload]:
        """What the boards emit during world tick `tick`."""
        self._tick = tick + 1  # what arrives from now on is on the air in the next tick
        return {rid: p for rid, (p, since) in self._tx.items() if since >= tick - HOLD_TICKS}

    def publish(self, frames: dict[int, t.SensorFrame], tick: int, period_ns: int) -> None:
        # Stamped with this node's clock, as a driver stamps its readings: before the trial
        # starts the world publishes the starting pose's readings every period (world_node
        # waits for every robot's first answer), and a bridge drops a repeated stamp.
        stamp = self._node.get_clock().now().to_msg()
        sent_at = convert.tick_stamp(tick, period_ns)  # what a NavMessage's stamp means
        for rid, frame in frames.items():
            prefix = f"robot_{rid:02d}"
            for i, (pub, reading) in enumerate(zip(self._ranges[rid], frame.proximity_m,
                                                   strict=True)):
                msg = Range(radiation_type=Range.INFRARED, field_of_view=FIELD_OF_VIEW_RAD,
                            min_range=0.0, max_range=self._useful,
                            range=driver_range(reading, self._useful))
                msg.header = convert.header(stamp, f"{prefix}/ps{i}")
                pub.publish(msg)
            self._boards[rid].publish(IrReceptionArray(
                header=convert.header(stamp, convert.base_frame(rid)), robot_id=rid,
                receptions=[IrReception(
                    message=convert.nav_to_msg(rec.payload, sent_at), range_m=rec.range_m,
                    bearing_rad=rec.bearing_rad) for rec in frame.receptions]))

    def missing(self, ids: list[int]) -> list[int]:
        """Robots whose bridge, or robot_node behind it, is not yet in the graph."""
        node = self._node
        out = []
        for rid in ids:
            ns = t.robot_namespace(rid)
            if (node.counted_subscribers(f"{ns}/{DRIVER_NS}/ps0") < 1
                    or node.counted_subscribers(f"{ns}/{BOARD_NS}/receptions") < 1
                    or node.count_publishers(f"{ns}/{DRIVER_NS}/cmd_vel") < 1
                    or node.count_publishers(f"{ns}/{BOARD_NS}/tx") < 1
                    # robot_node subscribes to its frames once its own writers matched
                    or node.counted_subscribers(f"{ns}/sensors") < 1):
                out.append(rid)
        return out
