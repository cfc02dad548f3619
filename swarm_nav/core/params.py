"""Parameter sets with their defaults, one frozen dataclass per component.

The ROS nodes declare one ROS parameter per field (name = field name), the experiment config
validates against the same fields, and the pure code takes these objects as arguments. The
numbers come from ../shared/facts/epuck_and_irrb.md unless a comment says otherwise.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, TypeVar


@dataclass(frozen=True, slots=True)
class RobotPhysicsParams:
    """An e-puck: a 74 mm disc on two wheels."""

    radius_m: float = 0.037
    mass_kg: float = 0.150
    wheel_radius_m: float = 0.0205
    axle_length_m: float = 0.053
    max_wheel_speed_radps: float = 6.28  # 1000 steps/s
    friction: float = 0.6  # Coulomb coefficient between bodies (and with walls)
    # The drive tracks the commanded wheel speeds through a stiff velocity servo: pymunk applies
    # up to this force/torque to reach the commanded twist each substep, so a robot pushed by
    # another, or driving into a wall, is stopped by the contact instead of passing through.
    max_drive_force_n: float = 5.0
    max_drive_torque_nm: float = 0.2

    @property
    def max_linear_mps(self) -> float:
        return self.max_wheel_speed_radps * self.wheel_radius_m

    @property
    def max_angular_radps(self) -> float:
        return 2.0 * self.max_linear_mps / self.axle_length_m


@dataclass(frozen=True, slots=True)
class ArenaParams:
    side_m: float = 2.0  # square arena, walls on its border, origin at its centre
    wall_thickness_m: float = 0.02


@dataclass(frozen=True, slots=True)
class MediumParams:
    """The IR range-and-bearing link."""

    ir_range_m: float = 0.40
    occlusion: bool = True  # other robots' bodies block the line of sight
    range_noise_std_m: float = 0.0  # additive Gaussian, on the measured range
    range_noise_rel: float = 0.0  # multiplicative Gaussian std (fraction of the range)
    bearing_noise_std_rad: float = 0.0
    packet_loss: float = 0.0  # probability that one delivery is lost
    max_receptions_per_tick: int = 0  # 0 = unlimited (ARGoS' board handles about 5)


@dataclass(frozen=True, slots=True)
class ProximityParams:
    range_m: float = 0.04  # useful range of the e-puck's IR proximity sensors
    noise_std_m: float = 0.0
    # Sensor directions from the robot's heading, counter-clockwise positive (e-puck layout).
    angles_deg: tuple[float, ...] = (-17.0, -46.0, -90.0, -152.0, 152.0, 90.0, 46.0, 17.0)


@dataclass(frozen=True, slots=True)
class TimingParams:
    control_period_s: float = 0.1  # one tick: one control step of every robot
    physics_substeps: int = 10  # pymunk steps per tick
    time_limit_s: float = 600.0  # referee: failure at this sim time
    touch_margin_m: float = 0.01  # referee: D touches T at centre distance <= 2 r + margin


@dataclass(frozen=True, slots=True)
class WorldParams:
    arena: ArenaParams = ArenaParams()
    robot: RobotPhysicsParams = RobotPhysicsParams()
    medium: MediumParams = MediumParams()
    proximity: ProximityParams = ProximityParams()
    timing: TimingParams = TimingParams()


@dataclass(frozen=True, slots=True)
class ControllerParams:
    """Behaviour of every robot. See docs/algorithms.md for each choice and its reason."""

    algorithm: str = "cardinality"  # random_walk | can | cardinality
    cruise_speed_mps: float = 0.10  # forward speed while walking or navigating
    # Random walk: a straight run of exponentially distributed length, then a turn to a
    # uniformly random heading (Ducatelle's reimplementations).
    walk_mean_run_s: float = 5.0
    turn_speed_radps: float = 2.5
    # Obstacle avoidance: turn away when a proximity ray sees something nearer than this.
    avoid_distance_m: float = 0.03
    # Freshness: a message is "comparably fresh" when its freshness is within this many T
    # broadcasts of the freshest one heard (T broadcasts once per tick).
    freshness_window: int = 10
    # A relay that hears nothing fresh re-transmits its last message for at most this long, then
    # goes silent (stale information must not circulate forever).
    relay_hold_s: float = 30.0
    # Cardinality corrective move: head back to the stored bearing for up to this long...
    corrective_max_s: float = 3.0
    # ...and after this many consecutive corrective moves that did not recover the lower
    # neighbour, give it up (the F-robot forgets its cardinality and forages again).
    corrective_max_attempts: int = 3
    # D: steering gain toward the chosen sender's bearing (rad/s per rad).
    heading_gain: float = 3.0
    # D transmits? The paper does not say it does; a silent D cannot perturb the chain.
    d_transmits: bool = False


P = TypeVar("P")


def replace_fields(params: P, values: dict[str, Any]) -> P:
    """A copy of a (possibly nested) params dataclass with some fields replaced.

    Nested dataclasses take nested dicts. Unknown keys raise KeyError naming the key.
    """
    if not values:
        return params
    known = {f.name: f for f in dataclasses.fields(params)}
    changes: dict[str, Any] = {}
    for key, value in values.items():
        if key not in known:
            raise KeyError(key)
        current = getattr(params, key)
        if dataclasses.is_dataclass(current) and isinstance(value, dict):
            changes[key] = replace_fields(current, value)
        elif isinstance(current, tuple):
            changes[key] = tuple(value)
        else:
            changes[key] = value
    return dataclasses.replace(params, **changes)


def as_dict(params: Any) -> dict[str, Any]:
    """Nested dict of a params dataclass (tuples become lists, infinities stay floats)."""
    out: dict[str, Any] = {}
    for f in dataclasses.fields(params):
        value = getattr(params, f.name)
        if dataclasses.is_dataclass(value):
            out[f.name] = as_dict(value)
        elif isinstance(value, tuple):
            out[f.name] = list(value)
        else:
            out[f.name] = value
    return out


def is_finite_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
