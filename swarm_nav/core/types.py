"""Domain objects shared by the world, the controllers and the ROS adapters.

Pure Python (stdlib only). These mirror the swarm_nav_msgs messages field for field, so the
adapters in swarm_nav/nodes convert one into the other without any logic.

Every type is immutable: a robot cannot change a message another robot also holds (the world
hands one payload object to each of its receivers). The messages of a tick (NavPayload,
Reception, SensorFrame, VelocityCommand, ControlOutput) are NamedTuples, the rest frozen
slotted dataclasses: an in-process tick builds several of the first kind per robot, and a
NamedTuple costs about a third of a frozen dataclass to build (0.30 against 0.84 us for five
fields, measured here) and as little to read. Replace a field with `._replace(...)`. Being
tuples, they also compare equal to a tuple of the same values (and so to another of these
types with the same values); nothing here compares messages of different types.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import NamedTuple

# A robot that has not yet heard the chain carries no cardinality.
CARDINALITY_UNKNOWN = 65535
# Largest cardinality a valid message may carry (a chain longer than this is impossible in any
# arena this project simulates; anything above it is treated as forged or corrupt).
CARDINALITY_MAX = 1000

NUM_PROXIMITY_SENSORS = 8


class Behaviour(enum.IntEnum):
    """What a robot is doing, as transmitted for the bag (NavMessage.BEHAVIOUR_*); receivers do
    not act on it."""

    FIXED = 0  # the algorithm's only behaviour (T, random_walk, can, cardinality)
    CARDINALITY = 1  # adaptive, behaving as cardinality (sparse neighbourhood)
    CAN = 2  # adaptive, behaving as can (dense neighbourhood)
    WALKER = 3  # hoff_cardinality: a walker (F) or the navigator (D)
    BEACON = 4  # hoff_cardinality: a stationary beacon


class Role(enum.IntEnum):
    """Robot type as transmitted (the paper's T-, D- and F-robots)."""

    T = 0  # target: stationary, source of navigation information
    D = 1  # destination seeker: must reach T
    F = 2  # forager: random walk, relays navigation information

    @classmethod
    def parse(cls, value: str | int | Role) -> Role:
        if isinstance(value, Role):
            return value
        if isinstance(value, str):
            try:
                return cls[value.strip().upper()]
            except KeyError:
                raise ValueError(f"unknown role {value!r}; allowed: T, D, F") from None
        return cls(int(value))


class NavPayload(NamedTuple):
    """What one robot transmits over the IR range-and-bearing link in one control tick."""

    sender_id: int
    role: Role
    tick: int
    emitting: bool  # False: the robot stays silent this tick (nothing to relay yet)
    cardinality: int = CARDINALITY_UNKNOWN
    freshness: int = 0  # T's broadcast counter, copied by relays
    distance_m: float = math.inf  # effective distance to T along the relay chain
    behaviour: int = Behaviour.FIXED  # a Behaviour value: informational, for the bag


class Reception(NamedTuple):
    """A NavPayload as heard by a receiver, with the range and bearing the IR board measured."""

    payload: NavPayload
    range_m: float
    bearing_rad: float  # in the receiver's body frame, counter-clockwise from its heading


class SensorFrame(NamedTuple):
    """Everything a robot senses at the start of one tick."""

    robot_id: int
    tick: int
    proximity_m: tuple[float, ...]  # distance along each proximity ray; range_max when clear
    proximity_range_max_m: float
    receptions: tuple[Reception, ...] = ()  # sorted by sender id


class VelocityCommand(NamedTuple):
    """Body-frame velocity, as in geometry_msgs/Twist (linear.x, angular.z)."""

    linear_mps: float = 0.0
    angular_radps: float = 0.0


STOP = VelocityCommand(0.0, 0.0)


class ControlOutput(NamedTuple):
    """One controller step's result: what to drive and what to transmit for this tick."""

    command: VelocityCommand
    message: NavPayload


@dataclass(frozen=True, slots=True)
class Pose2D:
    x_m: float
    y_m: float
    theta_rad: float


@dataclass(frozen=True, slots=True)
class RobotSpec:
    """A robot of the roster: identity, role and initial pose."""

    robot_id: int
    role: Role
    pose: Pose2D


@dataclass(frozen=True, slots=True)
class RobotState:
    robot_id: int
    role: Role
    pose: Pose2D
    linear_mps: float
    angular_radps: float
    responsive: bool = True


@dataclass(frozen=True, slots=True)
class Link:
    """One delivered IR transmission (sender -> receiver) of a tick."""

    sender_id: int
    receiver_id: int


class EventKind(enum.IntEnum):
    TRIAL_STARTED = 0
    TARGET_REACHED = 1
    TIMEOUT = 2
    ROBOT_UNRESPONSIVE = 3
    ROBOT_EXITED = 4
    TRIAL_ABORTED = 5


@dataclass(frozen=True, slots=True)
class TrialEvent:
    kind: EventKind
    tick: int
    sim_time_s: float
    robot_id: int = -1
    detail: str = ""

    @property
    def ends_trial(self) -> bool:
        return self.kind in (EventKind.TARGET_REACHED, EventKind.TIMEOUT, EventKind.TRIAL_ABORTED)


@dataclass(frozen=True, slots=True)
class WorldSnapshot:
    tick: int
    sim_time_s: float
    robots: tuple[RobotState, ...]
    links: tuple[Link, ...] = field(default=())


# The topic contract's shared topic names (docs/hardware.md); per-robot topics live under
# robot_namespace().
TX_TOPIC = "/swarm/tx"
CLOCK_TOPIC = "/clock"
STATE_TOPIC = "/world/state"
EVENTS_TOPIC = "/experiment/events"
MARKERS_TOPIC = "/world/markers"

# The contract's QoS, as plain data: nodes/qos.py builds the rclpy profiles from these, and the
# in-process bag writes them as the publishers' offered QoS. Reliable with a deep history: in
# lockstep at most a few messages per topic are in flight, and the recorder must never lose one
# when it falls a little behind. Events are transient local: late joiners (echo, a recorder
# started late) still get every event of the trial.
DATA_QOS_SPEC = {"history": "keep_last", "depth": 200, "reliability": "reliable",
                 "durability": "volatile"}
EVENTS_QOS_SPEC = {"history": "keep_last", "depth": 100, "reliability": "reliable",
                   "durability": "transient_local"}


def robot_namespace(robot_id: int) -> str:
    """ROS namespace of a robot: /robot_03 (two digits or more)."""
    return f"/robot_{robot_id:02d}"
