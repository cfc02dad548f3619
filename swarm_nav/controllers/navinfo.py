"""Navigation information: how a robot judges, keeps and relays what it hears (paper §II).

Pure functions over Receptions, plus RelayEstimate, the one entry of the navigation table
(there is a single T-robot) that F-robots relay and D keeps.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Iterable, Sequence

from swarm_nav.core.types import (
    CARDINALITY_MAX,
    CARDINALITY_UNKNOWN,
    Reception,
    Role,
)

from .motion import TIME_EPS_S

# A module constant: looking enum members up on their class is slow in Python 3.11, and every
# robot asks for each reception every tick.
_T = Role.T


def effective_distance(reception: Reception) -> float:
    """The receiver's distance to T through this sender: reported distance + measured range."""
    return reception.payload.distance_m + reception.range_m


def heard_cardinality(reception: Reception) -> int:
    """The sender's cardinality; T's is 0 by definition, whatever its message says."""
    payload = reception.payload
    return 0 if payload.role == _T else payload.cardinality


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
    if any(r.payload.role == _T for r in fresh):
        return 1
    known = [c for c in map(heard_cardinality, fresh) if c <= CARDINALITY_MAX]
    if not known:
        return CARDINALITY_UNKNOWN
    # A chain longer than CARDINALITY_MAX cannot exist; clamping keeps our own message valid.
    return min(min(known) + 1, CARDINALITY_MAX)


def lowest_cardinality(fresh: Sequence[Reception]) -> Reception | None:
    """The message with the lowest known cardinality; ties go to the nearest sender (the most
    reliable link), then the lowest id, so the choice is deterministic."""
    # min() by (cardinality, range, sender id) over the known cardinalities, as a loop: the
    # first of equal keys wins, as in min(); no list of keys is built.
    best, best_key = None, None
    for r in fresh:
        c = heard_cardinality(r)
        if c <= CARDINALITY_MAX:
            key = (c, r.range_m, r.payload.sender_id)
            if best is None or key < best_key:
                best, best_key = r, key
    return best


def rank_key(reception: Reception, algorithm: str) -> tuple:
    """What D minimises over comparably fresh messages (the sender id aside). `can`: effective
    distance. `cardinality`: cardinality, then effective distance."""
    if algorithm == "cardinality":
        return heard_cardinality(reception), effective_distance(reception)
    return (effective_distance(reception),)


def rank_senders(fresh: Sequence[Reception], algorithm: str) -> list[Reception]:
    """D's preference order over comparably fresh messages, best first.

    The freshness criterion has already been applied (every message in `fresh` counts as the
    freshest). The sender id breaks exact ties deterministically.
    """
    return sorted(fresh, key=lambda r: (*rank_key(r, algorithm), r.payload.sender_id))


def is_better(candidate_freshness: int, candidate_key: tuple, held_freshness: int,
              held_key: tuple, window: int) -> bool:
    """Ducatelle's test, "newer sequence number, or the same with a shorter distance", with the
    seed paper's comparable freshness: information more than `window` broadcasts newer than the
    held one is better outright, information more than `window` older is never better, and
    comparably fresh information is better when its key (rank_key) is smaller, or equal and
    newer (the same information, refreshed). window = 0 is the literal rule."""
    if candidate_freshness > held_freshness + window:
        return True
    if candidate_freshness < held_freshness - window:
        return False
    return candidate_key < held_key or (
        candidate_key == held_key and candidate_freshness > held_freshness)


class RelayStatus(enum.Enum):
    UNINFORMED = "uninformed"  # never heard anything: stays silent (the paper)
    FRESH = "fresh"  # adopted fresher information this tick
    HOLDING = "holding"  # nothing fresher: re-transmits the last message
    EXPIRED = "expired"  # held too long (relay_hold_s > 0): silent until something fresher


# The statuses in which a robot transmits. (A module constant: looking enum members up on
# their class is slow in Python 3.11, and every robot asks this every tick.)
_UNINFORMED, _FRESH, _HOLDING, _EXPIRED = (
    RelayStatus.UNINFORMED, RelayStatus.FRESH, RelayStatus.HOLDING, RelayStatus.EXPIRED)
_ON_AIR = (_FRESH, _HOLDING)


class RelayEstimate:
    """A robot's estimate of the way to T: freshness, effective distance, cardinality.

    Rules (docs/algorithms.md):
    - Fresher information (freshness above our own) is adopted: freshness := the freshest heard;
      distance := least effective distance among the comparably fresh messages; cardinality
      from those messages. The hold clock restarts.
    - Nothing fresher: keep the message and re-transmit it, but take a smaller distance or
      cardinality from comparably fresh messages ("keep least distance among comparably fresh").
    - Odometry (`travel`, when the controller enables it): the distance the robot drives is
      added to the held distance, so a moving relay's estimate stays an upper bound.
    - hold_s = 0: the message is kept until superseded (Ducatelle). hold_s > 0: once the held
      message is hold_s old the robot goes silent and forgets distance and cardinality, but
      keeps the freshness as a floor: it adopts only strictly fresher information again. The
      hold clock restarts only on fresher information.
    Every adoption needs a strictly higher freshness and only T creates freshness, so no
    message can be made to look fresher by relays alone.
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
        if heard:
            freshest = max([r.payload.freshness for r in heard])
            if self.status is _UNINFORMED or freshest > self.freshness:
                fresh = comparably_fresh(heard, freshest, self._window)
                self.freshness = freshest
                self.distance_m = min(map(effective_distance, fresh))
                self.cardinality = cardinality_from_heard(fresh)
                self.age_s = 0.0
                self.status = _FRESH
                return fresh
        # (Most ticks most robots hear nothing: nothing to filter then.)
        if self.status in _ON_AIR:
            self.age_s += dt_s
            self.status = _HOLDING
            fresh = comparably_fresh(heard, self.freshness, self._window) if heard else []
            if fresh:
                self.distance_m = min(self.distance_m, min(map(effective_distance, fresh)))
                self.cardinality = min(self.cardinality, cardinality_from_heard(fresh))
            if self._hold_s > 0.0 and self.age_s >= self._hold_s - TIME_EPS_S:
                self.status = _EXPIRED
                self.distance_m = math.inf
                self.cardinality = CARDINALITY_UNKNOWN
            return fresh
        return comparably_fresh(heard, self.freshness, self._window) if heard else []

    def travel(self, distance_m: float) -> None:
        """Odometry: the robot drove `distance_m` since the last tick; the held distance grows by
        it (an infinite or forgotten distance stays as it is)."""
        if self.status in _ON_AIR:
            self.distance_m += distance_m
