"""Motion primitives shared by the robot controllers: wheel limits, steering, dead reckoning,
obstacle avoidance and the random walk.

Everything here is deterministic given its inputs; the only randomness is the robot's
counter-based streams (swarm_nav.core.streams.RobotStreams) handed in by the caller, each
draw indexed by the tick or the event it serves.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from swarm_nav.core.params import AVOIDANCE_SIDE_DEG, RobotPhysicsParams
from swarm_nav.core.streams import RobotStreams
from swarm_nav.core.types import VelocityCommand

# Timers count down by adding dt_s each tick; 0.1 added ten times is 0.9999999999999999, so
# every "has this much time passed" comparison allows this much rounding.
TIME_EPS_S = 1e-9

# VelocityCommand's own __new__ without its Python wrapper (WheelLimits.limit runs every tick).
_new = tuple.__new__
_INF = math.inf

Point = tuple[float, float]  # a position in the robot's body frame (x ahead, y to the left), m


def wrap_angle(angle_rad: float) -> float:
    """The same direction in (-pi, pi]."""
    wrapped = math.remainder(angle_rad, math.tau)
    return math.pi if wrapped == -math.pi else wrapped


def limit_velocity(
    linear_mps: float, angular_radps: float, limits: RobotPhysicsParams
) -> VelocityCommand:
    """The command clamped so that neither wheel exceeds its top speed.

    A wheel runs at v +- w * axle / 2, so the constraint is |v| + |w| * axle / 2 <= v_wheel_max.
    The yaw rate is kept first and the forward speed gets what is left: when a controller asks
    for both, turning toward the goal matters more than speed, and a robot that cannot turn
    cannot avoid an obstacle. Non-finite requests become a stop.
    """
    return WheelLimits(limits).limit(linear_mps, angular_radps)


class WheelLimits:
    """limit_velocity with the limits worked out once (a controller limits every tick)."""

    __slots__ = ("_half_axle", "_v_wheel_max", "_w_max")

    def __init__(self, limits: RobotPhysicsParams) -> None:
        self._v_wheel_max = limits.max_linear_mps
        self._half_axle = 0.5 * limits.axle_length_m
        self._w_max = limits.max_angular_radps

    def limit(self, linear_mps: float, angular_radps: float) -> VelocityCommand:
        """limit_velocity(linear_mps, angular_radps, the limits)."""
        # Both finite (a NaN fails every comparison), without two builtin calls.
        if not (-_INF < linear_mps < _INF and -_INF < angular_radps < _INF):
            return VelocityCommand(0.0, 0.0)
        # Each value limited to [-limit, limit] by two comparisons, which is what
        # min(max(value, -limit), limit) gives, to the sign of a zero, without two builtin
        # calls (every robot limits its command every tick).
        w_max = self._w_max
        angular = w_max if angular_radps > w_max else (
            -w_max if angular_radps < -w_max else angular_radps)
        # max(0.0, room) to the sign of a zero (and 0.0 for NaN) without the builtin call.
        room = self._v_wheel_max - abs(angular) * self._half_axle
        if not room > 0.0:
            room = 0.0
        linear = room if linear_mps > room else (-room if linear_mps < -room else linear_mps)
        return _new(VelocityCommand, (linear, angular))


def steer_toward(point: Point, cruise_mps: float, heading_gain: float) -> tuple[float, float]:
    """Proportional heading control toward a body-frame point: (v, w) before limits.

    Forward speed scales with cos(bearing) and is zero for a point behind: turning round on the
    spot instead of driving away from the goal while the heading comes round.
    """
    bearing = math.atan2(point[1], point[0])
    return cruise_mps * max(0.0, math.cos(bearing)), heading_gain * bearing


def polar_point(range_m: float, bearing_rad: float) -> Point:
    return range_m * math.cos(bearing_rad), range_m * math.sin(bearing_rad)


def dead_reckon(point: Point, command: VelocityCommand, dt_s: float) -> Point:
    """Where a fixed world point lies in the body frame after driving `command` for dt_s.

    The robot has no global position; integrating its own commanded twist (the e-puck would use
    its wheel encoders) keeps a remembered direction meaningful after the robot has turned.
    Exact for a constant twist (the robot moves on a circular arc); collisions make it drift,
    which is acceptable over the few seconds a memory is kept.
    """
    v, w = command.linear_mps, command.angular_radps
    dtheta = w * dt_s
    c, s = math.cos(dtheta), math.sin(dtheta)
    if abs(dtheta) < 1e-12:
        dx, dy = v * dt_s, 0.0
    else:
        radius = v / w
        dx, dy = radius * s, radius * (1.0 - c)
    px, py = point[0] - dx, point[1] - dy
    return c * px + s * py, -s * px + c * py


class ObstacleAvoidance:
    """Turn away from whatever the front and side proximity rays see closer than a threshold.

    Rear rays (more than 120 deg off the heading) are ignored: driving forward already moves away
    from something behind. The turn direction is chosen when an avoidance episode starts (away
    from the side with more activation, on a perfect tie a coin flip from the robot's
    "avoid_tie" stream at the episode's first tick) and kept until the rays are clear, so a
    robot in a corner does not dither left-right.
    """

    FRONT_DEG = 60.0  # rays within this of the heading block forward motion
    SIDE_DEG = AVOIDANCE_SIDE_DEG  # rays up to this are side rays; beyond, rear (ignored)

    def __init__(
        self,
        angles_deg: Sequence[float],
        threshold_m: float,
        turn_speed_radps: float,
        cruise_mps: float,
        streams: RobotStreams,
    ) -> None:
        self._angles_rad = tuple(math.radians(a) for a in angles_deg)
        # What command() needs of each ray that counts (front and side rays; rear rays never
        # do), computed once: (ray index, sin(angle) for the left/right balance, front ray?).
        self._rays: tuple[tuple[int, float, bool], ...] = tuple(
            (i, math.sin(angle), abs(math.degrees(angle)) < self.FRONT_DEG)
            for i, angle in enumerate(self._angles_rad)
            if abs(math.degrees(angle)) <= self.SIDE_DEG
        )
        self._ray_count = len(self._angles_rad)
        self._threshold_m = threshold_m
        self._turn_speed = turn_speed_radps
        self._cruise = cruise_mps
        self._streams = streams
        self._sign = 0.0  # turn direction of the current episode; 0 = not avoiding

    @property
    def active(self) -> bool:
        return self._sign != 0.0

    @property
    def angles_rad(self) -> tuple[float, ...]:
        return self._angles_rad

    def command(
        self, proximity_m: Sequence[float], ignore: Sequence[bool] | None = None, *, tick: int
    ) -> tuple[float, float] | None:
        """(v, w) away from the obstacle, or None when the front and sides are clear; `tick`
        indexes the tie-break draw.

        `ignore[i]` masks ray i (D closing in on T must not avoid T itself). Non-finite readings
        count as clear: a broken sensor must not make a robot spin forever.
        """
        if len(proximity_m) != self._ray_count:
            raise ValueError(
                f"{len(proximity_m)} proximity readings for {len(self._angles_rad)} sensor angles"
            )
        threshold = self._threshold_m
        # Most ticks nothing is near: a ray counts only with a reading below the threshold, and
        # min() >= threshold says no reading is. (A NaN in first place makes min() NaN and the
        # comparison false; the loop below then decides, treating NaN as clear.)
        if not self._rays or min(proximity_m) >= threshold:
            self._sign = 0.0
            return None
        asymmetry = 0.0
        front_activation = 0.0
        side_activation = 0.0
        for i, sin_angle, is_front in self._rays:
            reading = proximity_m[i]
            if reading >= threshold or not math.isfinite(reading):
                continue
            if ignore is not None and ignore[i]:
                continue
            # 0 at the threshold, 1 at contact: nearer obstacles weigh more.
            activation = (threshold - max(reading, 0.0)) / threshold
            asymmetry += activation * sin_angle  # > 0: obstacle on the left (CCW side)
            if is_front:
                front_activation = max(front_activation, activation)
            else:
                side_activation = max(side_activation, activation)
        if front_activation == 0.0 and side_activation == 0.0:
            self._sign = 0.0
            return None
        if self._sign == 0.0:
            if abs(asymmetry) > 1e-12:
                self._sign = -1.0 if asymmetry > 0.0 else 1.0
            else:
                self._sign = 1.0 if self._streams.uniform("avoid_tie", tick) < 0.5 else -1.0
        if front_activation > 0.0:
            # Something ahead: turn on the spot until the front rays are clear.
            return 0.0, self._sign * self._turn_speed
        # Only a side ray: keep going and veer away, harder the nearer the obstacle.
        return self._cruise, self._sign * self._turn_speed * side_activation


class RandomWalk:
    """Straight runs, each followed by an on-the-spot turn by a uniformly random angle in
    [-pi, pi).

    A run lasts ceil(X / dt) ticks, X exponential with mean mean_run_s, as it would by counting
    down a drawn duration; but the ends of runs are drawn on the robot's own clock, not per run:
    the "walk_run" stream places the ticks at which a run would end (gaps ceil(X_k / dt), the
    k-th from the stream's value k), and a run in progress ends at the first of them. The
    ticks form a Bernoulli process, memoryless, so a run starting at any tick lasts ceil(X / dt)
    ticks in law whatever came before. The turn after the k-th end draws its angle from
    "walk_turn" at index k. Two runs of the same robot (two algorithms) that are both walking
    therefore end their runs at the same ticks and turn by the same angles, whatever else
    either has drawn or done. While the walk is not in control (navigation, a corrective move)
    the clock runs on; a turn in progress is resumed where it stopped.
    """

    RUN = "walk_run"
    TURN = "walk_turn"

    def __init__(
        self,
        mean_run_s: float,
        cruise_mps: float,
        turn_speed_radps: float,
        streams: RobotStreams,
    ) -> None:
        self._mean_run_s = mean_run_s
        self._cruise = cruise_mps
        self._turn_speed = turn_speed_radps
        self._streams = streams
        self.phase = self.RUN
        self._turn_sign = 1.0
        self.remaining_s = 0.0  # of the turn in progress
        self._event = -1  # k of the next end of a run on the clock (-1: none drawn yet)
        self._event_tick = -1  # its tick
        self._pending_turn: float | None = None  # drawn at a run's last tick, for the next

    def _next_end(self, tick: int, dt_s: float) -> int:
        """The first tick >= `tick` at which a run ends, advancing the clock to it."""
        while self._event_tick < tick:
            self._event += 1
            u = self._streams.uniform(self.RUN, self._event)
            # ceil(X / dt) ticks, X = -mean ln(1 - u); at least one (u = 0 gives X = 0).
            gap = math.ceil(-self._mean_run_s * math.log1p(-u) / dt_s - TIME_EPS_S)
            self._event_tick += max(1, gap)
        return self._event_tick

    def step(self, dt_s: float, tick: int) -> tuple[float, float]:
        """(v, w) for the tick `tick`, lasting dt_s."""
        if self._pending_turn is not None:
            turn, self._pending_turn = self._pending_turn, None
            self.phase = self.TURN
            self._turn_sign = 1.0 if turn >= 0.0 else -1.0
            self.remaining_s = abs(turn) / self._turn_speed
        # A drawn turn may be shorter than rounding: skip it.
        if self.phase == self.TURN and self.remaining_s <= TIME_EPS_S:
            self.phase = self.RUN
        if self.phase == self.RUN:
            # The clock's next end, drawn on when the tick has passed it.
            end = self._event_tick if self._event_tick >= tick else self._next_end(tick, dt_s)
            if end == tick:
                # This tick is the run's last; the turn starts with the walk's next tick.
                self._pending_turn = -math.pi + 2.0 * math.pi * self._streams.uniform(
                    self.TURN, self._event)
            return self._cruise, 0.0
        # The last tick of a turn runs at the fraction of the rate that lands exactly on the
        # drawn heading, instead of overshooting by up to one tick of turning.
        fraction = min(1.0, self.remaining_s / dt_s)
        out = (0.0, self._turn_sign * self._turn_speed * fraction)
        self.remaining_s -= dt_s
        return out
