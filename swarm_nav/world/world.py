"""The simulated world of one trial, advanced in lockstep ticks.

Tick k: sense() gives every robot its SensorFrame for tick k (proximity at the tick-k poses,
receptions of the tick k-1 transmissions); the caller runs the controllers and hands their
commands and transmissions to step(), which drives the robots for one control period, carries
the tick-k transmissions over the IR medium at the poses reached, moves to tick k+1 and asks
the referee. Rows of every internal array follow the roster sorted by robot id, and all world
noise comes from one generator seeded from the trial seed, drawn in a fixed order (medium,
then proximity), so the same inputs give bit-identical outputs.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from swarm_nav.core import libm
from swarm_nav.core.params import ControllerParams, WorldParams
from swarm_nav.core.streams import world_streams
from swarm_nav.core.types import (
    EventKind,
    NavPayload,
    Pose2D,
    RobotSpec,
    RobotState,
    Role,
    SensorFrame,
    TrialEvent,
    VelocityCommand,
    WorldSnapshot,
)
from swarm_nav.world.crowding import CrowdingMeter
from swarm_nav.world.geometry import Geometry
from swarm_nav.world.kinematics import clamp_twist, clamp_twist_float
from swarm_nav.world.medium import EMPTY_DELIVERY, Delivery, IrMedium, wrap_angle
from swarm_nav.world.obstacles import Obstacles
from swarm_nav.world.physics import BATCH_DRIVE_ABOVE, ArenaPhysics
from swarm_nav.world.proximity import ProximitySensors
from swarm_nav.world.referee import Referee

# Placement checks allow this much float slack (a robot placed exactly touching another, or a
# wall, is valid).
_PLACEMENT_SLACK_M = 1e-9


@dataclass(frozen=True, slots=True)
class StepResult:
    frames: dict[int, SensorFrame]  # the new tick's frames, responsive robots only
    events: tuple[TrialEvent, ...]  # events raised by this step
    snapshot: WorldSnapshot  # the world at the new tick


def validate_roster(params: WorldParams, roster: Sequence[RobotSpec]) -> None:
    """Raise ValueError naming the first problem: repeated or negative ids, not exactly one T
    and one D, a non-finite pose, a robot overlapping a wall or another robot."""
    if not roster:
        raise ValueError("roster is empty: it needs one T-robot and one D-robot")
    seen: set[int] = set()
    for spec in roster:
        rid = spec.robot_id
        if isinstance(rid, bool) or not isinstance(rid, int) or rid < 0:
            raise ValueError(f"robot id {rid!r} is not a non-negative integer")
        if rid in seen:
            raise ValueError(f"robot id {rid} appears more than once in the roster")
        seen.add(rid)
    for role in (Role.T, Role.D):
        ids = [s.robot_id for s in roster if Role.parse(s.role) is role]
        if len(ids) != 1:
            raise ValueError(
                f"roster needs exactly one {role.name}-robot, has {len(ids)}"
                + (f" (ids {sorted(ids)})" if ids else "")
            )
    radius = params.robot.radius_m
    limit = 0.5 * params.arena.side_m - radius
    if limit < 0.0:
        raise ValueError(
            f"arena side {params.arena.side_m} m is smaller than a robot ({2 * radius} m)"
        )
    for spec in roster:
        pose = spec.pose
        if not all(math.isfinite(v) for v in (pose.x_m, pose.y_m, pose.theta_rad)):
            raise ValueError(f"robot {spec.robot_id} has a non-finite pose {pose}")
        if max(abs(pose.x_m), abs(pose.y_m)) > limit + _PLACEMENT_SLACK_M:
            raise ValueError(
                f"robot {spec.robot_id} at ({pose.x_m:.3f}, {pose.y_m:.3f}) overlaps a wall: "
                f"centres must lie within +-{limit:.3f} m of the arena centre on both axes"
            )
    xy = np.array([(s.pose.x_m, s.pose.y_m) for s in roster], dtype=np.float64)
    gap = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])
    np.fill_diagonal(gap, np.inf)
    too_close = np.argwhere(gap < 2.0 * radius - _PLACEMENT_SLACK_M)
    if too_close.size:
        i, j = sorted(too_close[0].tolist())
        raise ValueError(
            f"robots {roster[i].robot_id} and {roster[j].robot_id} overlap: centre distance "
            f"{gap[i, j]:.4f} m < {2.0 * radius:.4f} m (two radii)"
        )


def map_obstacles(params: WorldParams) -> Obstacles:
    """The obstacles of params.arena.map (none without one); rosmap.MapError if unusable."""
    if not params.arena.map:
        return Obstacles(np.zeros((0, 4)))
    from swarm_nav.core.rosmap import load_map
    return Obstacles(load_map(params.arena.map).boxes())


def validate_clear_of(obstacles: Obstacles, roster: Sequence[RobotSpec], radius_m: float) -> None:
    """Raise ValueError naming the first robot whose disc overlaps an obstacle."""
    if not obstacles or not roster:
        return
    xy = np.array([complex(s.pose.x_m, s.pose.y_m) for s in roster])
    gap = obstacles.distance_to(xy).min(axis=1)
    bad = np.flatnonzero(gap < radius_m - _PLACEMENT_SLACK_M)
    if bad.size:
        spec = roster[int(bad[0])]
        raise ValueError(f"robot {spec.robot_id} at ({spec.pose.x_m:.3f}, {spec.pose.y_m:.3f}) "
                         f"overlaps an obstacle of the map")


class World:
    """One trial's arena: physics, proximity, IR medium and referee behind a tick API."""

    def __init__(self, params: WorldParams, roster: Sequence[RobotSpec], seed: int,
                 dense_geometry: bool | None = None,
                 avoid_distance_m: float = ControllerParams().avoid_distance_m) -> None:
        """dense_geometry: force the dense (True) or the sparse (False) geometry; by default
        chosen by swarm size. Both give the same results bit for bit (geometry.py); the
        choice only changes the cost. avoid_distance_m: the controllers' avoidance threshold,
        for the crowding measures only (crowding.py); it changes no trajectory."""
        validate_roster(params, roster)
        obstacles = map_obstacles(params)
        validate_clear_of(obstacles, roster, params.robot.radius_m)
        self._params = params
        specs = tuple(
            sorted(
                (RobotSpec(s.robot_id, Role.parse(s.role), s.pose) for s in roster),
                key=lambda s: s.robot_id,
            )
        )
        self._specs = specs
        self._ids = tuple(s.robot_id for s in specs)
        self._index = {rid: i for i, rid in enumerate(self._ids)}
        self._id_array = np.array(self._ids, dtype=np.int64)
        self._roles = tuple(s.role for s in specs)
        self._is_target = np.array([r is Role.T for r in self._roles])
        t_index = int(np.flatnonzero(self._is_target)[0])
        d_index = self._roles.index(Role.D)
        self._period = params.timing.control_period_s
        poses = np.array([(s.pose.x_m, s.pose.y_m, s.pose.theta_rad) for s in specs])
        self._physics = ArenaPhysics(
            params.arena, params.robot, params.timing, poses, self._is_target.tolist(),
            obstacles.boxes if obstacles else None,
        )
        self._proximity = ProximitySensors(
            params.proximity, params.arena.side_m, params.robot.radius_m, obstacles
        )
        self._medium = IrMedium(params.medium, params.robot.radius_m, obstacles)
        self._crowding = CrowdingMeter(
            self._proximity, params.proximity.angles_deg, params.robot.radius_m,
            avoid_distance_m, self._is_target.tolist(), d_index, t_index)
        # The farthest any sensor or the medium looks: the sparse geometry's cutoff.
        self._cutoff_m = max(self._medium.reach_m, self._proximity.reach_m)
        self._dense = dense_geometry
        self._referee = Referee(
            params.timing, params.robot.radius_m, t_index, d_index, self._ids[d_index]
        )
        self._streams = world_streams(seed)
        self._responsive = np.ones(len(specs), dtype=bool)
        self._live = [True] * len(specs)  # list mirror of _responsive, for per-robot loops
        self._drivable = [not t for t in self._is_target.tolist()]  # live and not T
        self._tick = 0
        self._events: list[TrialEvent] = []
        self._start_event: TrialEvent | None = None
        self._abort_event: TrialEvent | None = None
        self._unresponsive_events: dict[int, TrialEvent] = {}
        self._delivery = EMPTY_DELIVERY  # the last step's: its links go in the snapshot
        self._frames = self._make_frames(self._geometry(), EMPTY_DELIVERY)
        self._snapshot: WorldSnapshot | None = None

    # -- read-only state -------------------------------------------------------------------

    @property
    def params(self) -> WorldParams:
        return self._params

    @property
    def roster(self) -> tuple[RobotSpec, ...]:
        """The initial roster, sorted by robot id."""
        return self._specs

    @property
    def tick(self) -> int:
        return self._tick

    @property
    def sim_time_s(self) -> float:
        return self._tick * self._period

    @property
    def robot_ids(self) -> tuple[int, ...]:
        return self._ids

    @property
    def responsive_ids(self) -> tuple[int, ...]:
        return tuple(rid for rid, ok in zip(self._ids, self._live, strict=True) if ok)

    @property
    def finished(self) -> bool:
        return self._referee.ended is not None

    @property
    def events(self) -> tuple[TrialEvent, ...]:
        return tuple(self._events)

    def crowding(self) -> dict:
        """The crowding measures so far (world/crowding.py): robot-robot contact starts and
        obstacle-avoidance starts by cause, over the frames acted on and the ticks run."""
        return self._crowding.as_dict()

    # -- the tick API ----------------------------------------------------------------------

    def start_event(self) -> TrialEvent:
        """TRIAL_STARTED at tick 0 (recorded in events the first time it is asked for)."""
        if self._start_event is None:
            self._start_event = TrialEvent(EventKind.TRIAL_STARTED, 0, 0.0)
            self._events.append(self._start_event)
        return self._start_event

    def abort(self, detail: str = "") -> TrialEvent | None:
        """TRIAL_ABORTED at the current tick: the trial was stopped from outside (Ctrl-C, the
        orchestrator) before the referee ended it. None if the referee had ended it (nothing
        was cut short); recorded in events once, asking again returns the first event."""
        if self.finished:
            return None
        if self._abort_event is None:
            self._abort_event = TrialEvent(EventKind.TRIAL_ABORTED, self._tick, self.sim_time_s,
                                           -1, detail)
            self._events.append(self._abort_event)
        return self._abort_event

    def sense(self) -> dict[int, SensorFrame]:
        """The current tick's frames of the responsive robots."""
        if self._unresponsive_events:
            gone = self._unresponsive_events
            return {rid: f for rid, f in self._frames.items() if rid not in gone}
        return dict(self._frames)

    def step(
        self,
        commands: Mapping[int, VelocityCommand],
        transmissions: Mapping[int, NavPayload],
    ) -> StepResult:
        """Advance one tick with the current tick's commands and transmissions.

        A robot without a command stops; commands of the T-robot, of unresponsive robots and
        of unknown ids are ignored. A transmission counts only from a responsive robot and
        only under its own id (key == payload.sender_id). Stepping on after the trial has
        ended is allowed; the referee then stays silent.
        """
        events = self.advance(commands, transmissions)
        return StepResult(self.sense(), events, self.snapshot())

    def advance(
        self,
        commands: Mapping[int, VelocityCommand],
        transmissions: Mapping[int, NavPayload],
    ) -> tuple[TrialEvent, ...]:
        """step() without packaging its result: the events it raised. For callers that need
        only part of a StepResult (the in-process runner reads sense() and poses()); building
        a snapshot every tick costs about as much as the proximity sensors."""
        n = len(self._ids)
        index = self._index
        self._crowding.commit()  # the current frames were acted on
        # A robot without a command stands still: clamp_twist(0, 0) is (0, 0).
        drivable = self._drivable
        robot = self._params.robot
        if n > BATCH_DRIVE_ABOVE:
            # Large swarms: the commands gathered, then clamped in one numpy call (clamp_twist,
            # the same operations as clamp_twist_float's).
            rows, ask_v, ask_w = [], [], []
            for rid, command in commands.items():
                i = index.get(rid)
                if i is not None and drivable[i]:
                    rows.append(i)
                    ask_v.append(command.linear_mps)
                    ask_w.append(command.angular_radps)
            linear = np.zeros(n)
            angular = np.zeros(n)
            if rows:
                linear[rows], angular[rows] = clamp_twist(
                    np.array(ask_v, dtype=np.float64), np.array(ask_w, dtype=np.float64), robot)
        else:
            # Python lists, not numpy: per-element numpy access costs more than the whole loop.
            linear = [0.0] * n
            angular = [0.0] * n
            for rid, command in commands.items():
                i = index.get(rid)
                if i is not None and drivable[i]:
                    linear[i], angular[i] = clamp_twist_float(
                        command.linear_mps, command.angular_radps, robot)
        self._physics.drive(linear, angular)
        self._physics.advance()

        live = self._live
        payloads: list[NavPayload | None] = [None] * n
        for rid, payload in transmissions.items():
            i = index.get(rid)
            if i is not None and live[i] and payload.sender_id == rid:
                payloads[i] = payload
        geometry = self._geometry()
        self._tick += 1
        self._crowding.observe_contacts(geometry)
        delivery = self._medium.deliver(geometry, self._ids, payloads, self._responsive,
                                        self._streams, self._tick, self._id_array)
        self._delivery = delivery
        self._frames = self._make_frames(geometry, delivery)
        self._snapshot = None
        events = self._referee.judge(self._tick, self.sim_time_s, self._physics.poses)
        self._events.extend(events)
        return events

    def mark_unresponsive(self, robot_id: int, detail: str = "") -> TrialEvent:
        """Stop a robot for good: it stays in the arena as an obstacle, receives nothing and
        its transmissions are ignored. Marking it again returns the first event."""
        if robot_id in self._unresponsive_events:
            return self._unresponsive_events[robot_id]
        i = self._index.get(robot_id)
        if i is None:
            raise KeyError(f"robot {robot_id} is not in the roster")
        self._responsive[i] = False
        self._live[i] = False
        self._drivable[i] = False
        event = TrialEvent(
            EventKind.ROBOT_UNRESPONSIVE, self._tick, self.sim_time_s, robot_id, detail
        )
        self._unresponsive_events[robot_id] = event
        self._events.append(event)
        self._snapshot = None
        return event

    def poses(self) -> np.ndarray:
        """(N, 3) x, y and heading in (-pi, pi] at the current tick, rows by robot id: the
        same numbers as the poses in snapshot(), in a new array."""
        poses = self.unwrapped_poses()
        poses[:, 2] = wrap_angle(poses[:, 2])
        return poses

    def unwrapped_poses(self) -> np.ndarray:
        """poses() with the heading as the physics integrates it, not yet wrapped, in a new
        array: for a caller that keeps every tick's poses and wraps them all in one call
        (wrap_angle is element-wise, so that gives poses()' numbers)."""
        return self._physics.poses.copy()

    def snapshot(self) -> WorldSnapshot:
        """Poses, velocities and flags at the current tick, with the links of the last step."""
        if self._snapshot is None:
            self._snapshot = self._make_snapshot()
        return self._snapshot

    # -- internals -------------------------------------------------------------------------

    def _geometry(self) -> Geometry:
        return Geometry.of(self._physics.poses, self._cutoff_m, self._dense)

    def _make_frames(self, geometry: Geometry, delivery: Delivery) -> dict[int, SensorFrame]:
        normals = None
        if self._proximity.noisy:
            normals = self._streams.ray_normals(self._tick, self._id_array,
                                                len(self._params.proximity.angles_deg))
        readings, clean, wall = self._proximity.read_with_sources(geometry, normals)
        self._crowding.observe_frame(geometry, readings, clean, wall, self._responsive)
        range_max = self._proximity.range_m
        tick = self._tick
        heard = delivery.receptions.get
        new = tuple.__new__  # SensorFrame's own __new__, without its Python wrapper
        return {
            rid: new(SensorFrame, (rid, tick, tuple(row), range_max, heard(rid, ())))
            for rid, row in zip(self._ids, readings.tolist(), strict=True)
        }

    def _make_snapshot(self) -> WorldSnapshot:
        poses = self._physics.poses
        vel = self._physics.velocities
        heading = poses[:, 2]
        forward = vel[:, 0] * libm.cos(heading) + vel[:, 1] * libm.sin(heading)
        robots = tuple(
            RobotState(rid, role, Pose2D(x, y, theta), v, w, ok)
            for rid, role, x, y, theta, v, w, ok in zip(
                self._ids,
                self._roles,
                poses[:, 0].tolist(),
                poses[:, 1].tolist(),
                wrap_angle(heading).tolist(),
                forward.tolist(),
                vel[:, 2].tolist(),
                self._live,
                strict=True,
            )
        )
        return WorldSnapshot(self._tick, self.sim_time_s, robots, self._delivery.links)
