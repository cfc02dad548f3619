"""The three robot behaviours of the paper (Section II, Figure 2): T, F and D.

Each controller is a small state machine stepped once per control tick with the tick's
SensorFrame and the tick length; it returns the velocity to drive during the tick and the
payload to transmit. Nothing here reads a clock or global randomness: the robot's random draws
come from its counter-based streams (swarm_nav.core.streams), indexed by the frame's tick.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from typing import Any

from swarm_nav.core.params import ControllerParams, RobotPhysicsParams
from swarm_nav.core.streams import RobotStreams
from swarm_nav.core.types import (
    CARDINALITY_UNKNOWN,
    STOP,
    Behaviour,
    ControlOutput,
    NavPayload,
    Reception,
    Role,
    SensorFrame,
    VelocityCommand,
)

from .density import ModeSwitch
from .motion import (
    TIME_EPS_S,
    ObstacleAvoidance,
    Point,
    RandomWalk,
    WheelLimits,
    dead_reckon,
    polar_point,
    steer_toward,
    wrap_angle,
)
from .navinfo import (
    RelayEstimate,
    heard_cardinality,
    is_better,
    on_air,
    rank_key,
    rank_senders,
)
from .tether import CorrectiveMove

# NamedTuple's own __new__ without its Python wrapper (the fields given in order, all of
# them): what the mobile robots' step builds every tick (core/types.py).
_new = tuple.__new__
_INF = math.inf


def _check_step(robot_id: int, frame: SensorFrame, dt_s: float) -> None:
    # Wiring errors, not bad messages: fail loudly instead of steering on someone else's data.
    if frame.robot_id != robot_id:
        raise ValueError(f"frame for robot {frame.robot_id} given to robot {robot_id}")
    if not (math.isfinite(dt_s) and dt_s > 0.0):
        raise ValueError(f"dt_s must be a positive finite number, got {dt_s!r}")


@dataclasses.dataclass(frozen=True, slots=True)
class Rules:
    """What an algorithm's mobile robots do, as properties rather than name comparisons.

    relays: D acts on relayed information (False: the floors, D uses no message to navigate);
    homes: D steers to T on every tick it hears T itself (random_walk_homing);
    adapts: the behaviour (can or cardinality) follows the locally sensed density (adaptive).
    """

    relays: bool = True
    homes: bool = False
    adapts: bool = False


# The built-ins' rules. The floors: D uses no relayed information. random_walk steers by no
# message at all (the no-information floor); random_walk_homing steers to T while it hears T
# itself (the no-relaying floor). An algorithm not named here (a plugin reusing these classes)
# has the default rules: it relays, and behaves as itself throughout.
RULES: dict[str, Rules] = {
    "random_walk": Rules(relays=False),
    "random_walk_homing": Rules(relays=False, homes=True),
    "adaptive": Rules(adapts=True),
}


def rules_of(algorithm: str) -> Rules:
    """The rules of the algorithm named `algorithm` (RULES, else the defaults)."""
    return RULES.get(algorithm, Rules())


def _cardinality_or_none(cardinality: int) -> int | None:
    return None if cardinality == CARDINALITY_UNKNOWN else cardinality


class Tally:
    """What a robot did, counted for the crowding measures (docs/algorithms.md, "Crowding
    measured"): the ticks it spent in each mode and the corrective moves it started. A process
    run's robot may or may not answer the frame the trial ended on, so the last step's share is
    kept apart: core.crowding.trimmed gives the counts over ticks 0 .. ticks - 1 either
    way."""

    __slots__ = ("corrective_starts", "last_corrective_starts", "last_mode", "last_tick",
                 "mode_ticks")

    def __init__(self) -> None:
        self.mode_ticks: dict[str, int] = {}
        self.last_tick = -1
        self.last_mode = ""
        self.corrective_starts = 0
        self.last_corrective_starts = 0

    def count(self, tick: int, mode: str, corrective_starts: int = 0) -> None:
        """One step: its tick, the mode it ended in, the corrective moves it started."""
        self.mode_ticks[mode] = self.mode_ticks.get(mode, 0) + 1
        self.last_tick, self.last_mode = tick, mode
        self.corrective_starts += corrective_starts
        self.last_corrective_starts = corrective_starts

    def as_dict(self) -> dict[str, Any]:
        return {"mode_ticks": dict(self.mode_ticks), "last_tick": self.last_tick,
                "last_mode": self.last_mode, "corrective_starts": self.corrective_starts,
                "last_corrective_starts": self.last_corrective_starts}


class TargetController:
    """T: stationary; transmits every tick with cardinality 0, distance 0 and a freshness counter
    incremented with each transmission (the first transmission carries 1, so it is fresher than
    the 0 every robot starts with)."""

    def __init__(self, robot_id: int) -> None:
        self.robot_id = robot_id
        self.role = Role.T
        self.freshness = 0

    def step(self, frame: SensorFrame, dt_s: float) -> ControlOutput:
        _check_step(self.robot_id, frame, dt_s)
        self.freshness += 1
        message = NavPayload(self.robot_id, Role.T, frame.tick, True, 0, self.freshness, 0.0)
        return ControlOutput(STOP, message)

    def counters(self) -> dict[str, Any]:
        return {}

    def state(self) -> dict[str, Any]:
        return {
            "robot_id": self.robot_id,
            "role": "T",
            "mode": "stationary",
            "relay": "source",
            "cardinality": 0,
            "freshness": self.freshness,
            "distance_m": 0.0,
        }


class _MobileController:
    """What F and D share: the relay estimate, random walk and obstacle avoidance."""

    role: Role

    def __init__(
        self,
        robot_id: int,
        params: ControllerParams,
        streams: RobotStreams,
        limits: RobotPhysicsParams,
        proximity_angles_deg: Sequence[float],
        rules: Rules | None = None,
    ) -> None:
        self.robot_id = robot_id
        self.params = params
        self.rules = rules_of(params.algorithm) if rules is None else rules
        self.limits = limits
        self._wheels = WheelLimits(limits)
        self.streams = streams
        self.relay = RelayEstimate(params.freshness_window, params.relay_hold_s)
        # adaptive: the behaviour (cardinality or can) follows the locally sensed density; every
        # other algorithm behaves as itself throughout.
        self.switch: ModeSwitch | None = None
        if self.rules.adapts:
            self.switch = ModeSwitch(params.adaptive_sparse_below, params.adaptive_dense_above,
                                     params.adaptive_window_s, params.adaptive_dwell_s)
        self._set_behaviour(params.algorithm if self.switch is None else self.switch.mode)
        # Each draws from its own streams, indexed by tick or event (streams.py): a draw in one
        # never shifts the other's, and the same seed and frames give the same commands.
        self.walk = RandomWalk(
            params.walk_mean_run_s, params.cruise_speed_mps, params.turn_speed_radps, streams
        )
        self.avoidance = ObstacleAvoidance(
            proximity_angles_deg,
            params.avoid_distance_m,
            params.turn_speed_radps,
            params.cruise_speed_mps,
            streams,
        )
        self.mode = RandomWalk.RUN
        self.tally = Tally()
        self._init_role()

    def counters(self) -> dict[str, Any]:
        """The tally (Tally.as_dict): modes per tick and corrective moves started."""
        return self.tally.as_dict()

    def _init_role(self) -> None:
        """The role's own state, set up after the shared part (F: the tether, D: its memory)."""

    def _set_behaviour(self, behaviour: str) -> None:
        """The behaviour, and what follows from it, worked out once per change instead of on
        every tick: whether odometry ages the held entry (Ducatelle; `auto` leaves it out for
        cardinality, whose relays re-transmit their previous message unchanged, the seed
        paper; for adaptive it follows the current behaviour) and the behaviour code the
        payload carries."""
        self.behaviour = behaviour
        odometry = self.params.relay_odometry
        self._odometry = odometry == "on" or (odometry == "auto" and behaviour != "cardinality")
        if self.switch is None:
            self._behaviour_code = Behaviour.FIXED
        else:
            self._behaviour_code = (Behaviour.CARDINALITY if behaviour == "cardinality"
                                    else Behaviour.CAN)

    def _sense_density(self, heard: Sequence[Reception], dt_s: float) -> bool:
        """adaptive: feed this tick's on-air receptions to the mode switch; whether the
        behaviour changed this tick."""
        if self.switch is None:
            return False
        behaviour = self.switch.update(heard, dt_s)
        if behaviour == self.behaviour:
            return False
        self._set_behaviour(behaviour)
        return True

    def _payload(self, tick: int, emitting: bool) -> NavPayload:
        # The fields always carry the current estimate (useful in the bag); `emitting` alone
        # decides whether it goes on air.
        relay = self.relay
        return _new(NavPayload, (self.robot_id, self.role, tick, emitting, relay.cardinality,
                                 relay.freshness, relay.distance_m, self._behaviour_code))

    def _drive(
        self,
        frame: SensorFrame,
        dt_s: float,
        goal: Point | None,
        goal_mode: str,
        ignore_rays: Sequence[bool] | None = None,
    ) -> VelocityCommand:
        """Steer to `goal` if any, else random-walk; obstacle avoidance overrides both."""
        tick = frame.tick
        if goal is not None:
            params = self.params
            v, w = steer_toward(goal, params.cruise_speed_mps, params.heading_gain)
            mode = goal_mode
        else:
            # The walk is stepped only while it is in control (also while avoidance overrides
            # it): a turn in progress pauses during a corrective move or navigation. Its run
            # ends are on the robot's clock (motion.RandomWalk).
            walk = self.walk
            v, w = walk.step(dt_s, tick)
            mode = walk.phase
        avoid = self.avoidance.command(frame.proximity_m, ignore_rays, tick=tick)
        if avoid is not None:
            v, w = avoid
            mode = "avoid"
        self.mode = mode
        return self._wheels.limit(v, w)

    def _rays_toward(self, point: Point | None) -> list[bool] | None:
        """The proximity rays that look at T at `point` (body frame), when T is within
        touch_range_m: D ignores them so that it can touch T (SeekerController._touch_mask)."""
        if point is None or math.hypot(*point) > self.params.touch_range_m:
            return None
        bearing = math.atan2(point[1], point[0])
        cone = math.radians(self.params.touch_cone_deg)
        return [abs(wrap_angle(a - bearing)) <= cone for a in self.avoidance.angles_rad]

    def _travel(self, command: VelocityCommand, dt_s: float) -> None:
        """After this tick's payload is built: the distance about to be driven ages the held
        entry, so the next tick's message carries it."""
        if self._odometry:
            self.relay.travel(abs(command.linear_mps) * dt_s)

    def _base_state(self) -> dict[str, Any]:
        out = {
            "robot_id": self.robot_id,
            "role": self.role.name,
            "mode": self.mode,
            "relay": self.relay.status.value,
            "cardinality": _cardinality_or_none(self.relay.cardinality),
            "freshness": self.relay.freshness,
            "distance_m": self.relay.distance_m,
        }
        if self.switch is not None:
            out["behaviour"] = self.behaviour
            out["density"] = self.switch.estimate.value
            out["behaviour_switches"] = self.switch.switches
        return out


class ForagerController(_MobileController):
    """F: forages by random walk with obstacle avoidance, relays navigation information and, in
    the cardinality algorithm, makes corrective moves back toward its lowest-cardinality
    neighbour. Never stops to help."""

    role = Role.F

    def _init_role(self) -> None:
        self.tether: CorrectiveMove | None = None
        self._tether_counts = [0, 0]  # moves and give-ups of tethers dropped by adaptive
        self._set_tether()

    def _set_tether(self) -> None:
        """The corrective move exists while the robot behaves as cardinality. adaptive drops it
        on switching to can (a move under way ends) and starts a fresh one, anchored on what
        it hears next, on switching back."""
        if self.behaviour == "cardinality":
            self.tether = CorrectiveMove(
                self.params.corrective_max_s, self.params.corrective_arrive_m)
        elif self.tether is not None:
            self._tether_counts[0] += self.tether.started
            self._tether_counts[1] += self.tether.given_up
            self.tether = None

    def step(self, frame: SensorFrame, dt_s: float) -> ControlOutput:
        if frame.robot_id != self.robot_id or not 0.0 < dt_s < _INF:
            _check_step(self.robot_id, frame, dt_s)
        receptions = frame.receptions
        heard = on_air(receptions) if receptions else []
        if self.switch is not None and self._sense_density(heard, dt_s):
            self._set_tether()
        relay = self.relay
        fresh = relay.update(heard, dt_s)
        tether = self.tether
        goal = None
        started = 0
        if tether is not None:
            started_before = tether.started
            tether.observe(fresh)
            goal = tether.target()
        command = self._drive(frame, dt_s, goal, "correct")
        if tether is not None:
            started = tether.started - started_before
            tether.advance(command, dt_s)
        self.tally.count(frame.tick, self.mode, started)
        output = _new(ControlOutput, (command, self._payload(frame.tick, relay.emitting)))
        self._travel(command, dt_s)
        return output

    def state(self) -> dict[str, Any]:
        out = self._base_state()
        if self.tether is not None or self.switch is not None:
            tether = self.tether
            out["reference_cardinality"] = tether.reference_cardinality if tether else None
            out["corrective_moves"] = self._tether_counts[0] + (tether.started if tether else 0)
            out["corrective_give_ups"] = self._tether_counts[1] + (
                tether.given_up if tether else 0)
        return out


class _NavMemory:
    """D's navigation entry: the information it acts on and where its sender was.

    The position is a body-frame point, dead-reckoned with D's own commands. The held
    information is compared with what D hears (Ducatelle: switch only on better information);
    its distance is the sender's reported distance plus D's current distance to the remembered
    point, so it shrinks as D closes in and grows as D wanders off.
    """

    def __init__(self) -> None:
        self.point: Point | None = None
        self.sender_id = -1
        self.sender_role: Role | None = None
        self.freshness = 0
        self.reported_m = math.inf
        self.cardinality = 0
        self.age_s = math.inf  # since the entry was adopted
        self.active = False  # the point is still a goal (not yet arrived at)

    def remember(self, reception: Reception) -> None:
        payload = reception.payload
        self.point = polar_point(reception.range_m, reception.bearing_rad)
        self.sender_id = payload.sender_id
        self.sender_role = payload.role
        self.freshness = payload.freshness
        self.reported_m = payload.distance_m
        self.cardinality = heard_cardinality(reception)
        self.age_s = 0.0
        self.active = True

    def held_key(self, algorithm: str) -> tuple:
        """The held information in the terms of navinfo.rank_key."""
        assert self.point is not None
        distance = self.reported_m + math.hypot(*self.point)
        return (self.cardinality, distance) if algorithm == "cardinality" else (distance,)

    def outdone_by(self, best: Reception, window: int, algorithm: str) -> bool:
        """Whether `best` (the best comparably fresh message heard) is better than what D holds."""
        if self.point is None:
            return True
        return is_better(best.payload.freshness, rank_key(best, algorithm), self.freshness,
                         self.held_key(algorithm), window)

    def goal(self, memory_s: float, arrive_m: float) -> Point | None:
        """The point to steer to, or None: arrived (for good, until the next adoption), or, with
        memory_s > 0, adopted longer ago than that."""
        if not self.active or self.point is None:
            return None
        if math.hypot(*self.point) <= arrive_m or (
                memory_s > 0.0 and self.age_s > memory_s + TIME_EPS_S):
            self.active = False
            return None
        return self.point

    def advance(self, command: VelocityCommand, dt_s: float) -> None:
        if self.point is not None:
            self.point = dead_reckon(self.point, command, dt_s)
            self.age_s += dt_s


class SeekerController(_MobileController):
    """D: navigates to T.

    random_walk: steers by no message (it only recognises T on contact, see _touch_mask).
    random_walk_homing: random walk, but on every tick it hears T itself it steers to T's
    bearing; nothing relayed is used. can: heads for the comparably fresh sender with the least
    effective distance. cardinality: least cardinality, then least effective distance. It
    changes goal only when what it hears is better than what it holds (nav_switch), keeps
    heading for the remembered position until it arrives (nav_arrive_m; or for nav_memory_s,
    when positive), and random-walks otherwise.
    """

    role = Role.D

    def _init_role(self) -> None:
        self.memory = _NavMemory()
        self.chosen: Reception | None = None  # this tick's choice, None when nothing usable
        self.target_id: int | None = None  # the sender being steered to (heard or recalled)

    def _touch_mask(self, heard: Sequence[Reception], goal_in_use: bool) -> list[bool] | None:
        """Rays to ignore because they look at T, which D is about to touch.

        T is located by its own message when heard this tick (in every algorithm, random_walk
        included: recognising T on contact is not navigation, and without it a random-walking
        D would turn away 3 cm short of T and could never finish), else by the recalled goal.
        """
        t_heard = [r for r in heard if r.payload.role == Role.T]
        if t_heard:
            point: Point | None = polar_point(t_heard[0].range_m, t_heard[0].bearing_rad)
        elif goal_in_use and self.memory.sender_role == Role.T:
            point = self.memory.point
        else:
            point = None
        return self._rays_toward(point)

    def step(self, frame: SensorFrame, dt_s: float) -> ControlOutput:
        if frame.robot_id != self.robot_id or not 0.0 < dt_s < _INF:
            _check_step(self.robot_id, frame, dt_s)
        self.chosen = None
        receptions = frame.receptions
        heard = on_air(receptions) if receptions else []
        params = self.params
        if self.rules.relays:
            if self.switch is not None:
                self._sense_density(heard, dt_s)
            fresh = self.relay.update(heard, dt_s)
            ranked = rank_senders(fresh, self.behaviour)
            if ranked and (params.nav_switch == "every_tick" or self.memory.outdone_by(
                    ranked[0], params.freshness_window, self.behaviour)):
                self.chosen = ranked[0]
                self.memory.remember(self.chosen)
        goal_mode = "navigate" if self.chosen is not None else "recall"
        goal = self.memory.goal(params.nav_memory_s, params.nav_arrive_m)
        self.target_id = self.memory.sender_id if goal is not None else None
        if self.rules.homes:
            # The memory is never filled in the floors (goal is None): T heard this tick, and
            # only T, is a goal.
            t = next((r for r in heard if r.payload.role == Role.T), None)
            if t is not None:
                goal = polar_point(t.range_m, t.bearing_rad)
                goal_mode = "home"
                self.target_id = t.payload.sender_id
        mask = self._touch_mask(heard, goal is not None)
        command = self._drive(frame, dt_s, goal, goal_mode, mask)
        self.tally.count(frame.tick, self.mode)
        self.memory.advance(command, dt_s)
        emitting = params.d_transmits and self.relay.emitting
        output = _new(ControlOutput, (command, self._payload(frame.tick, emitting)))
        self._travel(command, dt_s)
        return output

    def state(self) -> dict[str, Any]:
        out = self._base_state()
        out["target_id"] = self.target_id
        return out
