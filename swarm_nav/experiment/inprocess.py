"""A whole trial in one process, without middleware: the world, every robot's controller and an
in-memory bus that does exactly what the ROS graph does each tick.

It is the test oracle (the ROS run of the same config and seed gives the same trajectory) and
the fast path for studies: `runtime.backend: inprocess` runs a sweep's trials through
`run_trial_inprocess`, which writes the same trial.json as a process run and, with recording
on, the same rosbag2 bag (see simbag.py). Nothing here imports rclpy.
"""

from __future__ import annotations

import gc
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from swarm_nav.controllers import make_controller
from swarm_nav.core.crowding import crowding_record
from swarm_nav.core.params import ControllerParams, WorldParams
from swarm_nav.core.streams import robot_streams
from swarm_nav.core.types import (
    EventKind,
    NavPayload,
    RobotSpec,
    Role,
    SensorFrame,
    TrialEvent,
    VelocityCommand,
    WorldSnapshot,
)
from swarm_nav.core.validation import DropCounter, sanitize_frames
from swarm_nav.testhold import Hold, armed
from swarm_nav.world.medium import wrap_angle
from swarm_nav.world.world import World

OUTCOMES = {EventKind.TARGET_REACHED: "reached", EventKind.TIMEOUT: "timeout",
            EventKind.TRIAL_ABORTED: "interrupted"}
# How often (in ticks) a trial asks whether it should stop: cheap, and a stop is seen within
# a few milliseconds of wall time.
STOP_CHECK_TICKS = 50
# Net allocations between two young collections during a trial (the interpreter's default is
# 700): well above what one tick allocates before it frees, even at 2,000 robots.
TRIAL_GC_THRESHOLD = 100_000


class Tap(Protocol):
    """What a listener of an in-process trial sees, in the order the ROS graph carries it."""

    def on_events(self, events: Sequence[TrialEvent]) -> None:
        """Events as the world publishes them (the start event, then each step's)."""

    def on_tick(self, tick: int, frames: Mapping[int, SensorFrame],
                snapshot: WorldSnapshot) -> None:
        """What the world publishes at the start of tick k: the frames, /clock, /world/state."""

    def on_replies(self, tick: int, transmissions: Mapping[int, NavPayload],
                   commands: Mapping[int, VelocityCommand]) -> None:
        """Every robot's answer to tick k."""


@dataclass
class InProcessResult:
    outcome: str  # reached | timeout | interrupted | error
    ticks: int
    sim_time_s: float
    events: tuple[TrialEvent, ...]
    robot_ids: tuple[int, ...]
    # poses[k, i] = (x, y, theta) of robot_ids[i] at tick k, for k = 0 .. ticks
    poses: np.ndarray
    dropped: dict[int, dict] = field(default_factory=dict)
    # trial.json's "crowding" (core/crowding.py), the same as a process run's
    crowding: dict | None = None

    @property
    def time_to_target_s(self) -> float | None:
        return self.sim_time_s if self.outcome == "reached" else None

    def trajectory(self, robot_id: int) -> np.ndarray:
        return self.poses[:, self.robot_ids.index(robot_id), :]


def run_trial(
    world_params: WorldParams,
    controller_params: ControllerParams,
    roster: Sequence[RobotSpec],
    seed: int,
    max_ticks: int | None = None,
    tap: Tap | None = None,
    should_stop: Callable[[], bool] | None = None,
    hold: Hold | None = None,
) -> InProcessResult:
    """Run one trial to its end (or `max_ticks`, or until `should_stop()` says so: checked every
    STOP_CHECK_TICKS ticks, and the outcome is then `interrupted`). `hold`: test-only, waits
    before tick hold.tick (swarm_nav/testhold.py)."""
    world = World(world_params, roster, seed,
                  avoid_distance_m=controller_params.avoid_distance_m)
    dt_s = world_params.timing.control_period_s
    controllers = {
        r.robot_id: make_controller(
            r.robot_id, r.role, controller_params, robot_streams(seed, r.robot_id),
            world_params.robot, world_params.proximity.angles_deg,
        )
        for r in roster
    }
    drops = {rid: DropCounter() for rid in controllers}
    # The collector, measured: a tick makes no cyclic garbage (a trial leaves the same cycles
    # however many ticks it runs: its set-up's), yet it allocates and frees several objects
    # per robot, and every 700 allocations net of frees start a young collection: at 1,000
    # robots four a tick, and a full pass every 30 ticks. So for the trial the set-up's
    # objects (and everything the process held before) are frozen, out of the full passes'
    # way (2.3 of 22 ms a tick at 1,000 robots), and young collections wait for
    # TRIAL_GC_THRESHOLD allocations (0.7 -> 0.03 ms a tick); below 50 robots a trial
    # triggers next to none either way. Both are undone at the end, so whatever of the frozen
    # objects is garbage by then is collected as before. A caller that froze objects itself
    # keeps its own policy.
    freeze = gc.get_freeze_count() == 0
    threshold = gc.get_threshold()
    if freeze:
        gc.freeze()
        gc.set_threshold(max(threshold[0], TRIAL_GC_THRESHOLD), *threshold[1:])
    try:
        return _run(world, controllers, drops, roster, dt_s, max_ticks, tap, should_stop, hold)
    finally:
        if freeze:
            gc.set_threshold(*threshold)
            gc.unfreeze()


def _run(world, controllers, drops, roster, dt_s, max_ticks, tap, should_stop, hold):
    robot_ids = world.robot_ids
    poses = [world.unwrapped_poses()]  # headings wrapped at the end, in one call
    frames = world.sense()
    start = world.start_event()
    if tap is not None:
        tap.on_events([start])
    interrupted = False
    hold_tick = None if hold is None else hold.tick
    while not world.finished and (max_ticks is None or world.tick < max_ticks):
        if world.tick == hold_tick:
            hold()
        if should_stop is not None and world.tick % STOP_CHECK_TICKS == 0 and should_stop():
            interrupted = True
            break
        if tap is not None:
            tap.on_tick(world.tick, frames, world.snapshot())
        transmissions, commands = _replies(controllers, frames, drops, dt_s)
        if tap is not None:
            tap.on_replies(world.tick, transmissions, commands)
        # What world.step() gives, without the snapshot a run without a tap does not need.
        events = world.advance(commands, transmissions)
        if tap is not None and events:
            tap.on_events(events)
        frames = world.sense()
        poses.append(world.unwrapped_poses())
    if interrupted:  # TRIAL_ABORTED, as the world node publishes it when stopped
        aborted = world.abort("stopped by the sweep")
        if tap is not None and aborted is not None:
            tap.on_events([aborted])
    elif tap is not None:
        # The final state, as the world publishes it, and the robots' answers to it (a process
        # run's robots answer the last frame too): the tap sees what a recorder would.
        tap.on_tick(world.tick, frames, world.snapshot())
        tap.on_replies(world.tick, *_replies(controllers, frames, drops, dt_s))
    trajectory = np.stack(poses)
    trajectory[..., 2] = wrap_angle(trajectory[..., 2])
    ended = next((e for e in world.events if e.ends_trial), None)
    outcome = OUTCOMES.get(ended.kind, "error") if ended else "error"
    roles = {r.robot_id: Role.parse(r.role).name for r in roster}
    return InProcessResult(
        outcome=outcome,
        ticks=world.tick,
        sim_time_s=world.sim_time_s,
        events=world.events,
        robot_ids=robot_ids,
        poses=trajectory,
        dropped={rid: d.as_dict() for rid, d in drops.items()},
        crowding=crowding_record(world.crowding(),
                                 {rid: c.counters() for rid, c in controllers.items()},
                                 roles, world.tick),
    )


def _replies(controllers, frames, drops, dt_s):
    commands, transmissions = {}, {}
    for rid, frame in sanitize_frames(frames, drops).items():
        output = controllers[rid].step(frame, dt_s)
        commands[rid] = output.command
        transmissions[rid] = output.message
    return transmissions, commands


class StateCollector:
    """A tap that keeps every /world/state message as the world would publish it (CDR bytes):
    what --verify compares with a process run's bag, tick by tick."""

    def __init__(self, period_s: float) -> None:
        from swarm_nav.record import cdr  # pure struct codec, no rclpy

        self._encode = cdr.encode_world_state
        self._period_ns = round(period_s * 1e9)
        self.states: list[bytes] = []

    def on_events(self, events: Sequence[TrialEvent]) -> None:
        pass

    def on_tick(self, tick, frames, snapshot) -> None:
        self.states.append(self._encode(snapshot, self._period_ns))

    def on_replies(self, tick, transmissions, commands) -> None:
        pass


def world_states(spec: Any) -> list[bytes]:
    """Every /world/state message of a trial spec (experiment.trial.TrialSpec), run in-process."""
    collector = StateCollector(spec.world.timing.control_period_s)
    run_trial(spec.world, spec.controller, spec.roster, spec.seed, tap=collector)
    return collector.states


def _d_path_length_m(result: InProcessResult, roster: Sequence[RobotSpec]) -> float | None:
    from swarm_nav.core.geometry import path_length  # numpy only

    d_ids = [r.robot_id for r in roster if r.role.name == "D"]
    if not d_ids:
        return None
    return path_length(result.trajectory(d_ids[0])[:, :2])


def run_trial_inprocess(
    spec: Any, trial_dir: Path, options: Any, stop_event: Any = None,
) -> dict[str, Any]:
    """One sweep trial in this process: trial.json (the fields of a process run; those only a
    process run has are null) and, with options.record, the bag in trial_dir/bag."""
    from swarm_nav.experiment.trial import base_result, write_result

    trial_dir.mkdir(parents=True, exist_ok=True)
    started = time.time()
    problems: list[str] = []
    bag = None
    if options.record:
        from swarm_nav.experiment.simbag import SimBag

        bag = SimBag(trial_dir / "bag", spec.roster, spec.world.timing.control_period_s,
                     spec.world.arena.map)
    should_stop = None if stop_event is None else stop_event.is_set
    run_started = time.perf_counter()
    try:
        result = run_trial(
            spec.world, spec.controller, spec.roster, spec.seed, tap=bag,
            should_stop=should_stop, hold=armed(trial_dir, should_stop))
    except Exception as exc:  # a bug in a controller or the world: the sweep goes on
        problems.append(f"in-process trial failed: {exc!r}")
        result = None
    finally:
        if bag is not None:
            bag.close()
    wall_run = time.perf_counter() - run_started
    record = base_result(spec, options, backend="inprocess")
    record["wall_duration_s"] = time.time() - started
    record["problems"] = problems
    if result is None:
        return write_result(trial_dir, record)
    dropped = sum(d.get("total", 0) for d in result.dropped.values())
    record.update({
        "outcome": result.outcome,
        "time_to_target_s": result.time_to_target_s,
        "d_path_length_m": _d_path_length_m(result, spec.roster),
        "sim_duration_s": result.sim_time_s,
        "ticks": result.ticks,
        "wall_run_s": wall_run,
        "real_time_factor": result.sim_time_s / wall_run if wall_run > 0 else None,
        "robots": [
            {"id": r.robot_id, "role": r.role.name, "pid": None, "exit_code": None,
             "exited_early": False, "ticks": result.ticks,
             "dropped_messages": result.dropped[r.robot_id]}
            for r in sorted(spec.roster, key=lambda r: r.robot_id)],
        "events": [{"kind": e.kind.name, "tick": e.tick, "sim_time_s": e.sim_time_s,
                    "robot_id": e.robot_id, "detail": e.detail} for e in result.events],
        "dropped_messages": {"world": {"total": 0, "by_reason": {}}, "robots_total": dropped},
        "crowding": result.crowding,
    })
    return write_result(trial_dir, record)
