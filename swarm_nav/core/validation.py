"""Receiver-side checks on every IR reception before a controller sees it
(docs/architecture.md §9).

A bad message (NaN or negative distance, impossible cardinality, a forged or unknown sender id)
is dropped and counted, never a crash. The ROS robot node calls `reception_from_fields` on the
raw fields of a swarm_nav_msgs/IrReception (plain ints, floats and bools; role as an int)
before it builds any domain object; the in-process bus calls `check_domain_reception` or
`sanitize_frame` on the Receptions it built. Both go through the same `check_reception`, so a
message is judged the same way with or without middleware.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Collection, Iterable, Mapping
from typing import Any

import numpy as np

from .types import (
    CARDINALITY_MAX,
    CARDINALITY_UNKNOWN,
    Behaviour,
    NavPayload,
    Reception,
    Role,
    SensorFrame,
    VelocityCommand,
)

# Reason keys, in the order the checks run (the first failing one is reported): who sent it,
# then what kind of sender, then each field.
BAD_SENDER_ID = "bad_sender_id"  # negative or not an integer
OWN_ID = "own_id"  # claims to come from the receiver itself
UNKNOWN_SENDER = "unknown_sender"  # not in the roster (when one is given)
BAD_ROLE = "bad_role"  # not 0 (T), 1 (D) or 2 (F)
BAD_TICK = "bad_tick"  # negative or not an integer
NOT_EMITTING = "not_emitting"  # a silent payload carries nothing and should not be on air
BAD_CARDINALITY = "bad_cardinality"  # negative, or above CARDINALITY_MAX and not UNKNOWN
BAD_FRESHNESS = "bad_freshness"  # negative or not an integer
BAD_DISTANCE = "bad_distance"  # NaN, infinite or negative
BAD_RANGE = "bad_range"  # NaN, infinite or negative
BAD_BEARING = "bad_bearing"  # NaN or infinite
UNKNOWN_ROLE = "unknown_role"  # a transmission whose role is not 0 (T), 1 (D) or 2 (F)
BAD_BEHAVIOUR = "bad_behaviour"  # not an integer in 0 .. BEHAVIOUR_MAX

DROP_REASONS = (
    BAD_SENDER_ID,
    OWN_ID,
    UNKNOWN_SENDER,
    BAD_ROLE,
    BAD_TICK,
    NOT_EMITTING,
    BAD_CARDINALITY,
    BAD_FRESHNESS,
    BAD_DISTANCE,
    BAD_RANGE,
    BAD_BEARING,
    BAD_BEHAVIOUR,
)

# Not a reception's: the world's check of a velocity command (and the e-puck emulation's).
BAD_TWIST = "bad_twist"  # a NaN or infinite speed

BEHAVIOUR_MAX = max(Behaviour)
_ROLE_VALUES = frozenset(int(r) for r in Role)


# Every reception of every tick passes these checks: the exact-type test comes first because
# it is what decoded messages carry, and it is several times cheaper than the ABC checks.

def _is_int(value: Any) -> bool:
    # bool is an int subclass in Python, but True is not a robot id.
    if type(value) is int:
        return True
    return isinstance(value, numbers.Integral) and not isinstance(value, bool)


def _is_finite_real(value: Any) -> bool:
    if type(value) is float:
        return math.isfinite(value)
    return (
        isinstance(value, numbers.Real)
        and not isinstance(value, bool)
        and math.isfinite(float(value))
    )


def _is_set_flag(value: Any) -> bool:
    # A ROS bool arrives as bool; numpy bools and 0/1 ints come from arrays and drivers.
    if value is True:
        return True
    return isinstance(value, (bool, np.bool_, numbers.Integral)) and bool(value) and value == 1


def transmission_drop_reason(role: int, distance_m: float, cardinality: int,
                             behaviour: int = 0) -> str | None:
    """The world's check of a decoded /swarm/tx message (both decoders, record/cdr.py and
    nodes/convert.py, call it): None, or why it is dropped. The fields are already the
    message's unsigned integers and float64."""
    if role not in _ROLE_VALUES:
        return UNKNOWN_ROLE
    if distance_m != distance_m or distance_m < 0.0:  # NaN, or negative
        return BAD_DISTANCE
    if cardinality > CARDINALITY_MAX and cardinality != CARDINALITY_UNKNOWN:
        return BAD_CARDINALITY
    if behaviour > BEHAVIOUR_MAX:
        return BAD_BEHAVIOUR
    return None


def command_from_twist(linear_mps: float, angular_radps: float) -> VelocityCommand | str:
    """A twist's forward speed and yaw rate (cmd_vel's twist.linear.x and twist.angular.z, or
    an e-puck driver's Twist) as the command the world drives, or BAD_TWIST when either is not
    finite: the one check, whichever decoder read the message (record/cdr.py,
    nodes/convert.py, nodes/epuck_emulation.py)."""
    if not (math.isfinite(linear_mps) and math.isfinite(angular_radps)):
        return BAD_TWIST
    return VelocityCommand(linear_mps, angular_radps)


def check_reception(
    sender_id: Any,
    role: Any,
    tick: Any,
    emitting: Any,
    cardinality: Any,
    freshness: Any,
    distance_m: Any,
    range_m: Any,
    bearing_rad: Any,
    own_id: int,
    roster: Collection[int] | None = None,
    behaviour: Any = 0,
) -> str | None:
    """None when the reception may reach the controller, else the reason key for dropping it.

    Takes raw field values (anything a message or a driver could hand over) and never raises.
    """
    if not _is_int(sender_id) or sender_id < 0:
        return BAD_SENDER_ID
    if sender_id == own_id:
        return OWN_ID
    if roster is not None and sender_id not in roster:
        return UNKNOWN_SENDER
    # A Role member (what a domain Reception carries) is a valid role by construction; the
    # generic checks cost a third of this function.
    if type(role) is not Role and (not _is_int(role) or int(role) not in _ROLE_VALUES):
        return BAD_ROLE
    if not _is_int(tick) or tick < 0:
        return BAD_TICK
    if not _is_set_flag(emitting):
        return NOT_EMITTING
    if (
        not _is_int(cardinality)
        or cardinality < 0
        or (cardinality > CARDINALITY_MAX and cardinality != CARDINALITY_UNKNOWN)
    ):
        return BAD_CARDINALITY
    if not _is_int(freshness) or freshness < 0:
        return BAD_FRESHNESS
    if not _is_finite_real(distance_m) or distance_m < 0:
        return BAD_DISTANCE
    if not _is_finite_real(range_m) or range_m < 0:
        return BAD_RANGE
    if not _is_finite_real(bearing_rad):
        return BAD_BEARING
    if not _is_int(behaviour) or not 0 <= behaviour <= BEHAVIOUR_MAX:
        return BAD_BEHAVIOUR
    return None


def reception_from_fields(
    sender_id: Any,
    role: Any,
    tick: Any,
    emitting: Any,
    cardinality: Any,
    freshness: Any,
    distance_m: Any,
    range_m: Any,
    bearing_rad: Any,
    own_id: int,
    roster: Collection[int] | None = None,
    behaviour: Any = 0,
) -> Reception | str:
    """The domain Reception built from raw fields, or the reason key it was dropped for."""
    reason = check_reception(
        sender_id, role, tick, emitting, cardinality, freshness, distance_m, range_m,
        bearing_rad, own_id, roster, behaviour,
    )
    if reason is not None:
        return reason
    payload = NavPayload(
        sender_id=int(sender_id),
        role=Role(int(role)),
        tick=int(tick),
        emitting=True,
        cardinality=int(cardinality),
        freshness=int(freshness),
        distance_m=float(distance_m),
        behaviour=int(behaviour),
    )
    return Reception(payload, float(range_m), float(bearing_rad))


def check_domain_reception(
    reception: Reception, own_id: int, roster: Collection[int] | None = None
) -> str | None:
    """check_reception on an already built Reception (the in-process bus)."""
    p = reception.payload
    return check_reception(
        p.sender_id, p.role, p.tick, p.emitting, p.cardinality, p.freshness, p.distance_m,
        reception.range_m, reception.bearing_rad, own_id, roster, p.behaviour,
    )


class DropCounter:
    """How many receptions were dropped, per reason and in total."""

    def __init__(self) -> None:
        self._counts: dict[str, int] = {}

    def add(self, reason: str) -> None:
        self._counts[reason] = self._counts.get(reason, 0) + 1

    def admit(self, result: Reception | str) -> Reception | None:
        """Pass a reception through; count and swallow a drop reason."""
        if isinstance(result, str):
            self.add(result)
            return None
        return result

    def count(self, reason: str) -> int:
        return self._counts.get(reason, 0)

    @property
    def total(self) -> int:
        return sum(self._counts.values())

    def as_dict(self) -> dict[str, Any]:
        """{"total": n, "by_reason": {reason: n, ...}} with reasons sorted, for logs and JSON."""
        return {"total": self.total, "by_reason": dict(sorted(self._counts.items()))}


def sanitize_frame(
    frame: SensorFrame,
    counter: DropCounter | None = None,
    roster: Collection[int] | None = None,
) -> SensorFrame:
    """The frame with every bad reception removed (and counted), for the in-process bus."""
    if not frame.receptions:
        return frame
    kept = list(_admitted(frame.receptions, frame.robot_id, counter, roster))
    if len(kept) == len(frame.receptions):
        return frame
    return frame._replace(receptions=tuple(kept))


def _admitted(
    receptions: Iterable[Reception],
    own_id: int,
    counter: DropCounter | None,
    roster: Collection[int] | None,
) -> Iterable[Reception]:
    for reception in receptions:
        reason = check_domain_reception(reception, own_id, roster)
        if reason is None:
            yield reception
        elif counter is not None:
            counter.add(reason)


_INF = math.inf
# No sender can have this id (a negative id fails the first check), so judging a payload as
# received by it leaves out only the own-id test.
_NOBODY = -1
_BEHAVIOUR_TYPES = (int, Behaviour)


def _payload_passes(p: NavPayload) -> bool:
    """check_reception of a payload's fields as heard by no robot (range and bearing 0) is
    None. A payload of exact types (what the controllers build: ints, a Role, a float) is
    judged by one expression of the same tests; anything else, and anything that fails it,
    by check_reception itself."""
    sender, card, fresh, tick, dist, behaviour = (
        p.sender_id, p.cardinality, p.freshness, p.tick, p.distance_m, p.behaviour)
    if (type(sender) is int and sender >= 0 and type(p.role) is Role
            and type(tick) is int and tick >= 0 and p.emitting is True
            and type(card) is int and (0 <= card <= CARDINALITY_MAX
                                       or card == CARDINALITY_UNKNOWN)
            and type(fresh) is int and fresh >= 0
            and type(dist) is float and 0.0 <= dist < _INF
            and type(behaviour) in _BEHAVIOUR_TYPES and 0 <= behaviour <= BEHAVIOUR_MAX):
        return True
    return check_reception(sender, p.role, tick, p.emitting, card, fresh, dist, 0.0, 0.0,
                           _NOBODY, None, behaviour) is None


def sanitize_frames(
    frames: Mapping[int, SensorFrame], counters: Mapping[int, DropCounter]
) -> dict[int, SensorFrame]:
    """sanitize_frame on every frame of one tick, without a roster (the in-process bus): the
    same frames, the same counts, in the order of `frames`, cheaper.

    The world hands one payload object to each of its receivers, so the payload's fields are
    judged once (check_reception as heard by no robot, at range and bearing 0); a reception of
    a payload that passed then fails check_reception only on what depends on the receiver: its
    own id, or a range or bearing that is not a finite float (range also >= 0). A reception
    that fails that short test, or whose payload failed, goes through check_reception itself,
    which gives the reason. A message is kept or dropped, and counted, exactly as
    sanitize_frame would.
    """
    verdicts: dict[int, bool] = {}  # id(payload) -> its fields pass; the payloads outlive this
    out = {}
    for rid, frame in frames.items():
        receptions = frame.receptions
        if receptions:
            own = frame.robot_id
            kept = []
            for reception in receptions:
                payload = reception.payload
                ok = verdicts.get(id(payload))
                if ok is None:
                    ok = verdicts[id(payload)] = _payload_passes(payload)
                range_m = reception.range_m
                bearing = reception.bearing_rad
                if not (ok and payload.sender_id != own and type(range_m) is float
                        and 0.0 <= range_m < _INF and type(bearing) is float
                        and -_INF < bearing < _INF):
                    reason = check_domain_reception(reception, own)
                    if reason is not None:
                        counters[rid].add(reason)
                        continue
                kept.append(reception)
            if len(kept) != len(receptions):
                frame = frame._replace(receptions=tuple(kept))
        out[rid] = frame
    return out
