"""The cardinality algorithm's corrective move: an F-robot that loses its best (lowest
cardinality) neighbour steers back toward where that neighbour was.

The paper: "Every time an F-Robot checks for received communication, it also checks for the
lowest cardinality received and stores the angle from which the message with the lowest
cardinality was received. It compares this cardinality to the lowest cardinality received in
the previous messages. If the same or better cardinality is not present in the current message
it is inferred that the robot has moved in a manner that is undesirable. Thus it performs a
corrective motion to get back in range with a robot with better cardinality, by moving in the
direction of the stored angle."

What the paper leaves open, decided here (docs/algorithms.md has the reasons):
- The stored angle is kept as a body-frame point (range and bearing of the neighbour) and
  dead-reckoned with the robot's own commands, so it still points to the same place after the
  robot has turned.
- Release: the move ends as soon as the stored cardinality or better is heard again.
- Duration: at most corrective_max_s, and it ends early when the stored point is reached.
- Give-up: a move that ends without the neighbour forgets the stored cardinality; the robot
  re-anchors to the best cardinality it hears now (or to nothing) and forages on. A give-up
  only ever makes the reference worse, and a reference only improves by really hearing better,
  so a robot is never tethered to a neighbour that is gone and never frozen.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from swarm_nav.core.types import Reception, VelocityCommand

from .motion import TIME_EPS_S, Point, dead_reckon, polar_point
from .navinfo import heard_cardinality, lowest_cardinality


class CorrectiveMove:
    def __init__(self, max_s: float, arrive_m: float) -> None:
        self._max_s = max_s
        self._arrive_m = arrive_m
        self.reference_cardinality: int | None = None  # lowest cardinality heard (the anchor)
        self.reference_point: Point | None = None  # where its sender was, body frame
        self.active = False
        self.remaining_s = 0.0
        # Counters for logging and tests.
        self.started = 0
        self.recovered = 0
        self.given_up = 0

    def _anchor(self, reception: Reception) -> None:
        self.reference_cardinality = heard_cardinality(reception)
        self.reference_point = polar_point(reception.range_m, reception.bearing_rad)

    def observe(self, fresh: Sequence[Reception]) -> None:
        """Compare this tick's comparably fresh messages with the stored reference."""
        best = lowest_cardinality(fresh) if fresh else None
        if best is not None and (
            self.reference_cardinality is None
            or heard_cardinality(best) <= self.reference_cardinality
        ):
            if self.active:
                self.recovered += 1
            self.active = False
            self._anchor(best)
            return
        if self.reference_cardinality is None:
            return  # never anchored: there is nothing to go back to
        if not self.active:
            self.active = True
            self.remaining_s = self._max_s
            self.started += 1
        assert self.reference_point is not None
        arrived = math.hypot(*self.reference_point) <= self._arrive_m
        if self.remaining_s <= TIME_EPS_S or arrived:
            # The neighbour is not where it was, or did not come back in time: gone for good.
            self.active = False
            self.given_up += 1
            self.reference_cardinality = None
            self.reference_point = None
            if best is not None:
                self._anchor(best)

    def target(self) -> Point | None:
        """The point to steer to while the move lasts, else None."""
        return self.reference_point if self.active else None

    def advance(self, command: VelocityCommand, dt_s: float) -> None:
        """Account for the tick just commanded: move the stored point, run the clock."""
        if self.reference_point is not None:
            self.reference_point = dead_reckon(self.reference_point, command, dt_s)
        if self.active:
            self.remaining_s -= dt_s
