"""Navigation information: how a robot judges, keeps and relays what it hears (paper §II).

Pure functions over Receptions, plus RelayEstimate, the one entry of the navigation table
(there is a single T-robot) that F-robots relay and D keeps.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Iterable, Sequence
from operator import itemgetter

from swarm_nav.core.types import (
    CARDINALITY_MAX,
    CARDINALITY_UNKNOWN,
    Reception,
    Role,
)

from .motion import TIME_EPS_S


def effective_distance(reception: Reception) -> float:
    """The receiver's distance to T through this sender: reported distance + measured range."""
    return reception.payload.distance_m + reception.range_m


def heard_cardinality(reception: Reception) -> int:
    """The sender's cardinality; T's is 0 by definition, whatever its message says."""
    if reception.payload.role == Role.T:
        return 0
    return reception.payload.cardinality


def on_air(receptions: Iterable[Reception]) -> list[Reception]:
    """Receptions that carry information: emitting senders only. (The validation in
    core/validation.py already dropped everything malformed; a silent payload is never delivered
    by the world, but a hardware driver might pass one on.)"""
    return [r for r in receptions if r.payload.emitting]


def comparably_fresh(
    receptions: Iterable[Reception], reference_freshness: int, window: int
) -> list[Reception]:
    """The receptions at most `window` T broadcasts older than `reference_freshness`.

    The paper: "F-Robot ignores messages with comparatively lower freshness".
    """
    floor = reference_freshness - window
    return [r for r in receptions if r.payload.freshness >= floor]


def cardinality_from_heard(fresh: Sequence[Reception]) -> int:
    """Own cardinality from the comparably fresh messages heard: 1 when T is among them, else
    1 + the least known cardinality heard, else unknown."""
    if any(r.payload.role == Role.T for r in fresh):
        return 1
    known = [c for c in map(heard_cardinality, fresh) if c <= CARDINALITY_MAX]
    if not known:
        return CARDINALITY_UNKNOWN
    # A chain longer than CARDINALITY_MAX cannot exist; clamping keeps our own message valid.
    return min(min(known) + 1, CARDINALITY_MAX)


def lowest_cardinality(fresh: Sequence[Reception]) -> Reception | None:
    """The message with the lowest known cardinality; ties go to the nearest sender (the most
    reliable link), then the lowest id, so the choice is deterministic."""
    keyed = [((c, r.range_m, r.payload.sender_id), r)
             for r in fresh if (c := heard_cardinality(r)) <= CARDINALITY_MAX]
    return min(keyed, key=itemgetter(0))[1] if keyed else None


def rank_senders(fresh: Sequence[Reception], algorithm: str) -> list[Reception]:
    """D's preference order over comparably fresh messages, best first.

    The freshness criterion has already been applied (every message in `fresh` counts as the
    freshest). `can`: least effective distance. `cardinality`: least cardinality, then least
    effective distance. The sender id breaks exact ties deterministically.
    """
    if algorithm == "cardinality":
        return sorted(
            fresh,
            key=lambda r: (heard_cardinality(r), effective_distance(r), r.payload.sender_id),
        )
    return sorted(fresh, key=lambda r: (effective_distance(r), r.payload.sender_id))


class RelayStatus(enum.Enum):
    UNINFORMED = "uninformed"  # never heard anything: stays silent (the paper)
    FRESH = "fresh"  # adopted fresher information this tick
    HOLDING = "holding"  # nothing fresher: re-transmits the last message
    EXPIRED = "expired"  # held too long: silent until something fresher arrives


# The statuses in which a robot transmits. (A module constant: looking enum members up on
# their class is slow in Python 3.11, and every robot asks this every tick.)
_ON_AIR = (RelayStatus.FRESH, RelayStatus.HOLDING)


class RelayEstimate:
    """A robot's estimate of the way to T: freshness, effective distance, cardinality.

    Rules (docs/algorithms.md):
    - Fresher information (freshness above our own) is adopted: freshness := the freshest heard;
      distance := least effective distance among the comparably fresh messages; cardinality
      from those messages. The hold clock restarts.
    - Nothing fresher: keep the message and re-transmit it, but take a smaller distance or
      cardinality from comparably fresh messages ("keep least distance among comparably fresh").
      The hold clock keeps running: only fresher information restarts it.
    - Once the held message is relay_hold_s old the robot goes silent and forgets distance and
      cardinality, but keeps the freshness as a floor: it adopts only strictly fresher
      information again, so two robots cannot pass the same stale message back and forth
      forever. Every adoption needs a strictly higher freshness, and only T creates freshness.
    """

    def __init__(self, freshness_window: int, hold_s: float) -> None:
        self._window = freshness_window
        self._hold_s = hold_s
        self.status = RelayStatus.UNINFORMED
        self.freshness = 0
        self.distance_m = math.inf
        self.cardinality = CARDINALITY_UNKNOWN
        self.age_s = 0.0  # time since the held information was adopted

    @property
    def emitting(self) -> bool:
        return self.status in _ON_AIR

    def update(self, heard: Sequence[Reception], dt_s: float) -> list[Reception]:
        """Apply one tick's on-air receptions. Returns those comparably fresh to the freshness
        the estimate has after the update (what the controllers act on): computed once here."""
        freshest = max(r.payload.freshness for r in heard) if heard else None
        if freshest is not None and (
            self.status == RelayStatus.UNINFORMED or freshest > self.freshness
        ):
            fresh = comparably_fresh(heard, freshest, self._window)
            self.freshness = freshest
            self.distance_m = min(effective_distance(r) for r in fresh)
            self.cardinality = cardinality_from_heard(fresh)
            self.age_s = 0.0
            self.status = RelayStatus.FRESH
            return fresh
        if self.status in _ON_AIR:
            self.age_s += dt_s
            self.status = RelayStatus.HOLDING
            fresh = comparably_fresh(heard, self.freshness, self._window)
            if fresh:
                self.distance_m = min(self.distance_m, min(effective_distance(r) for r in fresh))
                self.cardinality = min(self.cardinality, cardinality_from_heard(fresh))
            if self.age_s >= self._hold_s - TIME_EPS_S:
                self.status = RelayStatus.EXPIRED
                self.distance_m = math.inf
                self.cardinality = CARDINALITY_UNKNOWN
            return fresh
        return comparably_fresh(heard, self.freshness, self._window)
