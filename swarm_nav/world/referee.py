"""Decides when a trial ends: the D-robot touches the T-robot, or the sim-time limit is hit."""

from __future__ import annotations

import math

import numpy as np

from swarm_nav.core.params import TimingParams
from swarm_nav.core.types import EventKind, TrialEvent


class Referee:
    """Judges one trial. Each ending event is emitted at most once, and after the first one
    nothing more: a trial that succeeded cannot time out later, nor succeed after a timeout.
    When D reaches T on the very tick the limit is hit, the touch wins (D got there in time).
    """

    def __init__(
        self,
        timing: TimingParams,
        radius_m: float,
        t_index: int,
        d_index: int,
        d_robot_id: int = -1,
    ) -> None:
        """t_index, d_index: rows of T and D in the poses passed to judge()."""
        self._d_robot_id = d_robot_id
        self._touch_distance = 2.0 * radius_m + timing.touch_margin_m
        self._t_index = t_index
        self._d_index = d_index
        # Compare ticks, not accumulated float seconds, so the limit cannot slip by a tick; the
        # small slack absorbs a limit that is a whole number of periods written in decimal.
        self._limit_tick = math.ceil(timing.time_limit_s / timing.control_period_s - 1e-9)
        self._ended: TrialEvent | None = None

    @property
    def ended(self) -> TrialEvent | None:
        """The event that ended the trial, if any."""
        return self._ended

    def judge(self, tick: int, sim_time_s: float, poses: np.ndarray) -> tuple[TrialEvent, ...]:
        """New events at `tick`, given every robot's pose (N, 3) at that tick."""
        if self._ended is not None:
            return ()
        gap_x = poses[self._d_index, 0] - poses[self._t_index, 0]
        gap_y = poses[self._d_index, 1] - poses[self._t_index, 1]
        distance = math.hypot(float(gap_x), float(gap_y))
        if distance <= self._touch_distance:
            event = TrialEvent(
                EventKind.TARGET_REACHED,
                tick,
                sim_time_s,
                robot_id=self._d_robot_id,
                detail=f"centre distance {distance:.4f} m",
            )
        elif tick >= self._limit_tick:
            event = TrialEvent(EventKind.TIMEOUT, tick, sim_time_s, detail="time limit reached")
        else:
            return ()
        self._ended = event
        return (event,)
