"""gradient_follower: D steers, every tick, toward the robot it hears reporting the least
distance to T; it keeps no memory of where that robot was and applies no freshness rule, so
it random-walks on any tick it hears nobody. T is swarm_nav's stationary beacon and F its
relaying forager (the built-in classes): only D's rule is new.

Parameters (a config's `plugins: {gradient_follower: {...}}`):
  speed_mps     D's forward speed while following (m/s)
  heading_gain  how hard D turns toward the chosen robot (rad/s per rad of bearing)
"""

from __future__ import annotations

import math

from pydantic import BaseModel, ConfigDict, Field

from swarm_nav.controllers.motion import (
    ObstacleAvoidance,
    RandomWalk,
    WheelLimits,
    polar_point,
    steer_toward,
    wrap_angle,
)
from swarm_nav.controllers.navinfo import effective_distance, on_air
from swarm_nav.controllers.registry import Algorithm, Build
from swarm_nav.controllers.robots import ForagerController, Tally, TargetController
from swarm_nav.core.types import ControlOutput, NavPayload, Role, SensorFrame


class GradientParams(BaseModel):
    """What a config may set under plugins.gradient_follower (unknown keys are refused)."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    speed_mps: float = Field(0.10, gt=0.0, le=0.129, description="D's speed following (m/s)")
    heading_gain: float = Field(3.0, gt=0.0, description="turn rate per rad of bearing")


class GradientSeeker:
    """D: toward the least reported distance heard this tick, else a random walk; obstacle
    avoidance overrides both, except for the rays looking at T when T is within touch range
    (D must be able to touch T)."""

    role = Role.D

    def __init__(self, b: Build) -> None:
        self.robot_id = b.robot_id
        self.options: GradientParams = b.options
        self.params = b.params
        self.wheels = WheelLimits(b.limits)
        self.walk = RandomWalk(b.params.walk_mean_run_s, b.params.cruise_speed_mps,
                               b.params.turn_speed_radps, b.streams)
        self.avoidance = ObstacleAvoidance(b.proximity_angles_deg, b.params.avoid_distance_m,
                                           b.params.turn_speed_radps, b.params.cruise_speed_mps,
                                           b.streams)
        self.mode = RandomWalk.RUN
        self.target_id: int | None = None
        self.tally = Tally()

    def step(self, frame: SensorFrame, dt_s: float) -> ControlOutput:
        heard = [r for r in on_air(frame.receptions) if math.isfinite(r.payload.distance_m)]
        best = min(heard, key=lambda r: (effective_distance(r), r.payload.sender_id),
                   default=None)
        ignore = None
        if best is not None:
            v, w = steer_toward(polar_point(best.range_m, best.bearing_rad),
                                self.options.speed_mps, self.options.heading_gain)
            self.mode, self.target_id = "follow", best.payload.sender_id
            if best.payload.role == Role.T and best.range_m <= self.params.touch_range_m:
                cone = math.radians(self.params.touch_cone_deg)
                ignore = [abs(wrap_angle(a - best.bearing_rad)) <= cone
                          for a in self.avoidance.angles_rad]
        else:
            v, w = self.walk.step(dt_s, frame.tick)
            self.mode, self.target_id = self.walk.phase, None
        avoid = self.avoidance.command(frame.proximity_m, ignore, tick=frame.tick)
        if avoid is not None:
            (v, w), self.mode = avoid, "avoid"
        self.tally.count(frame.tick, self.mode)
        command = self.wheels.limit(v, w)
        # D stays silent (it relays nothing); the payload still says who it is.
        return ControlOutput(command, NavPayload(self.robot_id, Role.D, frame.tick, False))

    def state(self) -> dict:
        return {"robot_id": self.robot_id, "role": "D", "mode": self.mode, "relay": "none",
                "cardinality": None, "freshness": 0, "distance_m": math.inf,
                "target_id": self.target_id}

    def counters(self) -> dict:
        return self.tally.as_dict()


def _target(b: Build) -> TargetController:
    return TargetController(b.robot_id)


def _forager(b: Build) -> ForagerController:
    return ForagerController(b.robot_id, b.params, b.streams, b.limits, b.proximity_angles_deg)


GRADIENT_FOLLOWER = Algorithm(
    "gradient_follower", target=_target, seeker=GradientSeeker, forager=_forager,
    params_model=GradientParams,
    description="D follows the least reported distance heard each tick (example plugin)")
